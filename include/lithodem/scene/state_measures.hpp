/// \file state_measures.hpp
/// \brief lithodem::state_measures: what the scene reports about its state on demand, off
/// the step: the energy ledger with its kinetic and elastic terms computed now, and the mean
/// contact force (of lithodem::simulation::mechanical_ratio()). The laws are evaluated
/// without advancing their history.
#ifndef LITHODEM_SCENE_STATE_MEASURES_HPP
#define LITHODEM_SCENE_STATE_MEASURES_HPP

#include <lithodem/core/energy_ledger.hpp>
#include <lithodem/core/pair_key.hpp>
#include <lithodem/core/space.hpp>

#include <cstddef>
#include <cstdint>

namespace lithodem {

/// The on-demand measures of Scene (a lithodem::simulation, whose friend this is).
template <class Scene>
struct state_measures {
  using scalar = typename Scene::scalar;
  using contact_state = typename Scene::contact_state;
  static constexpr bool has_bonds = Scene::has_bonds;
  static constexpr bool has_walls = Scene::has_walls;

  /// The energy ledger now: the accumulated terms and the kinetic and elastic energy (J).
  static energy_ledger energy(Scene& self) {
    if (self.m_needs_rebuild) self.rebuild();
    energy_ledger e = self.m_acc;
    const auto& v = self.m_particles.velocities();
    const auto& w = self.m_particles.omegas();
    const auto& im = self.m_particles.inverse_inertial_masses();
    const auto& ii = self.m_particles.inverse_inertial_inertias();
    for (std::size_t s = 0; s < self.m_particles.size(); ++s) {
      e.kinetic_translation += 0.5 * static_cast<double>(v[s].squaredNorm() / im[s]);
      e.kinetic_rotation += 0.5 * static_cast<double>(geom::angvel_norm2(w[s]) / ii[s]);
    }
    const auto& cs = self.m_contacts;
    for (std::size_t c = 0; c < cs.size(); ++c) {
      if constexpr (has_bonds) {
        if (self.m_contact_bond[c] != npos32) continue;
      }
      const auto g = self.geometry(cs.slots_i()[c], cs.slots_j()[c]);
      if (g.overlap > 0)
        e.elastic_contact += static_cast<double>(self.m_law.elastic_energy(g, cs.state(c)));
    }
    if constexpr (has_bonds) {
      for (std::size_t b = 0; b < self.m_bonds.size(); ++b) {
        const auto g = self.geometry(self.m_bonds.slots_i()[b], self.m_bonds.slots_j()[b]);
        e.elastic_bond += static_cast<double>(self.m_law.bond_energy(g, self.m_bonds.states()[b]));
        const std::uint32_t c = self.m_bond_contact[b];
        if (c != npos32 && g.overlap > 0)
          e.elastic_contact += static_cast<double>(self.m_law.elastic_energy(g, cs.state(c)));
      }
    }
    if constexpr (has_walls) {
      for (std::size_t c = 0; c < self.m_wall_contacts.size(); ++c) {
        const auto& key = self.m_wall_contacts.keys()[c];
        const auto g =
            self.wall_geometry(self.m_walls[key.lo], self.m_wall_contacts.slots_i()[c], 0);
        if (g.overlap > 0)
          e.elastic_contact +=
              static_cast<double>(self.m_law.elastic_energy(g, self.m_wall_contacts.state(c)));
      }
    }
    return e;
  }

  /// Mean contact force magnitude (N) over touching contacts, bonds and wall contacts.
  static double mean_contact_force(Scene& self) {
    if (self.m_needs_rebuild) self.rebuild();
    double sum = 0;
    std::size_t count = 0;
    for (std::size_t c = 0; c < self.m_contacts.size(); ++c) {
      if constexpr (has_bonds) {
        if (self.m_contact_bond[c] != npos32) continue;
      }
      const slot_index i = self.m_contacts.slots_i()[c], j = self.m_contacts.slots_j()[c];
      const auto g = self.geometry(i, j);
      if (!(g.overlap > 0)) continue;
      sum += static_cast<double>(
          self.m_law.contact(g, self.make_kinematics(i, j, g), scalar(0), self.m_contacts.state(c))
              .f.force.norm());
      ++count;
    }
    if constexpr (has_bonds) {
      for (std::size_t b = 0; b < self.m_bonds.size(); ++b) {
        const slot_index i = self.m_bonds.slots_i()[b], j = self.m_bonds.slots_j()[b];
        const auto g = self.geometry(i, j);
        const std::uint32_t c = self.m_bond_contact[b];
        const contact_state cs = c != npos32 ? self.m_contacts.state(c) : contact_state{};
        sum += static_cast<double>(
            self.m_law
                .bonded(g, self.make_kinematics(i, j, g), scalar(0), cs, self.m_bonds.states()[b])
                .f.force.norm());
        ++count;
      }
    }
    if constexpr (has_walls) {
      for (const auto& w : self.m_walls) {
        sum += static_cast<double>(w.force.norm());
        count += w.contacts > 0 ? w.contacts : 0;
      }
    }
    return count > 0 ? sum / static_cast<double>(count) : 0.0;
  }
};

}  // namespace lithodem

#endif
