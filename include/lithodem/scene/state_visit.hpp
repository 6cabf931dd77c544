/// \file state_visit.hpp
/// \brief lithodem::state_visit: the scene's checkpoint hooks. One visitor walks every part of
/// the dynamic state by name (the stores' arrays, then the scalars and flags), so that a
/// writer (io/checkpoint.hpp, lab/state_archive.hpp) and a reader see the same list in the
/// same order; after a read the particle store rebuilds its id map and the thread team its
/// plan. A new member of the scene that a resumed run needs belongs here.
#ifndef LITHODEM_SCENE_STATE_VISIT_HPP
#define LITHODEM_SCENE_STATE_VISIT_HPP

#include <lithodem/core/pair_key.hpp>

namespace lithodem {

/// The checkpoint hooks of Scene (a lithodem::simulation, whose friend this is).
template <class Scene>
struct state_visit {
  using scalar = typename Scene::scalar;
  static constexpr bool has_bonds = Scene::has_bonds;
  static constexpr bool has_walls = Scene::has_walls;

  /// Visits the complete dynamic state of self (checkpointing; io/checkpoint.hpp). The visitor has
  /// `array(name, std::vector<T>&)` and `value(name, T&)`.
  template <class Visitor>
  static void visit(Scene& self, Visitor& v) {
    auto arr = [&](const char* name, auto& vecref) { v.array(name, vecref); };
    self.m_particles.visit_arrays(arr);
    self.m_contacts.visit_arrays("contacts", arr);
    if constexpr (has_bonds) {
      self.m_bonds.visit_arrays("bonds", arr);
      v.array("bond_contact", self.m_bond_contact);
      v.array("contact_bond", self.m_contact_bond);
    }
    if constexpr (has_walls) {
      v.array("walls", self.m_walls);
      self.m_wall_contacts.visit_arrays("wall_contacts", arr);
    }
    self.m_events.visit_arrays(arr);
    particle_id next_id = self.m_particles.id_bound();
    scalar mass_scale = self.m_particles.mass_scale();
    v.value("next_id", next_id);
    v.value("mass_scale", mass_scale);
    v.value("domain", self.m_domain);
    v.value("domain_fixed", self.m_domain_fixed);
    v.value("gravity", self.m_gravity);
    v.array("loads", self.m_loads);
    v.value("dt", self.m_dt);
    v.value("safety", self.m_safety);
    v.value("time", self.m_time);
    v.value("step", self.m_step);
    v.value("skin", self.m_skin);
    v.value("skin_auto", self.m_skin_auto);
    v.value("disp_accum", self.m_disp_accum);
    v.value("wall_disp_accum", self.m_wall_disp_accum);
    v.value("last_vmax", self.m_last_vmax);
    v.value("r_min", self.m_r_min);
    v.value("needs_rebuild", self.m_needs_rebuild);
    v.value("forces_valid", self.m_forces_valid);
    v.value("touching", self.m_touching);
    v.value("rebuilds", self.m_rebuilds);
    v.value("track", self.m_track);
    v.value("ledger", self.m_acc);
    v.value("guard_disp", self.m_guard_disp);
    v.value("guard_overlap", self.m_guard_overlap);
    self.m_particles.restore_after_read(next_id, mass_scale);
    ++self.m_topology;  // the stores may have been read
  }
};

}  // namespace lithodem

#endif
