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
/// servo walls). This class holds the scene's state and API; the stages run in the parts of
/// scene/ (particle_pass, detection_refresh, force_pass, commit, wall_motion; the table in
/// docs/architecture.md).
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
#include <lithodem/scene/commit.hpp>
#include <lithodem/scene/composition.hpp>
#include <lithodem/scene/critical_step.hpp>
#include <lithodem/scene/detection_refresh.hpp>
#include <lithodem/scene/event_log.hpp>
#include <lithodem/scene/force_pass.hpp>
#include <lithodem/scene/instability_guard.hpp>
#include <lithodem/scene/packed_state.hpp>
#include <lithodem/scene/pair_action.hpp>
#include <lithodem/scene/particle_pass.hpp>
#include <lithodem/scene/state_measures.hpp>
#include <lithodem/scene/state_visit.hpp>
#include <lithodem/scene/step_view.hpp>
#include <lithodem/scene/thread_team.hpp>
#include <lithodem/scene/wall_motion.hpp>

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
  energy_ledger energy() { return state_measures<simulation>::energy(*this); }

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
  double mean_contact_force() { return state_measures<simulation>::mean_contact_force(*this); }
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

  // The calls are documented on step_view; the passes run in particle_pass, force_pass and
  // packed_state.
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
  void kick(scalar h) { particle_pass<simulation>::kick(*this, h); }
  void drift(scalar h) { particle_pass<simulation>::drift(*this, h); }
  // The same operations on each particle in the same order as kick(hk), drift(hd): the same
  // bits, one pass.
  void kick_drift(scalar hk, scalar hd) { particle_pass<simulation>::kick_drift(*this, hk, hd); }
  void evaluate_forces() {
    compute_forces<true>(m_dt, scalar(0));
    m_forces_valid = true;
  }
  // evaluate_forces() then kick(h), the same bits: a thread team kicks its particle blocks
  // inside the force pass (after their damping), one parallel region fewer per step.
  void evaluate_forces_and_kick(scalar h) {
    const bool kicked = compute_forces<true>(m_dt, scalar(0), h);
    m_forces_valid = true;
    if (!kicked) kick(h);
  }
  void end_step() {
    m_time += static_cast<double>(m_dt);
    ++m_step;
    update_servos();
  }
  std::size_t state_size() const noexcept { return packed_state<simulation>::state_size(*this); }
  template <class Vector>
  void pack_state(Vector& y) const {
    packed_state<simulation>::pack_state(*this, y);
  }
  template <class Vector>
  void unpack_state(const Vector& y) {
    packed_state<simulation>::unpack_state(*this, y);
  }
  // Incremental springs see the motion of the last `offset` seconds; walls sit at their
  // committed position plus velocity x offset; nothing is committed.
  void evaluate_trial_forces(scalar offset) { compute_forces<false>(offset, offset); }
  template <class Vector>
  void state_derivative(Vector& dydt) const {
    packed_state<simulation>::state_derivative(*this, dydt);
  }
  template <class Vector>
  void finish_external_step(const Vector& y0, scalar h) {
    packed_state<simulation>::finish_external_step(*this, y0, h);
  }

 public:
  // ------------------------------------------------------------------ checkpoint

  /// Visits the complete dynamic state (checkpointing; io/checkpoint.hpp). The visitor has
  /// `array(name, std::vector<T>&)` and `value(name, T&)`.
  template <class Visitor>
  void visit_state(Visitor& v) {
    state_visit<simulation>::visit(*this, v);
  }

 private:
  // The scene's parts, each a friend reaching the stores below (docs/architecture.md); named
  // in full, since a friend declared by its plain name here would be a new template of this
  // inline namespace.
  template <class>
  friend struct lithodem::particle_pass;
  template <class>
  friend struct lithodem::force_pass;
  template <class>
  friend struct lithodem::commit_pass;
  template <class>
  friend struct lithodem::instability_guard;
  template <class>
  friend struct lithodem::detection_refresh;
  template <class>
  friend struct lithodem::packed_state;
  template <class>
  friend struct lithodem::state_visit;
  template <class>
  friend struct lithodem::state_measures;
  template <class>
  friend struct lithodem::critical_step_of;
  template <class>
  friend struct lithodem::wall_motion;

  using pass_acc = force_acc<Space>;
  using motion_partial = lithodem::motion_partial<scalar>;
  using wall_record = lithodem::wall_record<Space>;
  using action = pair_action<Space, law_type>;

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
    return action::pair_geometry_of(r[i], r[j], im[i], im[j], dx, d);
  }

  LITHODEM_ALWAYS_INLINE contact::pair_kinematics<Space> make_kinematics(
      slot_index i, slot_index j, const contact::pair_geometry<Space>& g) const {
    const auto& v = m_particles.velocities();
    const auto& w = m_particles.omegas();
    return action::pair_kinematics_of(v[i], v[j], w[i], w[j], g);
  }

  contact::pair_geometry<Space> wall_geometry(const wall_type& wl, slot_index i,
                                              scalar offset) const {
    return action::wall_geometry(m_particles, wl, i, offset);
  }

  // One evaluation of the forces (scene/force_pass.hpp), committed (Commit) or trial. dt: time
  // over which incremental springs advance (0 for a re-evaluation without motion); offset:
  // wall position offset (trial). kick_h > 0: a team also kicks its blocks by kick_h after
  // their damping where it can (returns true then; the caller kicks otherwise).
  template <bool Commit>
  bool compute_forces(scalar dt, scalar offset, scalar kick_h = scalar(0)) {
    return force_pass<simulation>::template run<Commit>(*this, dt, offset, kick_h);
  }

  void update_servos() { wall_motion<simulation>::update_servos(*this); }

  void evaluate_initial_forces() {
    compute_forces<true>(scalar(0), scalar(0));
    m_forces_valid = true;
  }

  // Detection (scene/detection_refresh.hpp).
  void prepare_domain() { detection_refresh<simulation>::prepare_domain(*this); }
  void rebuild() { detection_refresh<simulation>::rebuild(*this); }
  void relink_bonds() { detection_refresh<simulation>::relink_bonds(*this); }
  // (scene/critical_step.hpp).
  typename critical_step_estimate<Space>::result estimate_critical_step() {
    return critical_step_of<simulation>::estimate(*this);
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
