/// \file simulation.hpp
/// \brief lithodem::simulation: a DEM scene composed at compile time from policies.
///
///     using scene = lithodem::simulation<lithodem::dim2,          // space: dimension, scalar
///                                        lithodem::detect::cell_grid,       // detection
///                                        lithodem::contact::linear_rolling, // contact law
///                                        lithodem::integrate::velocity_verlet,
///                                        lithodem::damping::local>;         // damping
///
/// Swapping any argument for another policy of the same slot compiles and runs unchanged.
/// A sixth argument, boundary::rigid_walls (default) or boundary::no_walls, decides whether
/// the scene stores and computes walls at all.
///
/// One step (velocity Verlet): kick, drift (walls move, instability guard), force evaluation
/// (detection rebuild when some particle may have moved by more than skin/2; contact loop over
/// the persistent contact store; bond loop over the persistent bond store; wall loop; damping;
/// commit of contact states and breakage events in bond-key order), kick, end of step (time,
/// servo walls).
#ifndef LITHODEM_SCENE_SIMULATION_HPP
#define LITHODEM_SCENE_SIMULATION_HPP

#include <lithodem/boundary/wall.hpp>
#include <lithodem/contact/concepts.hpp>
#include <lithodem/contact/kernel.hpp>
#include <lithodem/contact/pair.hpp>
#include <lithodem/core/bond_store.hpp>
#include <lithodem/core/box.hpp>
#include <lithodem/core/config.hpp>
#include <lithodem/core/contact_store.hpp>
#include <lithodem/core/energy_ledger.hpp>
#include <lithodem/core/error.hpp>
#include <lithodem/core/pair_key.hpp>
#include <lithodem/core/particle_store.hpp>
#include <lithodem/core/space.hpp>
#include <lithodem/detect/brute_force.hpp>
#include <lithodem/detect/concepts.hpp>
#include <lithodem/integrate/concepts.hpp>
#include <lithodem/integrate/damping.hpp>
#include <lithodem/integrate/velocity_verlet.hpp>
#include <lithodem/scene/critical_step.hpp>
#include <lithodem/scene/event_log.hpp>
#include <lithodem/scene/step_view.hpp>
#include <lithodem/scene/thread_team.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

namespace lithodem {

/// Whether set_time_step() accepts a step above the critical-step estimate.
enum class time_step_check : std::uint8_t {
  checked,  ///< throw if dt exceeds the critical-step estimate
  /// Accept it. The instability guard still watches the run, but it catches only blow-ups
  /// that move a particle far in one step or overlap a pair deeply: an unstable mode capped by
  /// slip, or a pair flying apart with energy made from nothing, shows only in the energy
  /// ledger (docs/stability.md).
  allow_above_critical,
};

namespace detail {

struct empty_slot {};

// Stands in for a law the scene diagnosed as incomplete, so that the diagnostic stays the
// first error: a contact law that exerts nothing.
template <class Space>
struct placeholder_law {
  using space_type = Space;
  using scalar = typename Space::scalar;
  struct params_type {};
  struct contact_state {};
  explicit placeholder_law(const params_type& = {}) {}
  const params_type& params() const noexcept { return m_params; }
  contact::contact_result<Space, contact_state> contact(const contact::pair_geometry<Space>&,
                                                        const contact::pair_kinematics<Space>&,
                                                        scalar, const contact_state&) const {
    return {};
  }
  contact::pair_stiffness<scalar> stiffness(const contact::pair_geometry<Space>&) const {
    return {};
  }
  scalar elastic_energy(const contact::pair_geometry<Space>&, const contact_state&) const {
    return 0;
  }
  params_type m_params;
};

template <class P, class Space, bool Ok>
struct select_law {
  using type = placeholder_law<Space>;  // after a diagnosed error
};
template <class P, class Space>
struct select_law<P, Space, true> {
  using type = typename P::template bind<Space>;
};

template <class P, class Space, bool Ok>
struct select_detector {
  using type = detect::brute_force_detector<Space>;
};
template <class P, class Space>
struct select_detector<P, Space, true> {
  using type = typename P::template bind<Space>;
};

template <class I, class Space, bool Ok>
struct select_integrator {
  using type = integrate::velocity_verlet;
};
template <class I, class Space>
struct select_integrator<I, Space, true> {
  using type = integrate::bound_integrator_t<I, Space>;
};

template <class L, bool Bonded>
struct bond_state_of {
  using type = empty_slot;
};
template <class L>
struct bond_state_of<L, true> {
  using type = typename L::bond_state;
};

template <class T, bool Enabled>
using maybe = std::conditional_t<Enabled, T, empty_slot>;

template <class W, bool Ok>
struct walls_enabled : std::false_type {};  // placeholder after a diagnosed error
template <class W>
struct walls_enabled<W, true> : std::bool_constant<static_cast<bool>(W::enabled)> {};

}  // namespace detail

// The scene's bodies differ with OpenMP: its own inline namespace (core/config.hpp).
inline namespace LITHODEM_ABI_NAMESPACE {

/// A DEM scene.
/// \tparam Space        lithodem::space<D, S> (dim2, dim3, dim2f, dim3f).
/// \tparam DetectPolicy detection policy (detect::brute_force, detect::cell_grid, detect::rtree).
/// \tparam LawPolicy    contact law policy (contact::linear, contact::linear_rolling, bonded laws).
/// \tparam Integrator   integrator (integrate::velocity_verlet, symplectic_euler, odeint_*).
/// \tparam Damping      damping (damping::none, damping::local).
/// \tparam WallPolicy   boundary::rigid_walls (default) or boundary::no_walls.
template <class Space, class DetectPolicy, class LawPolicy,
          class Integrator = integrate::velocity_verlet, class Damping = integrate::no_damping,
          class WallPolicy = boundary::rigid_walls>
class simulation {
  static_assert(is_space_v<Space>,
                "simulation: the first template argument must be a lithodem::space, e.g. "
                "lithodem::dim2 or lithodem::space<3, float>");
  static constexpr bool s_law_ok = contact::diagnose_contact_law<LawPolicy, Space>();
  static constexpr bool s_detect_ok = detect::diagnose_detector<DetectPolicy, Space>();
  static constexpr bool s_integrator_ok = integrate::diagnose_integrator<Integrator, Space>();
  static constexpr bool s_damping_ok = integrate::diagnose_damping<Damping, Space>();
  static constexpr bool s_walls_ok = requires {
    { WallPolicy::enabled } -> std::convertible_to<bool>;
  };
  static_assert(s_walls_ok,
                "wall policy: needs 'static constexpr bool enabled' (use boundary::rigid_walls "
                "or boundary::no_walls)");

 public:
  using space_type = Space;
  using scalar = typename Space::scalar;
  using vec = typename Space::vec;
  using angvel = typename Space::angvel;
  using orientation = typename Space::orientation;
  static constexpr int dim = Space::dim;

  using law_type = typename detail::select_law<LawPolicy, Space, s_law_ok>::type;
  using law_params = typename law_type::params_type;
  using contact_state = typename law_type::contact_state;
  using detector_type = typename detail::select_detector<DetectPolicy, Space, s_detect_ok>::type;
  using integrator_type =
      typename detail::select_integrator<Integrator, Space, s_integrator_ok>::type;
  using damping_type = std::conditional_t<s_damping_ok, Damping, integrate::no_damping>;
  using wall_type = boundary::wall<Space>;

  /// True when the law carries bonds (bond store, bond loop, breakage events).
  static constexpr bool has_bonds = contact::bonded_law<law_type>;
  /// True when the scene has walls.
  static constexpr bool has_walls = detail::walls_enabled<WallPolicy, s_walls_ok>::value;
  using bond_state = typename detail::bond_state_of<law_type, has_bonds>::type;

 private:
  static constexpr bool s_kernels_ok = contact::kernel::diagnose_kernels<law_type>();

 public:
  /// True when the contact loop can hand its pairs to the law's pair kernel
  /// (contact/kernel.hpp: the law's member pair_kernel, e.g. the two-pair SSE2 kernel of
  /// contact::linear in 2D, double); unbonded laws only. At run time it is used while
  /// vectorised() is on, the kernel applies() to the law and the energy ledger is off.
  static constexpr bool has_pair_kernel =
      s_kernels_ok && contact::kernel::has_pair_kernel<law_type> && !has_bonds;
  /// True when the bond loop can hand its bonds to the law's bond kernel (the law's member
  /// bond_kernel, e.g. the two-bond SSE2 kernel of contact::jiang_bond in 2D, double), under
  /// the same run-time rules.
  static constexpr bool has_bond_kernel =
      s_kernels_ok && has_bonds && contact::kernel::has_bond_kernel<law_type>;

  /// A scene with the given law parameters, damping and integrator.
  explicit simulation(const law_params& params = {}, damping_type damping = {},
                      integrator_type integrator = {})
      : m_law(params), m_damping(damping), m_integrator(std::move(integrator)) {
    m_damping.validate();
  }

  // ------------------------------------------------------------------ set-up

  /// Sets the detection domain. Particles outside it make the next rebuild throw. Without a
  /// domain the scene uses the bounding box of its particles.
  void set_domain(const box<Space>& b) {
    check::finite_vector("domain.lo", b.lo);
    check::finite_vector("domain.hi", b.hi);
    for (int d = 0; d < dim; ++d) {
      if (!(b.hi[d] > b.lo[d]))
        throw invalid_parameter("domain.hi[" + std::to_string(d) + "]", b.hi[d],
                                "> domain.lo[" + std::to_string(d) +
                                    "] (= " + std::to_string(b.lo[d]) + ")");
    }
    m_domain = b;
    m_domain_fixed = true;
    invalidate();
  }
  /// The detection domain (the automatic one after the first rebuild if none was set).
  const box<Space>& domain() const noexcept { return m_domain; }

  /// Adds a particle of radius r (m) and density rho (kg/m^3); returns its stable id.
  /// \throws invalid_parameter for non-positive radius or density, or non-finite state.
  particle_id add_particle(const vec& x, scalar radius, scalar density, const vec& v = vec::Zero(),
                           const angvel& w = geom::zero_angvel<Space>()) {
    check::positive("particle.radius", radius);
    check::positive("particle.density", density);
    const scalar m = particle_store<Space>::mass_of(radius, density);
    return add_particle_with_mass(x, radius, m, particle_store<Space>::inertia_of(radius, m), v, w);
  }
  /// Adds a particle with explicit mass (kg) and moment of inertia (kg m^2).
  particle_id add_particle_with_mass(const vec& x, scalar radius, scalar mass, scalar inertia,
                                     const vec& v = vec::Zero(),
                                     const angvel& w = geom::zero_angvel<Space>()) {
    const particle_id id = m_particles.add(x, radius, mass, inertia, v, w);
    invalidate();
    return id;
  }
  /// Removes the particles for which pred(slot) is true; their contacts and bonds go too.
  template <class Pred>
  std::size_t remove_particles(Pred&& pred) {
    const std::size_t n = m_particles.remove_if(std::forward<Pred>(pred));
    if (n > 0) {
      if constexpr (has_bonds)
        m_bonds.refresh_slots([&](particle_id id) { return m_particles.slot_of(id); });
      invalidate();
    }
    return n;
  }
  /// The particles. After moving particles or changing radii by hand, call invalidate().
  particle_store<Space>& particles() noexcept { return m_particles; }
  const particle_store<Space>& particles() const noexcept { return m_particles; }
  /// Marks contacts and forces stale: the next step rebuilds detection and re-evaluates
  /// forces without advancing the contact history.
  void invalidate() noexcept {
    m_needs_rebuild = true;
    m_forces_valid = false;
  }

  /// Adds a wall; returns its index.
  std::size_t add_wall(const wall_type& w) requires has_walls {
    w.validate();
    m_walls.push_back(w);
    invalidate();
    return m_walls.size() - 1;
  }
  /// Removes wall k (later walls shift down by one); the other walls keep their contacts.
  void remove_wall(std::size_t k) requires has_walls {
    if (k >= m_walls.size())
      throw invalid_parameter("wall index", static_cast<double>(k),
                              "[0, " + std::to_string(m_walls.size()) + ")");
    m_walls.erase(m_walls.begin() + static_cast<std::ptrdiff_t>(k));
    std::vector<pair_candidate> kept;
    std::vector<contact_state> states;
    const auto& keys = m_wall_contacts.keys();
    for (std::size_t c = 0; c < keys.size(); ++c) {
      if (keys[c].lo == k) continue;
      pair_key nk = keys[c];
      if (nk.lo > k) --nk.lo;
      kept.push_back({nk, m_wall_contacts.slots_i()[c], m_wall_contacts.slots_j()[c]});
      states.push_back(m_wall_contacts.state(c));
    }
    m_wall_contacts.clear();
    m_wall_contacts.merge(kept);
    for (std::size_t c = 0; c < kept.size(); ++c) m_wall_contacts.set_state(c, states[c]);
    invalidate();
  }
  /// Wall k.
  wall_type& wall(std::size_t k) requires has_walls { return m_walls.at(k); }
  const wall_type& wall(std::size_t k) const requires has_walls { return m_walls.at(k); }
  /// All walls.
  std::vector<wall_type>& walls() requires has_walls { return m_walls; }
  const std::vector<wall_type>& walls() const requires has_walls { return m_walls; }

  /// Body force per unit mass (m/s^2), acting on the physical mass.
  void set_gravity(const vec& g) {
    check::finite_vector("gravity", g);
    m_gravity = g;
    m_forces_valid = false;
  }
  /// Current gravity (m/s^2).
  const vec& gravity() const noexcept { return m_gravity; }

  /// Applies a constant external force (N) and torque (N m) to particle \p id, added at every
  /// force evaluation until changed or cleared. Replaces an earlier load on the same particle.
  void apply_load(particle_id id, const vec& force,
                  const angvel& torque = geom::zero_angvel<Space>()) {
    if (m_particles.slot_of(id) == npos32)
      throw invalid_parameter("apply_load.id", id, "the id of an existing particle");
    check::finite_vector("apply_load.force", force);
    check::finite_vector("apply_load.torque", torque);
    for (auto& l : m_loads) {
      if (l.id == id) {
        l.force = force;
        l.torque = torque;
        m_forces_valid = false;
        return;
      }
    }
    m_loads.push_back({id, force, torque});
    m_forces_valid = false;
  }
  /// Removes every external load.
  void clear_loads() noexcept {
    m_loads.clear();
    m_forces_valid = false;
  }
  /// The external loads (particle id, force, torque).
  struct load {
    particle_id id;  ///< loaded particle
    vec force;       ///< force (N)
    angvel torque;   ///< torque (N m)
  };
  const std::vector<load>& loads() const noexcept { return m_loads; }

  /// The contact law.
  const law_type& law() const noexcept { return m_law; }
  /// Replaces the law parameters (validated).
  void set_law_params(const law_params& p) {
    m_law = law_type(p);
    m_forces_valid = false;
  }
  /// The damping policy (its parameters may be changed between steps; validate() is called).
  const damping_type& damping() const noexcept { return m_damping; }
  /// Replaces the damping policy.
  void set_damping(const damping_type& d) {
    d.validate();
    m_damping = d;
    m_forces_valid = false;
  }
  /// The integrator.
  integrator_type& integrator() noexcept { return m_integrator; }

  // ------------------------------------------------------------------ bonds

  /// Installs a bond, with stress-free reference geometry, at every pair whose gap is at
  /// most gap_tolerance (m) (0: touching pairs only). Already bonded pairs are kept. Returns
  /// the number of new bonds.
  std::size_t install_bonds(scalar gap_tolerance = 0) requires has_bonds {
    check::non_negative("install_bonds.gap_tolerance", gap_tolerance);
    m_pairs.clear();
    prepare_domain();
    // The detectors keep pairs strictly closer than r_a + r_b + skin: search a little wider so
    // that exactly touching pairs are found at gap_tolerance = 0; the test below decides, and
    // accepts gaps of a few rounding errors (a touching lattice built with sqrt(3)).
    const scalar slack = scalar(16) * std::numeric_limits<scalar>::epsilon();
    m_detector.find_pairs(m_particles, m_domain,
                          gap_tolerance * scalar(1.0001) + scalar(1e-6) * m_particles.min_radius(),
                          m_pairs);
    std::vector<pair_candidate> bonded;
    std::vector<bond_state> states;
    const auto& x = m_particles.positions();
    const auto& r = m_particles.radii();
    const auto& ids = m_particles.ids();
    for (const auto& p : m_pairs) {
      const vec dx = x[p.b] - x[p.a];
      const scalar d = dx.norm();
      const scalar rs = r[p.a] + r[p.b];
      if (d - rs > gap_tolerance + slack * rs) continue;
      bonded.push_back(candidate_of(p.a, p.b, ids));
      const auto& c = bonded.back();
      states.push_back(m_law.install(geometry(c.slot_i, c.slot_j)));
    }
    const std::size_t added = m_bonds.insert(bonded, states);
    invalidate();
    return added;
  }
  /// Installs one bond between two particles, whatever their distance.
  bool install_bond(particle_id a, particle_id b) requires has_bonds {
    const slot_index sa = m_particles.slot_of(a), sb = m_particles.slot_of(b);
    if (sa == npos32)
      throw invalid_parameter("install_bond.a", a, "the id of an existing particle");
    if (sb == npos32 || a == b)
      throw invalid_parameter("install_bond.b", b, "the id of another existing particle");
    const pair_candidate c = candidate_of(sa, sb, m_particles.ids());
    const std::vector<pair_candidate> one{c};
    const std::vector<bond_state> st{m_law.install(geometry(c.slot_i, c.slot_j))};
    const bool added = m_bonds.insert(one, st) == 1;
    invalidate();
    return added;
  }
  /// The intact bonds.
  const bond_store<bond_state>& bonds() const requires has_bonds { return m_bonds; }
  /// Number of intact bonds (0 for a law without bonds).
  std::size_t bond_count() const noexcept {
    if constexpr (has_bonds) return m_bonds.size();
    return 0;
  }
  /// Breakage events so far.
  const event_log<Space>& events() const noexcept { return m_events; }
  /// Forgets the breakage events recorded so far (the bonds stay broken).
  void clear_events() noexcept { m_events.clear(); }

  // ------------------------------------------------------------------ time step

  /// Critical time step (s) of the current configuration: a Gershgorin bound of the largest
  /// eigenfrequency of the stiffness matrix, built from every touching contact and bond
  /// (normal, tangential with the rotation coupling, rolling) and, for particles without a
  /// contact, one contact with an identical partner; dt_c = 2/omega_max, reduced by
  /// sqrt(1 + zeta^2) - zeta for dashpots of damping ratio zeta. See docs/conventions.md.
  scalar critical_time_step() {
    if (m_needs_rebuild) rebuild();
    return estimate_critical_step().dt;
  }
  /// Sets the time step (s).
  /// \throws invalid_parameter if dt <= 0, or dt exceeds the critical-step estimate without
  /// time_step_check::allow_above_critical.
  void set_time_step(scalar dt, time_step_check chk = time_step_check::checked) {
    check::positive("time_step", dt);
    // Always estimate: the instability guard suggests safety x this estimate, also for a step
    // set above it on purpose.
    const scalar crit = critical_time_step();
    if (chk == time_step_check::checked) {
      if (dt > crit) {
        std::ostringstream os;
        os.precision(6);
        os << "(0, " << crit
           << "] s (the critical-step estimate); pass time_step_check::allow_above_critical "
              "to override";
        throw invalid_parameter("time_step", dt, os.str());
      }
    }
    m_dt = dt;
  }
  /// Sets the time step to safety x the critical-step estimate; returns it.
  /// \throws invalid_parameter when the estimate is not finite: a scene with no free particle
  ///         (empty, or every particle fixed) has no critical step; set one with
  ///         set_time_step().
  scalar set_time_step_from_critical(scalar safety = scalar(0.5)) {
    check::in_closed("time_step_safety", safety, 1e-9, 1.0);
    const scalar crit = critical_time_step();
    if (!(std::isfinite(crit) && crit > 0)) {
      std::ostringstream os;
      os << "finite and > 0, but none of the scene's " << m_particles.size()
         << " particles is free to move (an empty scene, or every particle fixed): add free "
            "particles first, or set the step with set_time_step(dt)";
      throw invalid_parameter("critical time step estimate (s)", static_cast<double>(crit),
                              os.str());
    }
    m_safety = safety;
    m_dt = safety * crit;
    return m_dt;
  }
  /// Current time step (s), 0 until set.
  scalar time_step() const noexcept { return m_dt; }
  /// Simulated time (s).
  double time() const noexcept { return m_time; }
  /// Number of steps taken.
  std::uint64_t step_count() const noexcept { return m_step; }

  // ------------------------------------------------------------------ settings

  /// Verlet skin (m): pairs closer than r_a + r_b + skin are candidates; detection is rebuilt
  /// when some particle may have moved by more than skin/2. Default: 0.3 x smallest radius.
  void set_skin(scalar s) {
    check::positive("skin", s);
    m_skin = s;
    m_skin_auto = false;
    m_needs_rebuild = true;
  }
  /// Current skin (m).
  scalar skin() const noexcept { return m_skin; }
  /// Density scaling (>= 1 for quasi-static runs): inertial masses become factor x physical.
  void set_density_scaling(scalar factor) {
    m_particles.set_mass_scale(factor);
    m_forces_valid = false;
  }
  /// Number of threads of the force loop and of the per-particle passes (integration,
  /// force initialisation; 1 unless compiled with OpenMP). The trajectory is the same bits
  /// for any thread count and any split of the work (thread_shares()) where the compiler
  /// forms no fused multiply-add (generic x86-64 builds; with -march=native to rounding);
  /// with the energy ledger on, its sums are per thread and agree to rounding.
  void set_threads(int n) {
#if LITHODEM_HAS_OPENMP
    if (n < 1) throw invalid_parameter("threads", n, ">= 1");
#else
    if (n != 1) throw invalid_parameter("threads", n, "1 (lithodem was compiled without OpenMP)");
#endif
    m_threads = n;
    // A detector that can search on several threads (detect::cell_grid) gets the same count.
    if constexpr (requires(detector_type & d) { d.set_threads(1); }) m_detector.set_threads(n);
  }
  /// Number of threads of the force loop and of the per-particle passes.
  int threads() const noexcept { return m_threads; }
  /// Lets the contact and bond loops use their two-pair SSE2 kernels where they apply
  /// (has_pair_kernel, has_bond_kernel; on by default). The kernels compute the scalar path's
  /// IEEE operations in the same order: switching them off changes no bit of the trajectory
  /// (in builds that do not contract a x b + c into fused multiply-adds), only the speed.
  void set_vectorised(bool on) noexcept { m_vectorised = on; }
  /// True when the two-pair kernels may be used (see set_vectorised()).
  bool vectorised() const noexcept { return m_vectorised; }
  /// Instability guard: a particle moving more than displacement_ratio x the smallest radius
  /// in one step, or an overlap above overlap_ratio x the smaller radius, stops the run.
  void set_guard(scalar displacement_ratio, scalar overlap_ratio) {
    check::positive("guard.displacement_ratio", displacement_ratio);
    check::positive("guard.overlap_ratio", overlap_ratio);
    m_guard_disp = displacement_ratio;
    m_guard_overlap = overlap_ratio;
  }
  /// Precision check: every detection rebuild throws domain_error when the spacing of the
  /// scalar at the particle farthest from the origin, epsilon x max |x_d|, exceeds ratio x the
  /// smallest radius. The default, 1e-4, resolves a contact overlap of 1 % of a radius to 1 %:
  /// in float it allows coordinates up to about 840 x the smallest radius, in double about
  /// 4.5e11 x. +infinity turns the check off. See docs/stability.md.
  /// \throws invalid_parameter unless ratio > 0.
  void set_precision_limit(scalar ratio) {
    if (!(ratio > 0))
      throw invalid_parameter("precision_limit", static_cast<double>(ratio),
                              "> 0 (+infinity turns the check off)");
    m_precision_limit = ratio;
  }
  /// The precision limit (see set_precision_limit()).
  scalar precision_limit() const noexcept { return m_precision_limit; }

  /// Starts (or restarts) the energy ledger: accumulated terms reset, reference = balance now.
  void enable_energy_ledger(bool on = true) {
    m_track = on;
    m_acc = {};
    if (on) {
      if (!m_forces_valid) evaluate_initial_forces();
      m_acc.reference = 0;
      m_acc.reference = energy().balance();
    }
  }
  /// True while the energy ledger is accumulating.
  bool energy_ledger_enabled() const noexcept { return m_track; }
  /// The energy ledger now (kinetic and elastic terms computed on the spot).
  energy_ledger energy() {
    if (m_needs_rebuild) rebuild();
    energy_ledger e = m_acc;
    const auto& v = m_particles.velocities();
    const auto& w = m_particles.omegas();
    const auto& im = m_particles.inverse_inertial_masses();
    const auto& ii = m_particles.inverse_inertial_inertias();
    for (std::size_t s = 0; s < m_particles.size(); ++s) {
      e.kinetic_translation += 0.5 * static_cast<double>(v[s].squaredNorm() / im[s]);
      e.kinetic_rotation += 0.5 * static_cast<double>(geom::angvel_norm2(w[s]) / ii[s]);
    }
    const auto& cs = m_contacts;
    for (std::size_t c = 0; c < cs.size(); ++c) {
      if constexpr (has_bonds) {
        if (m_contact_bond[c] != npos32) continue;
      }
      const auto g = geometry(cs.slots_i()[c], cs.slots_j()[c]);
      if (g.overlap > 0)
        e.elastic_contact += static_cast<double>(m_law.elastic_energy(g, cs.state(c)));
    }
    if constexpr (has_bonds) {
      for (std::size_t b = 0; b < m_bonds.size(); ++b) {
        const auto g = geometry(m_bonds.slots_i()[b], m_bonds.slots_j()[b]);
        e.elastic_bond += static_cast<double>(m_law.bond_energy(g, m_bonds.states()[b]));
        const std::uint32_t c = m_bond_contact[b];
        if (c != npos32 && g.overlap > 0)
          e.elastic_contact += static_cast<double>(m_law.elastic_energy(g, cs.state(c)));
      }
    }
    if constexpr (has_walls) {
      for (std::size_t c = 0; c < m_wall_contacts.size(); ++c) {
        const auto& key = m_wall_contacts.keys()[c];
        const auto g = wall_geometry(m_walls[key.lo], m_wall_contacts.slots_i()[c], 0);
        if (g.overlap > 0)
          e.elastic_contact +=
              static_cast<double>(m_law.elastic_energy(g, m_wall_contacts.state(c)));
      }
    }
    return e;
  }

  // ------------------------------------------------------------------ running

  /// Advances one time step with the integrator.
  void step() {
    static_assert(integrate::integrator_steps<integrator_type, step_view<simulation>>,
                  "integrator: needs 'template <class System> void step(System& sys)' (see "
                  "integrate/concepts.hpp for the system interface)");
    if constexpr (integrate::integrator_steps<integrator_type, step_view<simulation>>) {
      step_view<simulation> view(*this);
      m_integrator.step(view);
    }
  }
  /// Advances n steps.
  void run(std::uint64_t n) {
    for (std::uint64_t k = 0; k < n; ++k) step();
  }
  /// Advances n steps, calling observer(*this) after each.
  template <class Observer>
  void run(std::uint64_t n, Observer&& observer) {
    for (std::uint64_t k = 0; k < n; ++k) {
      step();
      observer(*this);
    }
  }

  /// The contact store (candidate pairs of the last rebuild and their states).
  const contact_store<contact_state>& contacts() const noexcept { return m_contacts; }
  /// The wall-contact store (keys: lo = wall index, hi = particle id).
  const contact_store<contact_state>& wall_contacts() const requires has_walls {
    return m_wall_contacts;
  }
  /// Number of touching particle pairs (bonded ones included) at the last force evaluation.
  std::size_t touching_contacts() const noexcept { return m_touching; }
  /// Number of detection rebuilds so far.
  std::uint64_t rebuild_count() const noexcept { return m_rebuilds; }
  /// Each thread's share of the last multi-thread force pass (fractions of the contacts,
  /// bonds and particles, summing to 1; empty before one). Unless fixed (set_thread_shares)
  /// or the energy ledger is on (even shares), the shares follow the threads' measured
  /// speeds. The forces do not depend on them: a team adds each particle's pair forces in
  /// the one-thread order, so results are the same bits for any shares and thread count.
  std::vector<double> thread_shares() const { return m_team.shares(); }
  /// Particles whose pair forces the last multi-thread force pass gathered from the pair
  /// records because their pairs lie in more than one thread's share (0 after a one-thread
  /// pass). A diagnostic of particle order: with ids that follow space (as sample
  /// preparation numbers them) a band of a few rows at each boundary, with ids scattered
  /// over space nearly every particle (correct, slower).
  std::size_t shared_particles() const noexcept { return m_team_pass ? m_team.shared_count() : 0; }
  /// Fixes the threads' shares of the force pass and of the per-particle passes (one
  /// positive weight per thread, normalised; used while the team has that many threads), or,
  /// given an empty vector, returns to shares that follow the measured speeds (the default).
  void set_thread_shares(std::vector<double> shares) {
    for (std::size_t t = 0; t < shares.size(); ++t) {
      if (!(shares[t] > 0) || !std::isfinite(shares[t]))
        throw invalid_parameter("thread_shares[" + std::to_string(t) + "]", shares[t],
                                "finite and > 0");
    }
    m_team.fix_shares(std::move(shares));  // replan at the next pass
  }
  /// Mean contact force magnitude (N) over touching contacts, bonds and wall contacts, from
  /// the current state (the laws are evaluated without advancing their history).
  double mean_contact_force() {
    if (m_needs_rebuild) rebuild();
    double sum = 0;
    std::size_t count = 0;
    for (std::size_t c = 0; c < m_contacts.size(); ++c) {
      if constexpr (has_bonds) {
        if (m_contact_bond[c] != npos32) continue;
      }
      const slot_index i = m_contacts.slots_i()[c], j = m_contacts.slots_j()[c];
      const auto g = geometry(i, j);
      if (!(g.overlap > 0)) continue;
      sum += static_cast<double>(
          m_law.contact(g, make_kinematics(i, j, g), scalar(0), m_contacts.state(c))
              .f.force.norm());
      ++count;
    }
    if constexpr (has_bonds) {
      for (std::size_t b = 0; b < m_bonds.size(); ++b) {
        const slot_index i = m_bonds.slots_i()[b], j = m_bonds.slots_j()[b];
        const auto g = geometry(i, j);
        const std::uint32_t c = m_bond_contact[b];
        const contact_state cs = c != npos32 ? m_contacts.state(c) : contact_state{};
        sum += static_cast<double>(
            m_law.bonded(g, make_kinematics(i, j, g), scalar(0), cs, m_bonds.states()[b])
                .f.force.norm());
        ++count;
      }
    }
    if constexpr (has_walls) {
      for (const auto& w : m_walls) {
        sum += static_cast<double>(w.force.norm());
        count += w.contacts > 0 ? w.contacts : 0;
      }
    }
    return count > 0 ? sum / static_cast<double>(count) : 0.0;
  }
  /// PFC's mechanical ratio: mean magnitude of the particles' resultant forces (last force
  /// evaluation) over the mean contact force. Tends to 0 at static equilibrium; particles
  /// without contacts (rattlers) carry no resultant force without gravity and so do not hold
  /// it up, unlike a kinetic-energy criterion. Returns 0 when nothing touches and nothing is
  /// pushed, +infinity when resultant forces act but no contact force does.
  double mechanical_ratio() {
    if (!m_forces_valid) evaluate_initial_forces();
    const auto& f = m_particles.forces();
    double sum = 0;
    for (std::size_t s = 0; s < m_particles.size(); ++s) sum += static_cast<double>(f[s].norm());
    const double mean_f =
        m_particles.size() > 0 ? sum / static_cast<double>(m_particles.size()) : 0.0;
    const double mean_c = mean_contact_force();
    if (mean_c > 0) return mean_f / mean_c;
    // No contact force to compare with: at rest only if nothing is pushed either (a pair
    // whose dashpot cancels its spring must not count as equilibrium).
    return mean_f > 0 ? std::numeric_limits<double>::infinity() : 0.0;
  }

  /// Brings the contact store up to date with the current positions now.
  void update_contacts() {
    if (m_needs_rebuild) rebuild();
  }

  /// Geometry of the pair (slot_i, slot_j) at the current positions (i must be the smaller id).
  contact::pair_geometry<Space> geometry(slot_index i, slot_index j) const {
    const auto& x = m_particles.positions();
    const vec dx = x[j] - x[i];
    const scalar d = dx.norm();
    return make_geometry(i, j, dx, d);
  }

  // ------------------------------------------------------------------ integrator protocol
  // Private: the scene hands its integrator a step_view (scene/step_view.hpp), which forwards
  // these calls; users of the scene do not see them.

 private:
  friend class step_view<simulation>;

  /// Makes the forces of the current state available (evaluates them, without advancing the
  /// contact history, if the scene changed since the last evaluation).
  void begin_step() {
    if (!(m_dt > 0 && std::isfinite(m_dt)))
      throw invalid_parameter("time_step", m_dt,
                              "finite and > 0: call set_time_step() or "
                              "set_time_step_from_critical() first");
    if constexpr (has_walls) {
      // Walls may be reconfigured through wall(k) between steps (servo set-up): check them.
      for (const auto& w : m_walls) w.validate();
    }
    if (!m_forces_valid) evaluate_initial_forces();
  }
  /// v += h F / m and omega += h T / I on the free degrees of freedom.
  void kick(scalar h) {
    // Raw pointers: Eigen's vector stores may alias anything, so the std::vector data
    // pointers would otherwise be reloaded at every particle.
    vec* const v = m_particles.velocities().data();
    angvel* const w = m_particles.omegas().data();
    const vec* const f = m_particles.forces().data();
    const angvel* const t = m_particles.torques().data();
    const scalar* const im = m_particles.inverse_inertial_masses().data();
    const scalar* const ii = m_particles.inverse_inertial_inertias().data();
    const std::uint8_t* const fx = m_particles.fixities().data();
    for_particles([=](int, std::size_t begin, std::size_t end) {
      kick_block(v, w, f, t, im, ii, fx, h, begin, end);
    });
  }
  /// x += h v, rotation += h omega, walls move; checks the state (instability guard) and
  /// schedules a detection rebuild when needed.
  void drift(scalar h) {
    vec* const x = m_particles.positions().data();
    orientation* const q = m_particles.rotations().data();
    const vec* const v = m_particles.velocities().data();
    const angvel* const w = m_particles.omegas().data();
    const scalar* const r = m_particles.radii().data();
    // vmax2: fastest translation; spin2: fastest surface speed of a rotation (omega r)^2;
    // sum: a NaN or infinity anywhere poisons it (std::max would silently drop a NaN).
    // One partial per thread, combined in thread order (max is exact; the sum only feeds
    // the finiteness test).
    motion_partial* const part = motion_partials();
    for_particles([=](int k, std::size_t begin, std::size_t end) {
      part[k] = drift_block(x, q, v, w, r, h, begin, end);
    });
    finish_drift(h);
  }
  /// kick(hk) followed by drift(hd) in one pass over the particles (the same operations on
  /// each particle in the same order, so the same bits; velocity Verlet's first half-step).
  void kick_drift(scalar hk, scalar hd) {
    vec* const x = m_particles.positions().data();
    orientation* const q = m_particles.rotations().data();
    vec* const v = m_particles.velocities().data();
    angvel* const w = m_particles.omegas().data();
    const vec* const f = m_particles.forces().data();
    const angvel* const t = m_particles.torques().data();
    const scalar* const im = m_particles.inverse_inertial_masses().data();
    const scalar* const ii = m_particles.inverse_inertial_inertias().data();
    const std::uint8_t* const fx = m_particles.fixities().data();
    const scalar* const r = m_particles.radii().data();
    motion_partial* const part = motion_partials();
    for_particles([=](int k, std::size_t begin, std::size_t end) {
      part[k] = kick_drift_block(x, q, v, w, f, t, im, ii, fx, r, hk, hd, begin, end);
    });
    finish_drift(hd);
  }

  // The bookkeeping of a drift over h after the particle pass: reduction of the thread
  // partials, body-force work, instability guard, walls, rebuild schedule.
  void finish_drift(scalar h) {
    const motion_partial* const part = m_motion_part.data();
    const vec* const v = m_particles.velocities().data();
    const angvel* const w = m_particles.omegas().data();
    const std::size_t n = m_particles.size();
    scalar vmax2 = 0, spin2 = 0, sum = 0;
    for (int t = 0; t < m_particle_team; ++t) {
      vmax2 = std::max(vmax2, part[t].vmax2);
      spin2 = std::max(spin2, part[t].spin2);
      sum += part[t].sum;
    }
    if (m_track) {
      const auto& m = m_particles.masses();
      double work = 0;
      for (std::size_t s = 0; s < n; ++s) work += static_cast<double>(m[s] * m_gravity.dot(v[s]));
      for (const auto& l : m_loads) {
        const slot_index s = m_particles.slot_of(l.id);
        if (s == npos32) continue;
        work += static_cast<double>(l.force.dot(v[s]));
        if constexpr (dim == 2) {
          work += static_cast<double>(l.torque * w[s]);
        } else {
          work += static_cast<double>(l.torque.dot(w[s]));
        }
      }
      m_acc.body_force_work += work * static_cast<double>(h);
    }
    const scalar vmax = std::sqrt(vmax2);
    guard_motion(vmax2, spin2, sum, h);
    move_walls(h);
    m_last_vmax = vmax;
    note_displacement(vmax * h);
  }

  /// Forces at the current state; contact states are committed (the step's evaluation).
  void evaluate_forces() {
    compute_forces<true>(m_dt, scalar(0));
    m_forces_valid = true;
  }
  /// evaluate_forces() followed by kick(h): the same operations on each particle in the same
  /// order, so the same bits. A thread team kicks its particle blocks inside the force pass
  /// (after their damping), one parallel region fewer per step (velocity Verlet's second
  /// half-step).
  void evaluate_forces_and_kick(scalar h) {
    const bool kicked = compute_forces<true>(m_dt, scalar(0), h);
    m_forces_valid = true;
    if (!kicked) kick(h);
  }
  /// Advances time and the step counter, updates servo walls.
  void end_step() {
    m_time += static_cast<double>(m_dt);
    ++m_step;
    update_servos();
  }

  /// Number of scalars in the packed state (x, rotation, v, omega).
  std::size_t state_size() const noexcept {
    constexpr std::size_t rot = dim == 2 ? 1 : 4;
    return m_particles.size() * (2 * dim + rot + (dim == 2 ? 1 : 3));
  }
  /// Packs positions, orientations, velocities and angular velocities into y.
  template <class Vector>
  void pack_state(Vector& y) const {
    y.resize(state_size());
    std::size_t k = 0;
    const auto& x = m_particles.positions();
    const auto& q = m_particles.rotations();
    const auto& v = m_particles.velocities();
    const auto& w = m_particles.omegas();
    for (std::size_t s = 0; s < m_particles.size(); ++s) {
      for (int d = 0; d < dim; ++d) y[k++] = x[s][d];
      if constexpr (dim == 2) {
        y[k++] = q[s];
      } else {
        y[k++] = q[s].w();
        y[k++] = q[s].x();
        y[k++] = q[s].y();
        y[k++] = q[s].z();
      }
      for (int d = 0; d < dim; ++d) y[k++] = v[s][d];
      if constexpr (dim == 2) {
        y[k++] = w[s];
      } else {
        for (int d = 0; d < 3; ++d) y[k++] = w[s][d];
      }
    }
  }
  /// Writes a packed state back into the particle store (quaternions normalised).
  template <class Vector>
  void unpack_state(const Vector& y) {
    std::size_t k = 0;
    auto& x = m_particles.positions();
    auto& q = m_particles.rotations();
    auto& v = m_particles.velocities();
    auto& w = m_particles.omegas();
    for (std::size_t s = 0; s < m_particles.size(); ++s) {
      for (int d = 0; d < dim; ++d) x[s][d] = y[k++];
      if constexpr (dim == 2) {
        q[s] = y[k++];
      } else {
        q[s] = Eigen::Quaternion<scalar>(y[k], y[k + 1], y[k + 2], y[k + 3]).normalized();
        k += 4;
      }
      for (int d = 0; d < dim; ++d) v[s][d] = y[k++];
      if constexpr (dim == 2) {
        w[s] = y[k++];
      } else {
        for (int d = 0; d < 3; ++d) w[s][d] = y[k++];
      }
    }
  }
  /// Forces at the current (trial) state without committing contact states: incremental
  /// springs see the motion of the last `offset` seconds, walls sit at their committed
  /// position plus velocity x offset. Used by multi-stage integrators.
  void evaluate_trial_forces(scalar offset) { compute_forces<false>(offset, offset); }
  /// Time derivative of the packed state from the forces in the store.
  template <class Vector>
  void state_derivative(Vector& dydt) const {
    dydt.resize(state_size());
    std::size_t k = 0;
    const auto& q = m_particles.rotations();
    const auto& v = m_particles.velocities();
    const auto& w = m_particles.omegas();
    const auto& f = m_particles.forces();
    const auto& t = m_particles.torques();
    const auto& im = m_particles.inverse_inertial_masses();
    const auto& ii = m_particles.inverse_inertial_inertias();
    const auto& fx = m_particles.fixities();
    for (std::size_t s = 0; s < m_particles.size(); ++s) {
      for (int d = 0; d < dim; ++d) dydt[k++] = v[s][d];
      if constexpr (dim == 2) {
        dydt[k++] = w[s];
      } else {
        const Eigen::Quaternion<scalar> wq(0, w[s][0], w[s][1], w[s][2]);
        const Eigen::Quaternion<scalar> qd = wq * q[s];
        dydt[k++] = scalar(0.5) * qd.w();
        dydt[k++] = scalar(0.5) * qd.x();
        dydt[k++] = scalar(0.5) * qd.y();
        dydt[k++] = scalar(0.5) * qd.z();
      }
      for (int d = 0; d < dim; ++d) dydt[k++] = (fx[s] & (1u << d)) ? scalar(0) : f[s][d] * im[s];
      const bool rot_fixed = fx[s] & fix_rotation;
      if constexpr (dim == 2) {
        dydt[k++] = rot_fixed ? scalar(0) : t[s] * ii[s];
      } else {
        for (int d = 0; d < 3; ++d) dydt[k++] = rot_fixed ? scalar(0) : t[s][d] * ii[s];
      }
    }
  }
  /// Book-keeping after an integrator moved the particles itself from y0 over one step of h:
  /// walls move, displacement is accounted for detection, the instability guard runs.
  template <class Vector>
  void finish_external_step(const Vector& y0, scalar h) {
    scalar dmax2 = 0, vmax2 = 0, spin2 = 0, sum = 0;
    const auto& x = m_particles.positions();
    const auto& v = m_particles.velocities();
    const auto& w = m_particles.omegas();
    const auto& rad = m_particles.radii();
    const std::size_t stride = state_size() / std::max<std::size_t>(1, m_particles.size());
    for (std::size_t s = 0; s < m_particles.size(); ++s) {
      vec x0;
      for (int d = 0; d < dim; ++d) x0[d] = y0[s * stride + d];
      dmax2 = std::max(dmax2, (x[s] - x0).squaredNorm());
      const scalar v2 = v[s].squaredNorm(), w2 = geom::angvel_norm2(w[s]);
      vmax2 = std::max(vmax2, v2);
      spin2 = std::max(spin2, w2 * rad[s] * rad[s]);
      sum += v2 + w2 + (x[s] - x0).squaredNorm();
      if (m_track)
        m_acc.body_force_work +=
            static_cast<double>(m_particles.masses()[s] * m_gravity.dot(x[s] - x0));
    }
    if (m_track) {
      for (const auto& l : m_loads) {
        const slot_index s = m_particles.slot_of(l.id);
        if (s == npos32) continue;
        vec x0;
        for (int d = 0; d < dim; ++d) x0[d] = y0[s * stride + d];
        m_acc.body_force_work += static_cast<double>(l.force.dot(x[s] - x0));
      }
    }
    guard_motion(std::max(vmax2, dmax2 / (h * h)), spin2, sum, h);
    move_walls(h);
    m_last_vmax = std::sqrt(vmax2);
    note_displacement(std::sqrt(dmax2));
  }

 public:
  // ------------------------------------------------------------------ checkpoint

  /// Visits the complete dynamic state (checkpointing; io/checkpoint.hpp). The visitor has
  /// `array(name, std::vector<T>&)` and `value(name, T&)`.
  template <class Visitor>
  void visit_state(Visitor& v) {
    auto arr = [&](const char* name, auto& vecref) { v.array(name, vecref); };
    m_particles.visit_arrays(arr);
    m_contacts.visit_arrays("contacts", arr);
    if constexpr (has_bonds) {
      m_bonds.visit_arrays("bonds", arr);
      v.array("bond_contact", m_bond_contact);
      v.array("contact_bond", m_contact_bond);
    }
    if constexpr (has_walls) {
      v.array("walls", m_walls);
      m_wall_contacts.visit_arrays("wall_contacts", arr);
    }
    m_events.visit_arrays(arr);
    particle_id next_id = m_particles.id_bound();
    scalar mass_scale = m_particles.mass_scale();
    v.value("next_id", next_id);
    v.value("mass_scale", mass_scale);
    v.value("domain", m_domain);
    v.value("domain_fixed", m_domain_fixed);
    v.value("gravity", m_gravity);
    v.array("loads", m_loads);
    v.value("dt", m_dt);
    v.value("safety", m_safety);
    v.value("time", m_time);
    v.value("step", m_step);
    v.value("skin", m_skin);
    v.value("skin_auto", m_skin_auto);
    v.value("disp_accum", m_disp_accum);
    v.value("wall_disp_accum", m_wall_disp_accum);
    v.value("last_vmax", m_last_vmax);
    v.value("r_min", m_r_min);
    v.value("needs_rebuild", m_needs_rebuild);
    v.value("forces_valid", m_forces_valid);
    v.value("touching", m_touching);
    v.value("rebuilds", m_rebuilds);
    v.value("track", m_track);
    v.value("ledger", m_acc);
    v.value("guard_disp", m_guard_disp);
    v.value("guard_overlap", m_guard_overlap);
    m_particles.restore_after_read(next_id, mass_scale);
    ++m_topology;  // the stores may have been read
  }

 private:
  struct pending_break {
    std::uint32_t bond;
    contact::failure_mode mode;
    double energy;
    vec position;
  };
  struct pass_acc {
    double friction = 0, dashpot = 0, breakage = 0;
    std::size_t touching = 0;
    std::uint32_t bad_overlap = npos32;  // contact (or bond | 0x80000000) index
    scalar bad_ratio = 0;
    std::vector<pending_break> breaks;
    void reset() {
      friction = dashpot = breakage = 0;
      touching = 0;
      bad_overlap = npos32;
      bad_ratio = 0;
      breaks.clear();
    }
  };
  struct step_estimate {
    scalar dt;
    slot_index slot;
  };

  static pair_candidate candidate_of(slot_index a, slot_index b,
                                     const std::vector<particle_id>& ids) {
    return ids[a] < ids[b] ? pair_candidate{pair_key{ids[a], ids[b]}, a, b}
                           : pair_candidate{pair_key{ids[b], ids[a]}, b, a};
  }

  LITHODEM_ALWAYS_INLINE contact::pair_geometry<Space> make_geometry(slot_index i, slot_index j,
                                                                     const vec& dx,
                                                                     scalar d) const {
    const auto& r = m_particles.radii();
    const auto& im = m_particles.inverse_inertial_masses();
    return pair_geometry_of(r[i], r[j], im[i], im[j], dx, d);
  }

  // The geometry of a pair from its radii, inverse inertial masses, centre offset dx = x_j - x_i
  // and distance d (the contact loop calls it with values it holds in registers).
  LITHODEM_ALWAYS_INLINE static contact::pair_geometry<Space> pair_geometry_of(
      scalar ri, scalar rj, scalar im_i, scalar im_j, const vec& dx, scalar d) {
    contact::pair_geometry<Space> g;
    g.distance = d;
    g.normal = d > 0 ? vec(dx / d) : vec(vec::UnitX());
    g.overlap = ri + rj - d;
    g.radius_i = ri;
    g.radius_j = rj;
    g.radius_common = scalar(2) * ri * rj / (ri + rj);
    g.radius_min = std::min(ri, rj);
    g.lever_i = ri - scalar(0.5) * g.overlap;
    g.lever_j = rj - scalar(0.5) * g.overlap;
    g.mass_eff = scalar(1) / (im_i + im_j);
    g.wall = false;
    return g;
  }

  LITHODEM_ALWAYS_INLINE contact::pair_kinematics<Space> make_kinematics(
      slot_index i, slot_index j, const contact::pair_geometry<Space>& g) const {
    const auto& v = m_particles.velocities();
    const auto& w = m_particles.omegas();
    return pair_kinematics_of(v[i], v[j], w[i], w[j], g);
  }

  LITHODEM_ALWAYS_INLINE static contact::pair_kinematics<Space> pair_kinematics_of(
      const vec& vi, const vec& vj, const angvel& wi, const angvel& wj,
      const contact::pair_geometry<Space>& g) {
    contact::pair_kinematics<Space> k;
    // Contact point of i at +lever_i n, of j at -lever_j n.
    if constexpr (dim == 2) {
      // w x (l n) = w l t with t = z x n = (-n_y, n_x): both rotations move the contact
      // points along t only, so v_rel = (v_j - v_i) - (w_i l_i + w_j l_j) t (the same sum,
      // in fewer operations).
      const scalar spin = wi * g.lever_i + wj * g.lever_j;
      k.v_rel = vec(vj[0] - vi[0] + spin * g.normal[1], vj[1] - vi[1] - spin * g.normal[0]);
    } else {
      k.v_rel = (vj + geom::rotational_velocity<Space>(wj, vec(-g.lever_j * g.normal))) -
                (vi + geom::rotational_velocity<Space>(wi, vec(g.lever_i * g.normal)));
    }
    k.omega_rel = wj - wi;
    return k;
  }

  contact::pair_geometry<Space> wall_geometry(const wall_type& wl, slot_index i,
                                              scalar offset) const {
    const auto& x = m_particles.positions();
    const auto& r = m_particles.radii();
    const auto& im = m_particles.inverse_inertial_masses();
    const vec p = wl.point + offset * wl.velocity;
    const scalar d = (x[i] - p).dot(wl.normal);
    contact::pair_geometry<Space> g;
    g.distance = d;
    g.normal = -wl.normal;
    g.overlap = r[i] - d;
    g.radius_i = r[i];
    g.radius_j = std::numeric_limits<scalar>::infinity();
    g.radius_common = scalar(2) * r[i];
    g.radius_min = r[i];
    g.lever_i = std::max(d, scalar(0));
    g.lever_j = 0;
    g.mass_eff = scalar(1) / im[i];
    g.wall = true;
    return g;
  }

  // Adds the pair force and moment to the accumulators of i and j.
  LITHODEM_ALWAYS_INLINE static void apply_pair(vec* F, angvel* T, slot_index i, slot_index j,
                                                const contact::pair_geometry<Space>& g,
                                                const contact::pair_force<Space>& f) {
    F[j] += f.force;
    F[i] -= f.force;
    const angvel c = geom::cross<Space>(g.normal, f.force);
    apply_torque_i(T, i, g, f, c);
    apply_torque_j(T, j, g, f, c);
  }
  LITHODEM_ALWAYS_INLINE static void apply_torque_i(angvel* T, slot_index i,
                                                    const contact::pair_geometry<Space>& g,
                                                    const contact::pair_force<Space>& f,
                                                    const angvel& c) {
    if constexpr (contact::moment_free<law_type>) {
      // The law never applies a pure moment: skip the additions of zero (which IEEE
      // arithmetic does not let the compiler drop).
      T[i] -= g.lever_i * c;
    } else {
      T[i] -= g.lever_i * c + f.moment;
    }
  }
  LITHODEM_ALWAYS_INLINE static void apply_torque_j(angvel* T, slot_index j,
                                                    const contact::pair_geometry<Space>& g,
                                                    const contact::pair_force<Space>& f,
                                                    const angvel& c) {
    if constexpr (contact::moment_free<law_type>) {
      T[j] -= g.lever_j * c;
    } else {
      T[j] += f.moment - g.lever_j * c;
    }
  }

  // A team's pair records: per pair the force on j, then the torque terms that apply_pair
  // adds to i and to j, written by whichever thread evaluates the pair and gathered per
  // particle afterwards (thread_team::gather). T_i -= a is recorded as +(-a): IEEE gives
  // x - a and x + (-a) the same bits, so the gather only adds.
  static constexpr std::size_t ang_dim = contact::kernel::pair_record<Space>::ang_dim;
  static constexpr std::size_t record_stride = contact::kernel::pair_record<Space>::stride;
  static_assert(contact::kernel::pair_record<Space>::torque_i == dim &&
                    contact::kernel::pair_record<Space>::torque_j == dim + ang_dim,
                "record_pair writes force, torque_i, torque_j in that order");
  LITHODEM_ALWAYS_INLINE static void put_angvel(scalar* q, const angvel& a) {
    if constexpr (dim == 2) {
      *q = a;
    } else {
      q[0] = a[0], q[1] = a[1], q[2] = a[2];
    }
  }
  LITHODEM_ALWAYS_INLINE static void record_pair(scalar* q, const contact::pair_geometry<Space>& g,
                                                 const contact::pair_force<Space>& f) {
    for (int d = 0; d < dim; ++d) q[d] = f.force[d];
    const angvel c = geom::cross<Space>(g.normal, f.force);
    if constexpr (contact::moment_free<law_type>) {
      put_angvel(q + dim, angvel(-(g.lever_i * c)));
      put_angvel(q + dim + ang_dim, angvel(-(g.lever_j * c)));
    } else {
      put_angvel(q + dim, angvel(-(g.lever_i * c + f.moment)));
      put_angvel(q + dim + ang_dim, angvel(f.moment - g.lever_j * c));
    }
  }
  // Where the pair loops put a pair's action: straight into the accumulators (one thread), or,
  // in a team, straight for the particles whose every pair this thread evaluates and into the
  // pair's record for the shared ones (gathered after the pass). none(k, i, j): pair k acts
  // on nothing this time.
  struct scatter_sink {
    vec* F;
    angvel* T;
    LITHODEM_ALWAYS_INLINE void pair(std::size_t, slot_index i, slot_index j,
                                     const contact::pair_geometry<Space>& g,
                                     const contact::pair_force<Space>& f) const {
      apply_pair(F, T, i, j, g, f);
    }
    LITHODEM_ALWAYS_INLINE void none(std::size_t, slot_index, slot_index) const {}
  };
  struct team_sink {
    vec* F;
    angvel* T;
    scalar* rec;                 // record_stride scalars per pair, indexed by the loop's pair index
    const std::uint8_t* shared;  // per slot: 1 where the forces are gathered from the records
    LITHODEM_ALWAYS_INLINE void pair(std::size_t k, slot_index i, slot_index j,
                                     const contact::pair_geometry<Space>& g,
                                     const contact::pair_force<Space>& f) const {
      if (!LITHODEM_UNLIKELY(shared[i] | shared[j])) {
        apply_pair(F, T, i, j, g, f);
        return;
      }
      record_pair(rec + record_stride * k, g, f);
      const angvel c = geom::cross<Space>(g.normal, f.force);
      if (!shared[j]) {
        F[j] += f.force;
        apply_torque_j(T, j, g, f, c);
      }
      if (!shared[i]) {
        F[i] -= f.force;
        apply_torque_i(T, i, g, f, c);
      }
    }
    LITHODEM_ALWAYS_INLINE void none(std::size_t k, slot_index i, slot_index j) const {
      if (LITHODEM_UNLIKELY(shared[i] | shared[j])) {
        for (std::size_t d = 0; d < record_stride; ++d) rec[record_stride * k + d] = scalar(0);
      }
    }
  };
  template <class Sink>
  static constexpr bool mixed = std::is_same_v<Sink, team_sink>;

  template <bool Commit, bool Track, class Sink>
  LITHODEM_FLATTEN void contact_range(std::size_t begin, std::size_t end, Sink sink, pass_acc& acc,
                                      scalar dt) {
    // Everything the loop reads is held in locals: Eigen stores F and T through SSE vector
    // types, which may alias anything, so members would be reloaded for every pair (every
    // array pointer, every law parameter). A small trivially copyable law is copied for the
    // same reason.
    using law_ref =
        std::conditional_t<std::is_trivially_copyable_v<law_type> && sizeof(law_type) <= 256,
                           const law_type, const law_type&>;
    law_ref law = m_law;
    const vec* const x = m_particles.positions().data();
    const vec* const v = m_particles.velocities().data();
    const angvel* const w = m_particles.omegas().data();
    const scalar* const r = m_particles.radii().data();
    const scalar* const im = m_particles.inverse_inertial_masses().data();
    const slot_index* const si = m_contacts.slots_i().data();
    const slot_index* const sj = m_contacts.slots_j().data();
    constexpr bool stateful = contact_store<contact_state>::stores_state;
    contact_state* const states = m_contacts.states().data();  // null for a stateless law
    auto state_of = [states](std::size_t c) {
      if constexpr (stateful) {
        return states[c];
      } else {
        (void)states, (void)c;
        return contact_state{};
      }
    };
    const scalar guard = m_guard_overlap;
    // One pair on the scalar path; 1 when it touches.
    auto one = [&](std::size_t c) -> int {
      if constexpr (has_bonds) {
        if (m_contact_bond[c] != npos32) return 0;  // evaluated with its bond
      }
      const slot_index i = si[c], j = sj[c];
      const vec dx = x[j] - x[i];
      const scalar d2 = dx.squaredNorm();
      const scalar rs = r[i] + r[j];
      if (d2 >= rs * rs) {
        if constexpr (Commit && stateful) {
          // Open (or opening) pair: the law resets the history and reports, as friction work,
          // the energy its springs held; the ledger books it (only computed while tracking).
          if constexpr (Track) {
            const auto g = pair_geometry_of(r[i], r[j], im[i], im[j], dx, std::sqrt(d2));
            acc.friction += static_cast<double>(
                law.contact(g, pair_kinematics_of(v[i], v[j], w[i], w[j], g), dt, state_of(c))
                    .friction_work);
          }
          states[c] = contact_state{};
        }
        sink.none(c, i, j);
        return 0;
      }
      const scalar d = std::sqrt(d2);
      const auto g = pair_geometry_of(r[i], r[j], im[i], im[j], dx, d);
      const auto k = pair_kinematics_of(v[i], v[j], w[i], w[j], g);
      if (LITHODEM_UNLIKELY(g.overlap > guard * g.radius_min)) note_overlap(acc, c, g);
      const auto res = law.contact(g, k, dt, state_of(c));
      if constexpr (Commit && stateful) states[c] = res.next;
      sink.pair(c, i, j, g, res.f);
      if constexpr (Track) {
        acc.friction += static_cast<double>(res.friction_work);
        acc.dashpot += static_cast<double>(res.dashpot_work);
      }
      return 1;
    };
    std::size_t touching = 0;
    if constexpr (Commit && !Track && has_pair_kernel) {
      // The law's pair kernel (contact/kernel.hpp): the scalar path's arithmetic on a batch.
      using kernel_type = typename law_type::pair_kernel;
      if (m_vectorised && kernel_type::applies(law)) {
        contact::kernel::pair_batch<Space, contact_state> b;
        b.x = x;
        b.v = v;
        b.w = w;
        b.r = r;
        b.inv_mass = im;
        b.si = si;
        b.sj = sj;
        b.states = states;
        b.F = sink.F;
        b.T = sink.T;
        if constexpr (mixed<Sink>) {
          b.rec = sink.rec;
          b.shared = sink.shared;
        }
        b.dt = dt;
        b.guard = guard;
        acc.touching += kernel_type::template evaluate<mixed<Sink>>(law, b, begin, end, one);
        return;
      }
    }
    for (std::size_t c = begin; c < end; ++c) touching += static_cast<std::size_t>(one(c));
    acc.touching += touching;
  }

  // The contact loop without the energy bookkeeping unless the ledger is on: the law's
  // friction and dashpot work are then dead code, which the inlined law drops.
  template <bool Commit, class Sink>
  void contacts_of(std::size_t begin, std::size_t end, Sink sink, pass_acc& acc, scalar dt) {
    if (m_track) {
      contact_range<Commit, true>(begin, end, sink, acc, dt);
    } else {
      contact_range<Commit, false>(begin, end, sink, acc, dt);
    }
  }

  template <bool Commit, bool Track, class Sink>
  LITHODEM_FLATTEN void bond_loop(std::size_t begin, std::size_t end, Sink sink, pass_acc& acc,
                                  scalar dt) {
    if constexpr (has_bonds) {
      using law_ref =
          std::conditional_t<std::is_trivially_copyable_v<law_type> && sizeof(law_type) <= 256,
                             const law_type, const law_type&>;
      law_ref law = m_law;
      const vec* const x = m_particles.positions().data();
      const vec* const v = m_particles.velocities().data();
      const angvel* const w = m_particles.omegas().data();
      const scalar* const r = m_particles.radii().data();
      const scalar* const im = m_particles.inverse_inertial_masses().data();
      const slot_index* const si = m_bonds.slots_i().data();
      const slot_index* const sj = m_bonds.slots_j().data();
      const std::uint32_t* const bc = m_bond_contact.data();
      bond_state* const bstates = m_bonds.states().data();
      contact_state* const cstates = m_contacts.states().data();
      const scalar guard = m_guard_overlap;
      // One bond on the scalar path; 1 when it counts as touching.
      auto one = [&](std::size_t b) -> int {
        const slot_index i = si[b], j = sj[b];
        const vec dx = x[j] - x[i];
        const scalar d = dx.norm();
        const auto g = pair_geometry_of(r[i], r[j], im[i], im[j], dx, d);
        const auto k = pair_kinematics_of(v[i], v[j], w[i], w[j], g);
        const std::uint32_t c = bc[b];
        constexpr bool stateful = contact_store<contact_state>::stores_state;
        contact_state prev_c{};
        if constexpr (stateful) {
          if (c != npos32) prev_c = cstates[c];
        }
        if (LITHODEM_UNLIKELY(g.overlap > guard * g.radius_min))
          note_overlap(acc, static_cast<std::uint32_t>(b) | 0x80000000u, g);
        const auto res = law.bonded(g, k, dt, prev_c, bstates[b]);
        if constexpr (Commit) {
          if constexpr (stateful) {
            if (c != npos32) cstates[c] = res.next_contact;
          }
          if (res.broken == contact::failure_mode::none) {
            bstates[b] = res.next_bond;
          } else {
            acc.breaks.push_back({static_cast<std::uint32_t>(b), res.broken,
                                  static_cast<double>(res.released_energy),
                                  vec(x[i] + g.lever_i * g.normal)});
            acc.breakage += static_cast<double>(res.released_energy);
          }
        }
        sink.pair(b, i, j, g, res.f);
        if constexpr (Track) {
          acc.friction += static_cast<double>(res.friction_work);
          acc.dashpot += static_cast<double>(res.dashpot_work);
        }
        return g.overlap > 0 || res.broken == contact::failure_mode::none ? 1 : 0;
      };
      if constexpr (Commit && !Track && has_bond_kernel) {
        // The law's bond kernel (contact/kernel.hpp): the scalar path's arithmetic on a batch.
        using kernel_type = typename law_type::bond_kernel;
        if (m_vectorised && kernel_type::applies(law)) {
          contact::kernel::bond_batch<Space, contact_state, bond_state> b;
          b.x = x;
          b.v = v;
          b.w = w;
          b.r = r;
          b.inv_mass = im;
          b.si = si;
          b.sj = sj;
          b.contact = bc;
          b.contacts = cstates;
          b.bonds = bstates;
          b.F = sink.F;
          b.T = sink.T;
          if constexpr (mixed<Sink>) {
            b.rec = sink.rec;
            b.shared = sink.shared;
          }
          b.dt = dt;
          b.guard = guard;
          b.no_contact = npos32;
          acc.touching += kernel_type::template evaluate<mixed<Sink>>(law, b, begin, end, one);
          return;
        }
      }
      std::size_t touching = 0;
      for (std::size_t b = begin; b < end; ++b) touching += static_cast<std::size_t>(one(b));
      acc.touching += touching;
    } else {
      (void)begin, (void)end, (void)sink, (void)acc, (void)dt;
    }
  }

  template <bool Commit, class Sink>
  void bond_range(std::size_t begin, std::size_t end, Sink sink, pass_acc& acc, scalar dt) {
    if (m_track) {
      bond_loop<Commit, true>(begin, end, sink, acc, dt);
    } else {
      bond_loop<Commit, false>(begin, end, sink, acc, dt);
    }
  }

  template <bool Commit>
  void wall_pass(vec* F, angvel* T, pass_acc& acc, scalar dt, scalar offset, double& wall_power) {
    if constexpr (has_walls) {
      reset_wall_sums();
      wall_range<Commit>(0, m_particles.size(), F, T, acc, dt, offset, wall_power, nullptr);
    } else {
      (void)F, (void)T, (void)acc, (void)dt, (void)offset, (void)wall_power;
    }
  }

  void reset_wall_sums() {
    if constexpr (has_walls) {
      for (auto& wl : m_walls) {
        wl.force = vec::Zero();
        wl.stiffness = 0;
        wl.contacts = 0;
      }
    }
  }

  // What one wall contact adds to its wall, kept per contact by a team's pass and summed in
  // store order after it (sum_wall_records), as one thread sums them.
  struct wall_record {
    vec force = vec::Zero();
    scalar stiffness = 0;
    bool on = false;  // touching
  };

  // The wall contacts whose particle slot lies in [lo, hi), in store order: their forces on
  // the particles, and the walls' force, stiffness, contact count and power added to the
  // walls and wall_power, or written to rec[contact] when rec is not null.
  template <bool Commit>
  void wall_range(std::size_t lo, std::size_t hi, vec* F, angvel* T, pass_acc& acc, scalar dt,
                  scalar offset, double& wall_power, wall_record* rec) {
    if constexpr (has_walls) {
      const auto& v = m_particles.velocities();
      const auto& w = m_particles.omegas();
      const auto& keys = m_wall_contacts.keys();
      const slot_index* si = m_wall_contacts.slots_i().data();
      for (std::size_t c = 0; c < keys.size(); ++c) {
        const slot_index i = si[c];
        if (i < lo || i >= hi) continue;
        const auto& wl = m_walls[keys[c].lo];
        const auto g = wall_geometry(wl, i, offset);
        if (!(g.overlap > 0)) {
          if constexpr (Commit && contact_store<contact_state>::stores_state) {
            // Open wall contact: book the energy of the reset history (see contact_range).
            if (m_track) {
              contact::pair_kinematics<Space> k0;
              k0.v_rel = wl.velocity -
                         (v[i] + geom::rotational_velocity<Space>(w[i], vec(g.lever_i * g.normal)));
              k0.omega_rel = -w[i];
              acc.friction += static_cast<double>(
                  m_law.contact(g, k0, dt, m_wall_contacts.state(c)).friction_work);
            }
            m_wall_contacts.states()[c] = contact_state{};
          }
          if (rec) rec[c].on = false;
          continue;
        }
        contact::pair_kinematics<Space> k;
        k.v_rel = wl.velocity -
                  (v[i] + geom::rotational_velocity<Space>(w[i], vec(g.lever_i * g.normal)));
        k.omega_rel = -w[i];
        if (LITHODEM_UNLIKELY(g.overlap > m_guard_overlap * g.radius_min))
          note_overlap(acc, static_cast<std::uint32_t>(c) | 0x40000000u, g);
        const auto res = m_law.contact(g, k, dt, m_wall_contacts.state(c));
        if constexpr (Commit) m_wall_contacts.set_state(c, res.next);
        F[i] -= res.f.force;
        T[i] -= g.lever_i * geom::cross<Space>(g.normal, res.f.force) + res.f.moment;
        if (rec) {
          rec[c].force = res.f.force;
          rec[c].stiffness = m_law.stiffness(g).normal;
          rec[c].on = true;
        } else {
          add_to_wall(m_walls[keys[c].lo], res.f.force, m_law.stiffness(g).normal, wall_power);
        }
        acc.friction += static_cast<double>(res.friction_work);
        acc.dashpot += static_cast<double>(res.dashpot_work);
      }
    } else {
      (void)lo, (void)hi, (void)F, (void)T, (void)acc, (void)dt, (void)offset, (void)wall_power,
          (void)rec;
    }
  }

  // One touching wall contact's share of its wall's sums and of the walls' power.
  template <class Wall>
  LITHODEM_ALWAYS_INLINE static void add_to_wall(Wall& wl, const vec& f, scalar stiffness,
                                                 double& wall_power) {
    wl.force += f;
    wl.stiffness += stiffness;
    ++wl.contacts;
    wall_power -= static_cast<double>(f.dot(wl.velocity));
  }

  // The walls' sums from a team's wall records, in store order (the one-thread order).
  void sum_wall_records(double& wall_power) {
    if constexpr (has_walls) {
      reset_wall_sums();
      const auto& keys = m_wall_contacts.keys();
      const wall_record* const rec = m_wall_rec.data();
      for (std::size_t c = 0; c < keys.size(); ++c) {
        if (rec[c].on) add_to_wall(m_walls[keys[c].lo], rec[c].force, rec[c].stiffness, wall_power);
      }
    } else {
      (void)wall_power;
    }
  }

  void note_overlap(pass_acc& acc, std::uint32_t index,
                    const contact::pair_geometry<Space>& g) const {
    const scalar ratio = g.overlap / g.radius_min;
    if (ratio > acc.bad_ratio) {
      acc.bad_ratio = ratio;
      acc.bad_overlap = index;
    }
  }

  // Per-thread partial results of drift().
  struct motion_partial {
    scalar vmax2 = 0, spin2 = 0, sum = 0;
  };

  // The per-particle steps and the blocks that loop over them take every array as an
  // argument: locals, which Eigen's stores cannot alias (pointers captured by the lambdas of
  // for_particles would be reloaded after every store).
  LITHODEM_ALWAYS_INLINE static void kick_one(vec* v, angvel* w, const vec* f, const angvel* t,
                                              const scalar* im, const scalar* ii,
                                              const std::uint8_t* fx, scalar h, std::size_t s) {
    if (LITHODEM_UNLIKELY(fx[s] != fix_none)) {
      for (int d = 0; d < dim; ++d)
        if (!(fx[s] & (1u << d))) v[s][d] += h * im[s] * f[s][d];
      if (!(fx[s] & fix_rotation)) w[s] += (h * ii[s]) * t[s];
      return;
    }
    v[s] += (h * im[s]) * f[s];
    w[s] += (h * ii[s]) * t[s];
  }
  LITHODEM_ALWAYS_INLINE static void drift_one(vec* x, orientation* q, const vec* v,
                                               const angvel* w, const scalar* r, scalar h,
                                               std::size_t s, motion_partial& m) {
    x[s] += h * v[s];
    if constexpr (dim == 2) {
      q[s] += h * w[s];
    } else {
      const scalar a = w[s].norm() * h;
      if (a > 0)
        q[s] = (Eigen::Quaternion<scalar>(Eigen::AngleAxis<scalar>(a, w[s] / w[s].norm())) * q[s])
                   .normalized();
    }
    const scalar v2 = v[s].squaredNorm(), w2 = geom::angvel_norm2(w[s]);
    m.vmax2 = std::max(m.vmax2, v2);
    m.spin2 = std::max(m.spin2, w2 * r[s] * r[s]);
    m.sum += v2 + w2;
  }
  LITHODEM_ALWAYS_INLINE static void kick_block(vec* v, angvel* w, const vec* f, const angvel* t,
                                                const scalar* im, const scalar* ii,
                                                const std::uint8_t* fx, scalar h, std::size_t begin,
                                                std::size_t end) {
    for (std::size_t s = begin; s < end; ++s) kick_one(v, w, f, t, im, ii, fx, h, s);
  }
  LITHODEM_ALWAYS_INLINE static motion_partial drift_block(vec* x, orientation* q, const vec* v,
                                                           const angvel* w, const scalar* r,
                                                           scalar h, std::size_t begin,
                                                           std::size_t end) {
    motion_partial m;
    for (std::size_t s = begin; s < end; ++s) drift_one(x, q, v, w, r, h, s, m);
    return m;
  }
  LITHODEM_ALWAYS_INLINE static motion_partial kick_drift_block(
      vec* x, orientation* q, vec* v, angvel* w, const vec* f, const angvel* t, const scalar* im,
      const scalar* ii, const std::uint8_t* fx, const scalar* r, scalar hk, scalar hd,
      std::size_t begin, std::size_t end) {
    motion_partial m;
    for (std::size_t s = begin; s < end; ++s) {
      kick_one(v, w, f, t, im, ii, fx, hk, s);
      drift_one(x, q, v, w, r, hd, s, m);
    }
    return m;
  }
  LITHODEM_ALWAYS_INLINE static void init_force_block(vec* f, angvel* t, const scalar* m, vec g,
                                                      std::size_t begin, std::size_t end) {
    for (std::size_t s = begin; s < end; ++s) {
      f[s] = m[s] * g;
      t[s] = geom::zero_angvel<Space>();
    }
  }
  motion_partial* motion_partials() {
    const std::size_t nt = static_cast<std::size_t>(m_threads);
    if (m_motion_part.size() < nt) m_motion_part.resize(nt);
    return m_motion_part.data();
  }

  // Below this many particles a per-particle pass runs on one thread: the fork and join of
  // a parallel region (a few microseconds) would cost more than the split saves.
  static constexpr std::size_t parallel_pass_min = 4096;

  // Runs body(thread, begin, end) over the particle slots, split in contiguous blocks over
  // the threads in slot order (static: the same split for the same team, so results are
  // reproducible), or as one block on the calling thread. m_particle_team: the number of
  // blocks of the last pass.
  bool parallel_pass() const noexcept {
    return LITHODEM_HAS_OPENMP && m_threads > 1 && m_particles.size() >= parallel_pass_min;
  }
  template <class Body>
  void for_particles(Body&& body) {
    const std::size_t n = m_particles.size();
#if LITHODEM_HAS_OPENMP
    if (parallel_pass()) {
      int team = m_threads;
#pragma omp parallel num_threads(m_threads)
      {
        const int nteam = omp_get_num_threads();
        const int t = omp_get_thread_num();
        if (t == 0) team = nteam;
        const std::size_t ut = static_cast<std::size_t>(t);
        if (m_team.planned_for(static_cast<std::size_t>(nteam))) {
          // The blocks of the last force pass (the particles this thread gathered).
          body(t, m_team.share_bound(ut, n), m_team.share_bound(ut + 1, n));
        } else {
          const std::size_t chunk =
              (n + static_cast<std::size_t>(nteam) - 1) / static_cast<std::size_t>(nteam);
          body(t, std::min(n, chunk * ut), std::min(n, chunk * (ut + 1)));
        }
      }
      m_particle_team = team;
      return;
    }
#endif
    body(0, std::size_t(0), n);
    m_particle_team = 1;
  }

  // The damping policy on every particle: split over the threads when the policy can damp a
  // range of slots (apply(particles, begin, end)), per-thread powers summed in thread order.
  scalar apply_damping() {
    // A policy may say it does nothing this time (local damping with alpha = 0).
    if constexpr (requires(const damping_type& d) {
                    { d.active() } -> std::convertible_to<bool>;
                  }) {
      if (!m_damping.active()) return scalar(0);
    }
    if constexpr (requires(particle_store<Space> & p) {
                    {
                      m_damping.apply(p, std::size_t(0), std::size_t(0))
                      } -> std::convertible_to<scalar>;
                  }) {
      if (parallel_pass()) {
        motion_partial* const part = motion_partials();
        for_particles([&](int t, std::size_t begin, std::size_t end) {
          part[t].sum = static_cast<scalar>(m_damping.apply(m_particles, begin, end));
        });
        scalar power = 0;
        for (int t = 0; t < m_particle_team; ++t) power += part[t].sum;
        return power;
      }
    }
    return static_cast<scalar>(m_damping.apply(m_particles));
  }

  // The scene's pairs in the order a team's pass evaluates them (thread_team::plan): the
  // contacts not evaluated with a bond, then the bonds at nc + b.
  template <class F>
  void each_team_pair(F&& f) const {
    const std::size_t nc = m_contacts.size();
    const slot_index* const csi = m_contacts.slots_i().data();
    const slot_index* const csj = m_contacts.slots_j().data();
    for (std::size_t c = 0; c < nc; ++c) {
      if constexpr (has_bonds) {
        if (m_contact_bond[c] != npos32) continue;
      }
      f(c, csi[c], csj[c]);
    }
    if constexpr (has_bonds) {
      const slot_index* const bsi = m_bonds.slots_i().data();
      const slot_index* const bsj = m_bonds.slots_j().data();
      for (std::size_t b = 0; b < m_bonds.size(); ++b) f(nc + b, bsi[b], bsj[b]);
    }
  }
  void plan_team(int team) {
    m_team.plan(team, m_track, m_particles.size(), m_contacts.size(), bond_count(), m_topology,
                [this](auto&& f) { this->each_team_pair(f); });
  }

  void ensure_thread_buffers(int nt) {
    if (static_cast<int>(m_acc_t.size()) < nt) m_acc_t.resize(static_cast<std::size_t>(nt));
    m_team.reserve_threads(nt);
  }

  // Forces and torques of the current state. dt: time over which incremental springs
  // advance (0 for a re-evaluation without motion); offset: wall position offset (trial).
  // kick_h > 0: a team also kicks its blocks by kick_h after their damping where it can
  // (returns true then; the caller kicks otherwise).
  template <bool Commit>
  bool compute_forces(scalar dt, scalar offset, scalar kick_h = scalar(0)) {
    if (m_needs_rebuild) rebuild();
    auto& F = m_particles.forces();
    auto& T = m_particles.torques();
    vec* const f0 = F.data();
    angvel* const t0 = T.data();
    const scalar* const m0 = m_particles.masses().data();
    const vec g0 = m_gravity;
    auto apply_loads = [&] {
      for (const auto& l : m_loads) {
        const slot_index s = m_particles.slot_of(l.id);
        if (s == npos32) continue;  // particle removed
        F[s] += l.force;
        T[s] += l.torque;
      }
    };
    const int nt = m_threads;
    // A team sets gravity on its own particle blocks inside the force region (one parallel
    // region fewer per evaluation); one thread does it here.
    if (!(LITHODEM_HAS_OPENMP && nt > 1)) {
      init_force_block(f0, t0, m0, g0, 0, m_particles.size());
      apply_loads();
    }
    ensure_thread_buffers(nt);
    for (int t = 0; t < nt; ++t) m_acc_t[t].reset();
    const std::size_t nc = m_contacts.size();
    const std::size_t nb = bond_count();
    double wall_power = 0;
    bool walls_done = false;  // the team's pass took the wall contacts
    // The fused kick needs the damping on the threads' blocks first: a policy that damps a
    // range of slots, or none this time.
    constexpr bool ranged_damping = requires(particle_store<Space> & p) {
      { m_damping.apply(p, std::size_t(0), std::size_t(0)) } -> std::convertible_to<scalar>;
    };
    bool damping_on = true;
    if constexpr (requires(const damping_type& d) {
                    { d.active() } -> std::convertible_to<bool>;
                  }) {
      damping_on = m_damping.active();
    }
    const bool fuse_kick = Commit && kick_h > 0 && nt > 1 && (ranged_damping || !damping_on);
    if (fuse_kick) motion_partials();  // one partial per thread (the damping powers)
    bool kicked = false;
    scalar damping_power = 0;
    m_team_pass = nt > 1;
    if (nt == 1) {
      const scatter_sink direct{F.data(), T.data()};
      contacts_of<Commit>(0, nc, direct, m_acc_t[0], dt);
      bond_range<Commit>(0, nb, direct, m_acc_t[0], dt);
    } else {
#if LITHODEM_HAS_OPENMP
      if constexpr (has_walls) m_wall_rec.resize(m_wall_contacts.size());
      // The team may be smaller than requested (nested inside a user's parallel region,
      // OMP_THREAD_LIMIT, OMP_DYNAMIC): split the work by the team actually running.
      int team = nt;
#pragma omp parallel num_threads(nt)
      {
        // The single's closing barrier publishes the plan to the team.
#pragma omp single
        {
          team = omp_get_num_threads();
          plan_team(team);
        }
        const int t = omp_get_thread_num();
        const std::size_t ut = static_cast<std::size_t>(t);
        const typename thread_team<Space>::range rg = m_team.range_of(ut);
        const double w0 = omp_get_wtime();
        // Gravity on this thread's block, then (after every block is set) the loads.
        init_force_block(f0, t0, m0, g0, rg.p0, rg.p1);
#pragma omp barrier
        if (!m_loads.empty()) {
#pragma omp single
          apply_loads();
        }
        const team_sink cs{F.data(), T.data(), m_team.records(), m_team.shared()};
        contacts_of<Commit>(rg.c0, rg.c1, cs, m_acc_t[t], dt);
        const team_sink bs{F.data(), T.data(), m_team.records() + record_stride * nc,
                           m_team.shared()};
        bond_range<Commit>(rg.b0, rg.b1, bs, m_acc_t[t], dt);
        const double w1 = omp_get_wtime();
#pragma omp barrier
        const double w2 = omp_get_wtime();
        m_team.gather(ut, F.data(), T.data());
        if constexpr (has_walls) {
          double unused = 0;  // the walls' power is summed from the records
          wall_range<Commit>(rg.p0, rg.p1, F.data(), T.data(), m_acc_t[t], dt, offset, unused,
                             m_wall_rec.data());
        }
        if (fuse_kick) {
          if constexpr (ranged_damping) {
            if (damping_on)
              m_motion_part[ut].sum =
                  static_cast<scalar>(m_damping.apply(m_particles, rg.p0, rg.p1));
          }
          kick_block(m_particles.velocities().data(), m_particles.omegas().data(), F.data(),
                     T.data(), m_particles.inverse_inertial_masses().data(),
                     m_particles.inverse_inertial_inertias().data(), m_particles.fixities().data(),
                     kick_h, rg.p0, rg.p1);
        }
        m_team.busy(ut) = (w1 - w0) + (omp_get_wtime() - w2);
      }
      for (int t = team; t < nt; ++t) m_acc_t[t].reset();
      walls_done = true;
      if (fuse_kick) {
        kicked = true;
        if (damping_on) {
          for (int t = 0; t < team; ++t)
            damping_power += m_motion_part[static_cast<std::size_t>(t)].sum;
        }
      }
      sum_wall_records(wall_power);
      m_team.update_shares(team, m_track);
#endif
    }
    pass_acc& acc = m_acc_t[0];
    for (int t = 1; t < nt; ++t) {
      acc.friction += m_acc_t[t].friction;
      acc.dashpot += m_acc_t[t].dashpot;
      acc.breakage += m_acc_t[t].breakage;
      acc.touching += m_acc_t[t].touching;
      if (m_acc_t[t].bad_ratio > acc.bad_ratio) {
        acc.bad_ratio = m_acc_t[t].bad_ratio;
        acc.bad_overlap = m_acc_t[t].bad_overlap;
      }
      acc.breaks.insert(acc.breaks.end(), m_acc_t[t].breaks.begin(), m_acc_t[t].breaks.end());
    }

    if (!walls_done) wall_pass<Commit>(F.data(), T.data(), acc, dt, offset, wall_power);
    if (!kicked) damping_power = apply_damping();
    if (acc.bad_overlap != npos32) report_overlap(acc, dt > 0);
    if constexpr (Commit) {
      m_touching = acc.touching;
      if (m_track) {
        m_acc.friction_dissipation += acc.friction;
        m_acc.dashpot_dissipation += acc.dashpot;
        m_acc.breakage_release += acc.breakage;
        m_acc.damping_dissipation -= static_cast<double>(damping_power * dt);
        m_acc.wall_work += wall_power * static_cast<double>(dt);
        m_acc.fixity_work += fixity_power() * static_cast<double>(dt);
      }
      if (!acc.breaks.empty()) apply_breaks(acc.breaks);
    }
    return kicked;
  }

  // Power of the prescribed-velocity constraints: they cancel the applied force on fixed
  // degrees of freedom.
  double fixity_power() const {
    double p = 0;
    const auto& fx = m_particles.fixities();
    const auto& f = m_particles.forces();
    const auto& t = m_particles.torques();
    const auto& v = m_particles.velocities();
    const auto& w = m_particles.omegas();
    for (std::size_t s = 0; s < m_particles.size(); ++s) {
      if (fx[s] == fix_none) continue;
      for (int d = 0; d < dim; ++d)
        if (fx[s] & (1u << d)) p -= static_cast<double>(f[s][d] * v[s][d]);
      if (fx[s] & fix_rotation) {
        if constexpr (dim == 2) {
          p -= static_cast<double>(t[s] * w[s]);
        } else {
          p -= static_cast<double>(t[s].dot(w[s]));
        }
      }
    }
    return p;
  }

  void apply_breaks(const std::vector<pending_break>& breaks) {
    if constexpr (has_bonds) {
      std::vector<char> flag(m_bonds.size(), 0);
      for (const auto& b : breaks) {
        flag[b.bond] = 1;
        break_event<Space> e;
        e.step = m_step + 1;
        e.time = m_time + static_cast<double>(m_dt);
        e.id_i = m_bonds.keys()[b.bond].lo;
        e.id_j = m_bonds.keys()[b.bond].hi;
        e.position = b.position;
        e.mode = b.mode;
        e.released_energy = b.energy;
        m_events.push(e);
      }
      m_bonds.erase_flagged(flag);
      relink_bonds();
    } else {
      (void)breaks;
    }
  }

  [[noreturn]] void report_overlap(const pass_acc& acc, bool during_run) {
    std::uint32_t idx = acc.bad_overlap;
    particle_id a = 0, b = 0;
    std::string what;
    bool wall = false;
    if (idx & 0x80000000u) {
      if constexpr (has_bonds) {
        const auto& key = m_bonds.keys()[idx & 0x7fffffffu];
        a = key.lo;
        b = key.hi;
      }
      what = "bonded pair";
    } else if (idx & 0x40000000u) {
      if constexpr (has_walls) {
        const auto& key = m_wall_contacts.keys()[idx & 0x3fffffffu];
        a = key.hi;
        b = key.lo;
      }
      what = "particle and wall";
      wall = true;
    } else {
      a = m_contacts.keys()[idx].lo;
      b = m_contacts.keys()[idx].hi;
      what = "particles";
    }
    std::ostringstream os;
    os.precision(4);
    os << "overlap of " << static_cast<double>(acc.bad_ratio) << " x the smaller radius between "
       << what;
    // A wall contact names both roles: "particle and wall 3 and 0" read as two particles.
    if (wall) {
      os << ": particle " << a << ", wall " << b;
    } else {
      os << " " << a << " and " << b;
    }
    os << " (guard limit " << static_cast<double>(m_guard_overlap)
       << "): the configuration overlaps far beyond normal, or the time step or loading rate "
          "is too large";
    // The initial configuration (no step taken yet) is as given and its estimate applies; an
    // overlap reached by stepping is a blow-up, whose configuration (contacts opened, levers
    // crushed) says little about a safe step.
    const scalar sug = during_run ? after_blow_up(suggested_time_step()) : suggested_time_step();
    throw instability_error(os.str(), m_step, a, static_cast<double>(sug));
  }

  // safety x the estimate of the configuration now; the estimate kept for later suggestions
  // (m_last_critical) stays the one of the last sane configuration.
  scalar suggested_time_step() {
    const scalar kept = m_last_critical;
    scalar s = 0;
    try {
      s = m_safety * estimate_critical_step().dt;
    } catch (...) {
      s = 0;
    }
    if (kept > 0) m_last_critical = kept;
    return s;
  }

  // A suggestion after the run blew up: never more than safety x the last estimate of a sane
  // configuration, nor more than half the step that just failed (when the run blew up at or
  // below the suggestion, the estimate did not hold for this configuration, and repeating it
  // would be no advice at all).
  scalar after_blow_up(scalar s) const {
    if (m_last_critical > 0) s = std::min(s, m_safety * m_last_critical);
    if (m_dt > 0) s = std::min(s, scalar(0.5) * m_dt);
    return s;
  }

  // A particle whose centre or surface (rotation) moves more than guard_disp x the smallest
  // radius in one step, or a non-finite velocity anywhere, stops the run.
  void guard_motion(scalar vmax2, scalar spin2, scalar finite_sum, scalar h) {
    const scalar lim = m_guard_disp * m_r_min;
    const bool ok =
        vmax2 * h * h <= lim * lim && spin2 * h * h <= lim * lim && std::isfinite(finite_sum);
    if (LITHODEM_UNLIKELY(!ok)) report_motion(h);
  }

  [[noreturn]] void report_motion(scalar h) {
    const auto& v = m_particles.velocities();
    const auto& w = m_particles.omegas();
    const auto& x = m_particles.positions();
    std::size_t worst = 0;
    scalar worst_v = -1;
    bool nonfinite = false;
    for (std::size_t s = 0; s < m_particles.size(); ++s) {
      if (!geom::all_finite(v[s]) || !geom::all_finite(w[s]) || !geom::all_finite(x[s])) {
        worst = s;
        nonfinite = true;
        break;
      }
      const scalar r = m_particles.radii()[s];
      const scalar speed2 = std::max(v[s].squaredNorm(), geom::angvel_norm2(w[s]) * r * r);
      if (speed2 > worst_v) {
        worst_v = speed2;
        worst = s;
      }
    }
    std::ostringstream os;
    os.precision(4);
    if (nonfinite) {
      os << "non-finite position, velocity or angular velocity";
    } else {
      os << "particle centre or surface moved "
         << static_cast<double>(std::sqrt(worst_v) * h / m_r_min)
         << " x the smallest radius in one step (guard limit " << static_cast<double>(m_guard_disp)
         << ")";
    }
    const particle_id id = m_particles.ids()[worst];
    // Estimate on a sane state is impossible after a blow-up: report the last good estimate
    // (capped, see after_blow_up()).
    const scalar sug = after_blow_up(m_safety * (m_last_critical > 0 ? m_last_critical : m_dt));
    throw instability_error(os.str(), m_step, id, static_cast<double>(sug));
  }

  void move_walls(scalar h) {
    if constexpr (has_walls) {
      scalar wmax = 0;
      for (auto& wl : m_walls) {
        wl.point += h * wl.velocity;
        wl.displacement += h * wl.velocity;
        wmax = std::max(wmax, wl.velocity.norm());
      }
      m_wall_disp_accum += wmax * h;
    } else {
      (void)h;
    }
  }

  void note_displacement(scalar d) {
    m_disp_accum += d;
    if (scalar(2) * m_disp_accum >= m_skin || m_disp_accum + m_wall_disp_accum >= m_skin)
      m_needs_rebuild = true;
  }

  void update_servos() {
    if constexpr (has_walls) {
      for (auto& wl : m_walls) {
        if (wl.control != boundary::wall_control::servo) continue;
        const scalar err = wl.target_stress - wl.stress();  // > 0: push harder
        scalar vn;
        if (wl.stiffness > 0) {
          vn = wl.relaxation * wl.area * err / (wl.stiffness * m_dt);
        } else {
          vn = err > 0 ? wl.max_speed : (err < 0 ? -wl.max_speed : scalar(0));
        }
        if (!std::isfinite(vn)) vn = err > 0 ? wl.max_speed : -wl.max_speed;
        vn = std::clamp(vn, -wl.max_speed, wl.max_speed);
        if (!std::isfinite(vn)) vn = 0;
        wl.velocity += (vn - wl.velocity.dot(wl.normal)) * wl.normal;
      }
    }
  }

  void evaluate_initial_forces() {
    compute_forces<true>(scalar(0), scalar(0));
    m_forces_valid = true;
  }

  void prepare_domain() {
    const auto& x = m_particles.positions();
    const std::size_t n = m_particles.size();
    if (m_skin_auto) m_skin = scalar(0.3) * m_particles.min_radius();
    if (!(m_skin > 0)) m_skin = scalar(1e-6);
    if (m_domain_fixed) {
      for (std::size_t s = 0; s < n; ++s) {
        if (!m_domain.contains(x[s])) {
          std::ostringstream os;
          os.precision(6);
          os << "lithodem: particle " << m_particles.ids()[s] << " at (";
          for (int d = 0; d < dim; ++d) os << (d ? ", " : "") << static_cast<double>(x[s][d]);
          os << ") is outside the detection domain [";
          for (int d = 0; d < dim; ++d)
            os << (d ? ", " : "") << static_cast<double>(m_domain.lo[d]);
          os << "] - [";
          for (int d = 0; d < dim; ++d)
            os << (d ? ", " : "") << static_cast<double>(m_domain.hi[d]);
          os << "]: enlarge the domain with set_domain() or remove the particle";
          throw domain_error(os.str());
        }
      }
    } else if (n > 0) {
      vec lo = x[0], hi = x[0];
      for (std::size_t s = 1; s < n; ++s) {
        lo = lo.cwiseMin(x[s]);
        hi = hi.cwiseMax(x[s]);
      }
      for (std::size_t s = 0; s < n; ++s) {
        if (!geom::all_finite(x[s]))
          throw domain_error("lithodem: particle " + std::to_string(m_particles.ids()[s]) +
                             " has a non-finite position");
      }
      const scalar pad = m_particles.max_radius() + m_skin;
      m_domain.lo = lo - vec::Constant(pad);
      m_domain.hi = hi + vec::Constant(pad);
    }
    check_precision();
  }

  // Positions are resolved no better than epsilon x |x|: far from the origin the contact
  // overlaps (1e-3 to 1e-2 of a radius) drown in round-off and the forces become noise without
  // any other symptom (float at 1 km with millimetre discs: overlaps wrong by 100 %, particles
  // at "rest" jittering at cm/s). Checked at every rebuild, off the force loop.
  void check_precision() const {
    const std::size_t n = m_particles.size();
    if (n == 0 || !(m_precision_limit < std::numeric_limits<scalar>::infinity())) return;
    const auto& x = m_particles.positions();
    scalar far = 0;
    std::size_t worst = 0;
    for (std::size_t s = 0; s < n; ++s) {
      const scalar a = x[s].cwiseAbs().maxCoeff();
      if (a > far) {
        far = a;
        worst = s;
      }
    }
    const scalar r_min = m_particles.min_radius();
    const double resolution =
        static_cast<double>(std::numeric_limits<scalar>::epsilon()) * static_cast<double>(far);
    if (!(resolution > static_cast<double>(m_precision_limit) * static_cast<double>(r_min))) return;
    std::ostringstream os;
    os.precision(4);
    os << "lithodem: particle " << m_particles.ids()[worst] << " at (";
    for (int d = 0; d < dim; ++d) os << (d ? ", " : "") << static_cast<double>(x[worst][d]);
    os << ") is too far from the origin for "
       << (std::is_same_v<scalar, float> ? "float" : "double")
       << " positions: they are resolved to " << resolution << " m there, "
       << resolution / static_cast<double>(r_min) << " x the smallest radius (precision limit "
       << static_cast<double>(m_precision_limit) << "), so a contact overlap of 1 % of a radius "
       << "carries a round-off of " << 100.0 * resolution / (0.01 * static_cast<double>(r_min))
       << " %. Move the scene towards the origin, use a double space (dim2, dim3), or relax the "
          "limit with set_precision_limit()";
    throw domain_error(os.str());
  }

  void rebuild() {
    prepare_domain();
    const auto& ids = m_particles.ids();
    m_pairs.clear();
    m_detector.find_pairs(m_particles, m_domain, m_skin, m_pairs);
    m_candidates.resize(m_pairs.size());
    for (std::size_t k = 0; k < m_pairs.size(); ++k)
      m_candidates[k] = candidate_of(m_pairs[k].a, m_pairs[k].b, ids);
    m_sort(m_candidates);
    m_contacts.merge(m_candidates);
    if constexpr (has_walls) {
      m_candidates.clear();
      const auto& x = m_particles.positions();
      const auto& r = m_particles.radii();
      for (std::size_t wk = 0; wk < m_walls.size(); ++wk) {
        const auto& wl = m_walls[wk];
        // Slots are in id order (ids grow with slots; removal keeps order).
        for (std::size_t s = 0; s < m_particles.size(); ++s) {
          if (wl.distance(x[s]) < r[s] + m_skin) {
            m_candidates.push_back({pair_key{static_cast<particle_id>(wk), ids[s]},
                                    static_cast<slot_index>(s), static_cast<slot_index>(s)});
          }
        }
      }
      m_wall_contacts.merge(m_candidates);
    }
    if constexpr (has_bonds) {
      m_bonds.refresh_slots([&](particle_id id) { return m_particles.slot_of(id); });
      relink_bonds();
    }
    m_r_min = m_particles.min_radius();
    m_disp_accum = 0;
    m_wall_disp_accum = 0;
    m_needs_rebuild = false;
    ++m_rebuilds;
    ++m_topology;
  }

  void relink_bonds() {
    ++m_topology;
    if constexpr (has_bonds) {
      m_bond_contact.assign(m_bonds.size(), npos32);
      m_contact_bond.assign(m_contacts.size(), npos32);
      const auto& bk = m_bonds.keys();
      const auto& ck = m_contacts.keys();
      std::size_t c = 0;
      for (std::size_t b = 0; b < bk.size(); ++b) {
        while (c < ck.size() && ck[c] < bk[b]) ++c;
        if (c < ck.size() && ck[c] == bk[b]) {
          m_bond_contact[b] = static_cast<std::uint32_t>(c);
          m_contact_bond[c] = static_cast<std::uint32_t>(b);
        }
      }
    }
  }

  // The critical-step estimate over the current pairs, bonds and wall contacts
  // (scene/critical_step.hpp).
  step_estimate estimate_critical_step() {
    if (m_particles.size() == 0) return {std::numeric_limits<scalar>::infinity(), 0};
    critical_step_estimate<Space> est(m_particles);
    for (std::size_t c = 0; c < m_contacts.size(); ++c) {
      if constexpr (has_bonds) {
        if (m_contact_bond[c] != npos32) continue;
      }
      const slot_index i = m_contacts.slots_i()[c], j = m_contacts.slots_j()[c];
      const auto g = geometry(i, j);
      if (g.overlap > 0) est.add(i, j, false, g, m_law.stiffness(g));
    }
    if constexpr (has_bonds) {
      for (std::size_t b = 0; b < m_bonds.size(); ++b) {
        const slot_index i = m_bonds.slots_i()[b], j = m_bonds.slots_j()[b];
        const auto g = geometry(i, j);
        est.add(i, j, false, g, m_law.bond_stiffness(g, m_bonds.states()[b]));
        // The contact part too, touching or not: a bonded pair sits at (or near) touching,
        // and its contact spring engages at the first compression. Counting it only while
        // overlap > 0 left a pair installed exactly touching with the bond alone, and a
        // contact much stiffer than the bond (3D parallel bond: k_n = 1e8 N/m against
        // k_n_bar A = 1.6e5 N/m) then ran 25 x above its critical step.
        est.add(i, j, false, g, m_law.stiffness(g));
      }
    }
    if constexpr (has_walls) {
      for (std::size_t c = 0; c < m_wall_contacts.size(); ++c) {
        const slot_index i = m_wall_contacts.slots_i()[c];
        const auto g = wall_geometry(m_walls[m_wall_contacts.keys()[c].lo], i, 0);
        if (g.overlap > 0) est.add(i, i, true, g, m_law.stiffness(g));
      }
    }
    // A particle without contacts may get one: estimate it with an identical partner.
    est.add_untouched(
        [this](const contact::pair_geometry<Space>& g) { return m_law.stiffness(g); });
    const auto r = est.finish();
    if (!est.finite()) return {r.dt, 0};
    m_last_critical = r.dt;
    return {r.dt, r.slot};
  }

  law_type m_law;
  detector_type m_detector;
  LITHODEM_NO_UNIQUE_ADDRESS damping_type m_damping;
  integrator_type m_integrator;
  particle_store<Space> m_particles;
  contact_store<contact_state> m_contacts;
  LITHODEM_NO_UNIQUE_ADDRESS detail::maybe<bond_store<bond_state>, has_bonds> m_bonds;
  std::vector<std::uint32_t> m_bond_contact, m_contact_bond;
  event_log<Space> m_events;
  LITHODEM_NO_UNIQUE_ADDRESS detail::maybe<std::vector<wall_type>, has_walls> m_walls;
  LITHODEM_NO_UNIQUE_ADDRESS detail::maybe<contact_store<contact_state>, has_walls> m_wall_contacts;

  box<Space> m_domain;
  bool m_domain_fixed = false;
  vec m_gravity = vec::Zero();
  std::vector<load> m_loads;
  scalar m_dt = 0;
  scalar m_safety = scalar(0.5);
  double m_time = 0;
  std::uint64_t m_step = 0;
  scalar m_skin = 0;
  bool m_skin_auto = true;
  scalar m_disp_accum = 0;
  scalar m_wall_disp_accum = 0;
  scalar m_last_vmax = 0;
  scalar m_last_critical = 0;
  scalar m_r_min = 0;
  bool m_needs_rebuild = true;
  bool m_forces_valid = false;
  std::size_t m_touching = 0;
  std::uint64_t m_rebuilds = 0;
  int m_threads = 1;
  bool m_vectorised = true;
  int m_particle_team = 1;  // blocks of the last per-particle pass (for_particles)
  std::vector<motion_partial> m_motion_part;
  bool m_track = false;
  energy_ledger m_acc;
  scalar m_guard_disp = scalar(0.5);
  scalar m_guard_overlap = scalar(0.5);
  scalar m_precision_limit = scalar(1e-4);

  std::vector<detect::slot_pair> m_pairs;
  std::vector<pair_candidate> m_candidates;
  candidate_sorter m_sort;
  std::vector<pass_acc> m_acc_t = std::vector<pass_acc>(1);
  // A team's force pass (compute_forces): its plan (scene/thread_team.hpp) and the wall
  // records (none in a scene without walls).
  thread_team<Space> m_team;
  LITHODEM_NO_UNIQUE_ADDRESS detail::maybe<std::vector<wall_record>, has_walls> m_wall_rec;
  bool m_team_pass = false;
  std::uint64_t m_topology = 0;  // changes of the pair stores' slots (thread_team::plan)
};

}  // namespace LITHODEM_ABI_NAMESPACE

}  // namespace lithodem

#endif
