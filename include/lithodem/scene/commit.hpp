/// \file commit.hpp
/// \brief lithodem::commit_pass: what a force pass leaves behind once its loops are done.
/// The threads' accumulators (lithodem::force_acc) are combined in thread order, which is
/// pair order; a committing pass then books the energy ledger's terms, records the touching
/// count, and applies the breakage events in bond-key order, so that the events, the bond
/// store and every later step are the same bits for any thread count.
#ifndef LITHODEM_SCENE_COMMIT_HPP
#define LITHODEM_SCENE_COMMIT_HPP

#include <lithodem/contact/pair.hpp>
#include <lithodem/core/pair_key.hpp>
#include <lithodem/core/particle_store.hpp>
#include <lithodem/core/space.hpp>
#include <lithodem/scene/detection_refresh.hpp>
#include <lithodem/scene/event_log.hpp>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace lithodem {

/// A bond that broke in a force pass, kept until the pass commits.
template <class Space>
struct pending_break {
  std::uint32_t bond;            ///< index in the bond store
  contact::failure_mode mode;    ///< how it broke
  double energy;                 ///< elastic energy released (J)
  typename Space::vec position;  ///< the contact point (m)
};

/// One thread's sums over its share of a force pass.
template <class Space>
struct force_acc {
  double friction = 0, dashpot = 0, breakage = 0;  ///< work of the pass (J)
  std::size_t touching = 0;                        ///< touching pairs and intact bonds
  /// The deepest overlap: a contact index, or a bond's | 0x80000000, or a wall contact's
  /// | 0x40000000 (npos32: none above the guard), and its overlap over the smaller radius.
  std::uint32_t bad_overlap = npos32;
  typename Space::scalar bad_ratio = 0;
  std::vector<pending_break<Space>> breaks;  ///< in bond order
  void reset() {
    friction = dashpot = breakage = 0;
    touching = 0;
    bad_overlap = npos32;
    bad_ratio = 0;
    breaks.clear();
  }
};

/// The commit of Scene's force pass (Scene: a lithodem::simulation, whose friend this is).
template <class Scene>
struct commit_pass {
  using Space = typename Scene::space_type;
  using pass_acc = force_acc<Space>;
  static constexpr int dim = Scene::dim;
  static constexpr bool has_bonds = Scene::has_bonds;

  // The threads' accumulators 1 .. nt-1 added to thread 0's, in thread order (each thread's
  // pairs and bonds follow those of the thread before it: the breaks stay in bond order).
  static pass_acc& merge_threads(Scene& self, int nt) {
    pass_acc& acc = self.m_acc_t[0];
    for (int t = 1; t < nt; ++t) {
      acc.friction += self.m_acc_t[t].friction;
      acc.dashpot += self.m_acc_t[t].dashpot;
      acc.breakage += self.m_acc_t[t].breakage;
      acc.touching += self.m_acc_t[t].touching;
      if (self.m_acc_t[t].bad_ratio > acc.bad_ratio) {
        acc.bad_ratio = self.m_acc_t[t].bad_ratio;
        acc.bad_overlap = self.m_acc_t[t].bad_overlap;
      }
      acc.breaks.insert(acc.breaks.end(), self.m_acc_t[t].breaks.begin(),
                        self.m_acc_t[t].breaks.end());
    }
    return acc;
  }

  // A committing pass over dt (s): the touching count, the ledger's terms (damping and wall
  // powers in W, booked over dt), the breakage events.
  static void commit(Scene& self, const pass_acc& acc, typename Scene::scalar dt,
                     typename Scene::scalar damping_power, double wall_power) {
    self.m_touching = acc.touching;
    if (self.m_track) {
      self.m_acc.friction_dissipation += acc.friction;
      self.m_acc.dashpot_dissipation += acc.dashpot;
      self.m_acc.breakage_release += acc.breakage;
      self.m_acc.damping_dissipation -= static_cast<double>(damping_power * dt);
      self.m_acc.wall_work += wall_power * static_cast<double>(dt);
      self.m_acc.fixity_work += fixity_power(self) * static_cast<double>(dt);
    }
    if (!acc.breaks.empty()) apply_breaks(self, acc.breaks);
  }

  // Power of the prescribed-velocity constraints: they cancel the applied force on fixed
  // degrees of freedom.
  static double fixity_power(const Scene& self) {
    double p = 0;
    const auto& fx = self.m_particles.fixities();
    const auto& f = self.m_particles.forces();
    const auto& t = self.m_particles.torques();
    const auto& v = self.m_particles.velocities();
    const auto& w = self.m_particles.omegas();
    for (std::size_t s = 0; s < self.m_particles.size(); ++s) {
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

  static void apply_breaks(Scene& self, const std::vector<pending_break<Space>>& breaks) {
    if constexpr (has_bonds) {
      std::vector<char> flag(self.m_bonds.size(), 0);
      for (const auto& b : breaks) {
        flag[b.bond] = 1;
        break_event<Space> e;
        e.step = self.m_step + 1;
        e.time = self.m_time + static_cast<double>(self.m_dt);
        e.id_i = self.m_bonds.keys()[b.bond].lo;
        e.id_j = self.m_bonds.keys()[b.bond].hi;
        e.position = b.position;
        e.mode = b.mode;
        e.released_energy = b.energy;
        self.m_events.push(e);
      }
      self.m_bonds.erase_flagged(flag);
      detection_refresh<Scene>::relink_bonds(self);
    } else {
      (void)breaks;
    }
  }
};

}  // namespace lithodem

#endif
