/// \file critical_step.hpp
/// \brief The critical time-step estimate of a scene: a Gershgorin bound on the largest
/// eigenvalue of the mass-normalised stiffness matrix of its pairs, walls and bonds
/// (docs/conventions.md, "The critical time step"). Used by lithodem::simulation.
///
/// Each pair adds the rank-one contributions of its normal, tangential and rolling springs to
/// the rows of its two particles (translation and rotation rows apart), in mass-normalised
/// coordinates; a particle without any pair is estimated against an identical partner, since
/// it may get one. The largest row sum bounds omega_max^2, and dt_crit = 2 / omega_max
/// (sqrt(1 + zeta^2) - zeta) with zeta the largest damping ratio of the springs.
#ifndef LITHODEM_SCENE_CRITICAL_STEP_HPP
#define LITHODEM_SCENE_CRITICAL_STEP_HPP

#include <lithodem/contact/pair.hpp>
#include <lithodem/core/pair_key.hpp>
#include <lithodem/core/particle_store.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

namespace lithodem {

/// Accumulates the Gershgorin rows of one estimate (see the file comment).
template <class Space>
class critical_step_estimate {
 public:
  using scalar = typename Space::scalar;
  using vec = typename Space::vec;
  static constexpr int dim = Space::dim;

  /// The estimate: dt_crit (s; infinite when nothing is stiff) and the slot of the particle
  /// whose row gave it.
  struct result {
    scalar dt;
    slot_index slot;
  };

  explicit critical_step_estimate(const particle_store<Space>& p)
      : m_p(p), m_row_t(p.size(), 0.0), m_row_r(p.size(), 0.0), m_touched(p.size(), 0) {}

  /// Adds the springs st of a pair (i, j) with geometry g; a wall contact (wall = true)
  /// has particle i only.
  void add(slot_index i, slot_index j, bool wall, const contact::pair_geometry<Space>& g,
           const contact::pair_stiffness<scalar>& st) {
    // Rank-one Gershgorin contributions in mass-normalised coordinates: for a mode with
    // kinematic vector g over the blocks (translation i, translation j, rotation i, rotation j)
    // the stiffness k adds k |g_p| sum_q |g_q| to row p.
    const double ti = gt(i), tj = wall ? 0.0 : gt(j);
    const double hi = static_cast<double>(g.lever_i) * gr(i);
    const double hj = wall ? 0.0 : static_cast<double>(g.lever_j) * gr(j);
    const double ri = gr(i), rj = wall ? 0.0 : gr(j);
    const double kn = st.normal, ks = st.tangential, kr = st.rolling;
    const double kt = std::max(kn, ks);  // n n^T kn + t t^T ks has norm max(kn, ks)
    m_row_t[i] += kt * ti * (ti + tj) + ks * ti * (hi + hj);
    m_row_r[i] += ks * hi * (ti + tj + hi + hj) + kr * ri * (ri + rj);
    if (!wall) {
      m_row_t[j] += kt * tj * (ti + tj) + ks * tj * (hi + hj);
      m_row_r[j] += ks * hj * (ti + tj + hi + hj) + kr * rj * (ri + rj);
      m_touched[j] = 1;
    }
    m_touched[i] = 1;
    m_zeta = std::max(m_zeta, static_cast<double>(st.damping_ratio));
  }

  /// Adds, for every particle without a pair, the springs stiffness_of(g) of a contact with
  /// an identical partner at touching.
  template <class StiffnessOf>
  void add_untouched(StiffnessOf&& stiffness_of) {
    const auto& r = m_p.radii();
    const auto& im = m_p.inverse_inertial_masses();
    for (std::size_t s = 0; s < m_p.size(); ++s) {
      if (m_touched[s]) continue;
      contact::pair_geometry<Space> g;
      g.normal = vec::UnitX();
      g.distance = 2 * r[s];
      g.overlap = 0;
      g.radius_i = g.radius_j = r[s];
      g.radius_common = r[s];
      g.radius_min = r[s];
      g.lever_i = g.lever_j = r[s];
      g.mass_eff = scalar(0.5) / im[s];
      const auto st = stiffness_of(g);
      const slot_index k = static_cast<slot_index>(s);
      const double t = gt(k), h = static_cast<double>(r[s]) * gr(k), q = gr(k);
      const double kt = std::max<double>(st.normal, st.tangential);
      m_row_t[s] += kt * t * (2 * t) + st.tangential * t * (2 * h);
      m_row_r[s] += st.tangential * h * (2 * t + 2 * h) + st.rolling * q * (2 * q);
      m_zeta = std::max(m_zeta, static_cast<double>(st.damping_ratio));
    }
  }

  /// True when some row is stiff (the estimate is finite).
  bool finite() const noexcept { return worst().second > 0; }
  /// The estimate from the rows so far.
  result finish() const {
    const auto [slot, w2] = worst();
    if (!(w2 > 0)) return {std::numeric_limits<scalar>::infinity(), 0};
    const double dt = 2.0 / std::sqrt(w2) * (std::sqrt(1.0 + m_zeta * m_zeta) - m_zeta);
    return {static_cast<scalar>(dt), slot};
  }

 private:
  // A particle is translationally fixed when all of its dimension's translation bits are set.
  static constexpr std::uint8_t all_translation = dim == 2 ? (fix_x | fix_y) : fix_translation;
  double gt(slot_index s) const {
    const auto& fx = m_p.fixities();
    return (fx[s] & all_translation) == all_translation
               ? 0.0
               : std::sqrt(static_cast<double>(m_p.inverse_inertial_masses()[s]));
  }
  double gr(slot_index s) const {
    return (m_p.fixities()[s] & fix_rotation)
               ? 0.0
               : std::sqrt(static_cast<double>(m_p.inverse_inertial_inertias()[s]));
  }
  std::pair<slot_index, double> worst() const {
    double w2 = 0;
    slot_index worst = 0;
    for (std::size_t s = 0; s < m_row_t.size(); ++s) {
      const double rs = std::max(m_row_t[s], m_row_r[s]);
      if (rs > w2) {
        w2 = rs;
        worst = static_cast<slot_index>(s);
      }
    }
    return {worst, w2};
  }

  const particle_store<Space>& m_p;
  std::vector<double> m_row_t, m_row_r;
  std::vector<char> m_touched;
  double m_zeta = 0;
};

/// The estimate over the current pairs, bonds and wall contacts of Scene (a
/// lithodem::simulation, whose friend this is); an estimate with a finite step is kept as the
/// scene's last sane one (for the instability guard's suggestions).
template <class Scene>
struct critical_step_of {
  using Space = typename Scene::space_type;
  static constexpr bool has_bonds = Scene::has_bonds;
  static constexpr bool has_walls = Scene::has_walls;

  static typename critical_step_estimate<Space>::result estimate(Scene& self) {
    if (self.m_particles.size() == 0)
      return {std::numeric_limits<typename Scene::scalar>::infinity(), 0};
    critical_step_estimate<Space> est(self.m_particles);
    for (std::size_t c = 0; c < self.m_contacts.size(); ++c) {
      if constexpr (has_bonds) {
        if (self.m_contact_bond[c] != npos32) continue;
      }
      const slot_index i = self.m_contacts.slots_i()[c], j = self.m_contacts.slots_j()[c];
      const auto g = self.geometry(i, j);
      if (g.overlap > 0) est.add(i, j, false, g, self.m_law.stiffness(g));
    }
    if constexpr (has_bonds) {
      for (std::size_t b = 0; b < self.m_bonds.size(); ++b) {
        const slot_index i = self.m_bonds.slots_i()[b], j = self.m_bonds.slots_j()[b];
        const auto g = self.geometry(i, j);
        est.add(i, j, false, g, self.m_law.bond_stiffness(g, self.m_bonds.states()[b]));
        // The contact part too, touching or not: a bonded pair sits at (or near) touching,
        // and its contact spring engages at the first compression. Counting it only while
        // overlap > 0 left a pair installed exactly touching with the bond alone, and a
        // contact much stiffer than the bond (3D parallel bond: k_n = 1e8 N/m against
        // k_n_bar A = 1.6e5 N/m) then ran 25 x above its critical step.
        est.add(i, j, false, g, self.m_law.stiffness(g));
      }
    }
    if constexpr (has_walls) {
      for (std::size_t c = 0; c < self.m_wall_contacts.size(); ++c) {
        const slot_index i = self.m_wall_contacts.slots_i()[c];
        const auto g = self.wall_geometry(self.m_walls[self.m_wall_contacts.keys()[c].lo], i, 0);
        if (g.overlap > 0) est.add(i, i, true, g, self.m_law.stiffness(g));
      }
    }
    // A particle without contacts may get one: estimate it with an identical partner.
    est.add_untouched(
        [&self](const contact::pair_geometry<Space>& g) { return self.m_law.stiffness(g); });
    const auto r = est.finish();
    if (!est.finite()) return {r.dt, 0};
    self.m_last_critical = r.dt;
    return {r.dt, r.slot};
  }
};

}  // namespace lithodem

#endif
