/// \file wall_motion.hpp
/// \brief lithodem::wall_motion: how the scene's walls move. Every wall moves with the drift
/// by h x its velocity (its largest displacement counts towards the rebuild schedule); at the
/// end of a step a servo wall sets its normal speed from the stress error, err = target -
/// stress (> 0: push harder), as v_n = relaxation x area x err / (stiffness x dt), within
/// +-max_speed (full speed towards the target while it touches nothing). boundary/wall.hpp
/// holds the wall itself and its parameters.
#ifndef LITHODEM_SCENE_WALL_MOTION_HPP
#define LITHODEM_SCENE_WALL_MOTION_HPP

#include <lithodem/boundary/wall.hpp>

#include <algorithm>
#include <cmath>

namespace lithodem {

/// The walls' motion of Scene (a lithodem::simulation, whose friend this is).
template <class Scene>
struct wall_motion {
  using scalar = typename Scene::scalar;
  static constexpr bool has_walls = Scene::has_walls;

  /// Every wall moves by h (s) x its velocity.
  static void move_walls(Scene& self, scalar h) {
    if constexpr (has_walls) {
      scalar wmax = 0;
      for (auto& wl : self.m_walls) {
        wl.point += h * wl.velocity;
        wl.displacement += h * wl.velocity;
        wmax = std::max(wmax, wl.velocity.norm());
      }
      self.m_wall_disp_accum += wmax * h;
    } else {
      (void)h;
    }
  }

  /// Servo walls set their normal velocity from the stress error (see the file comment).
  static void update_servos(Scene& self) {
    if constexpr (has_walls) {
      for (auto& wl : self.m_walls) {
        if (wl.control != boundary::wall_control::servo) continue;
        const scalar err = wl.target_stress - wl.stress();  // > 0: push harder
        scalar vn;
        if (wl.stiffness > 0) {
          vn = wl.relaxation * wl.area * err / (wl.stiffness * self.m_dt);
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
};

}  // namespace lithodem

#endif
