/// \file instability_guard.hpp
/// \brief lithodem::instability_guard: the scene's instability guard. A particle moving too
/// far in one step, a non-finite state or a pair overlapping too deeply stops the run with an
/// instability_error that names the particle or pair and suggests a time step
/// (docs/stability.md).
#ifndef LITHODEM_SCENE_INSTABILITY_GUARD_HPP
#define LITHODEM_SCENE_INSTABILITY_GUARD_HPP

#include <lithodem/core/config.hpp>
#include <lithodem/core/error.hpp>
#include <lithodem/core/pair_key.hpp>
#include <lithodem/core/space.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

namespace lithodem {

/// The instability guard of Scene (a lithodem::simulation, whose friend this is).
template <class Scene>
struct instability_guard {
  using scalar = typename Scene::scalar;
  static constexpr bool has_bonds = Scene::has_bonds;
  static constexpr bool has_walls = Scene::has_walls;

  // The deepest overlap of a force pass stops the run: idx is the contact index, or a bond's
  // | 0x80000000, or a wall contact's | 0x40000000; ratio the overlap over the smaller radius.
  [[noreturn]] static void report_overlap(Scene& self, std::uint32_t idx, scalar ratio,
                                          bool during_run) {
    particle_id a = 0, b = 0;
    std::string what;
    bool wall = false;
    if (idx & 0x80000000u) {
      if constexpr (has_bonds) {
        const auto& key = self.m_bonds.keys()[idx & 0x7fffffffu];
        a = key.lo;
        b = key.hi;
      }
      what = "bonded pair";
    } else if (idx & 0x40000000u) {
      if constexpr (has_walls) {
        const auto& key = self.m_wall_contacts.keys()[idx & 0x3fffffffu];
        a = key.hi;
        b = key.lo;
      }
      what = "particle and wall";
      wall = true;
    } else {
      a = self.m_contacts.keys()[idx].lo;
      b = self.m_contacts.keys()[idx].hi;
      what = "particles";
    }
    std::ostringstream os;
    os.precision(4);
    os << "overlap of " << static_cast<double>(ratio) << " x the smaller radius between " << what;
    // A wall contact names both roles: "particle and wall 3 and 0" read as two particles.
    if (wall) {
      os << ": particle " << a << ", wall " << b;
    } else {
      os << " " << a << " and " << b;
    }
    os << " (guard limit " << static_cast<double>(self.m_guard_overlap)
       << "): the configuration overlaps far beyond normal, or the time step or loading rate "
          "is too large";
    // The initial configuration (no step taken yet) is as given and its estimate applies; an
    // overlap reached by stepping is a blow-up, whose configuration (contacts opened, levers
    // crushed) says little about a safe step.
    const scalar sug =
        during_run ? after_blow_up(self, suggested_time_step(self)) : suggested_time_step(self);
    throw instability_error(os.str(), self.m_step, a, static_cast<double>(sug));
  }

  // safety x the estimate of the configuration now; the estimate kept for later suggestions
  // (m_last_critical) stays the one of the last sane configuration.
  static scalar suggested_time_step(Scene& self) {
    const scalar kept = self.m_last_critical;
    scalar s = 0;
    try {
      s = self.m_safety * self.estimate_critical_step().dt;
    } catch (...) {
      s = 0;
    }
    if (kept > 0) self.m_last_critical = kept;
    return s;
  }

  // A suggestion after the run blew up: never more than safety x the last estimate of a sane
  // configuration, nor more than half the step that just failed (when the run blew up at or
  // below the suggestion, the estimate did not hold for this configuration, and repeating it
  // would be no advice at all).
  static scalar after_blow_up(const Scene& self, scalar s) {
    if (self.m_last_critical > 0) s = std::min(s, self.m_safety * self.m_last_critical);
    if (self.m_dt > 0) s = std::min(s, scalar(0.5) * self.m_dt);
    return s;
  }

  // A particle whose centre or surface (rotation) moves more than guard_disp x the smallest
  // radius in one step, or a non-finite velocity anywhere, stops the run.
  static void guard_motion(const Scene& self, scalar vmax2, scalar spin2, scalar finite_sum,
                           scalar h) {
    const scalar lim = self.m_guard_disp * self.m_r_min;
    const bool ok =
        vmax2 * h * h <= lim * lim && spin2 * h * h <= lim * lim && std::isfinite(finite_sum);
    if (LITHODEM_UNLIKELY(!ok)) report_motion(self, h);
  }

  [[noreturn]] static void report_motion(const Scene& self, scalar h) {
    const auto& v = self.m_particles.velocities();
    const auto& w = self.m_particles.omegas();
    const auto& x = self.m_particles.positions();
    std::size_t worst = 0;
    scalar worst_v = -1;
    bool nonfinite = false;
    for (std::size_t s = 0; s < self.m_particles.size(); ++s) {
      if (!geom::all_finite(v[s]) || !geom::all_finite(w[s]) || !geom::all_finite(x[s])) {
        worst = s;
        nonfinite = true;
        break;
      }
      const scalar r = self.m_particles.radii()[s];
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
         << static_cast<double>(std::sqrt(worst_v) * h / self.m_r_min)
         << " x the smallest radius in one step (guard limit "
         << static_cast<double>(self.m_guard_disp) << ")";
    }
    const particle_id id = self.m_particles.ids()[worst];
    // Estimate on a sane state is impossible after a blow-up: report the last good estimate
    // (capped, see after_blow_up()).
    const scalar sug =
        after_blow_up(self, self.m_safety *
                                (self.m_last_critical > 0 ? self.m_last_critical : self.m_dt));
    throw instability_error(os.str(), self.m_step, id, static_cast<double>(sug));
  }
};

}  // namespace lithodem

#endif
