/// \file wall.hpp
/// \brief Rigid walls (lines in 2D, planes in 3D) with velocity or servo (stress) control.
///
/// A wall is the infinite line or plane through `point` with unit `normal` pointing into the
/// region where the particles are. A particle touches the wall when its centre is closer than
/// its radius. Walls are kinematic: they move with their velocity and are not pushed by the
/// particles; the force the particles exert on a wall is measured every step.
///
/// Stress sign: compression positive, stress = -(force . normal) / area, where `area` is the
/// wall length times the unit thickness in 2D (m x 1 m) or its area in 3D, set by the user
/// (for a box, the current width of the sample).
///
/// Servo control (PFC servo mechanism): each step the normal velocity becomes
///   v_n = relaxation * area * (target - stress) / (K * dt),
/// K being the summed normal stiffness of the wall's current contacts, clamped to
/// |v_n| <= max_speed. With relaxation = 0.5 the stress error is halved per step if the
/// packing were rigid; smaller values are smoother. A servo wall that touches nothing
/// (K = 0) moves at max_speed towards (or away from) the particles, which is why a servo wall
/// needs a finite max_speed. The velocity set at the end of one step is used in the next.
#ifndef LITHODEM_BOUNDARY_WALL_HPP
#define LITHODEM_BOUNDARY_WALL_HPP

#include <lithodem/core/error.hpp>
#include <lithodem/core/space.hpp>

#include <cmath>
#include <cstdint>
#include <limits>

namespace lithodem::boundary {

/// How a wall moves.
enum class wall_control : std::uint8_t {
  velocity,  ///< moves with its prescribed velocity
  servo,     ///< normal velocity adjusted to hold target_stress
};

/// A rigid wall.
template <class Space>
struct wall {
  using scalar = typename Space::scalar;
  using vec = typename Space::vec;

  vec point = vec::Zero();     ///< a point of the wall (m)
  vec normal = vec::UnitY();   ///< unit normal pointing towards the particles
  vec velocity = vec::Zero();  ///< velocity (m/s); the servo sets its normal component
  wall_control control = wall_control::velocity;  ///< velocity or servo control
  scalar target_stress = 0;                       ///< servo target (Pa), compression positive
  scalar relaxation = scalar(0.5);                ///< servo relaxation factor, (0, 1]
  /// Servo speed limit (m/s): finite and > 0 for a servo wall (its approach speed while it
  /// touches nothing); unused by velocity-controlled walls.
  scalar max_speed = std::numeric_limits<scalar>::infinity();
  scalar area = 1;  ///< length x unit thickness (2D) or area (3D) for the stress (m^2)

  // Measured at every force evaluation (read them, do not set them).
  vec force = vec::Zero();         ///< force exerted by the particles on the wall (N)
  scalar stiffness = 0;            ///< summed normal stiffness of the touching contacts (N/m)
  std::uint32_t contacts = 0;      ///< number of touching particles
  vec displacement = vec::Zero();  ///< displacement since the wall was added (m)

  /// A velocity-controlled wall through \p p with normal \p n (normalised here).
  static wall plane(const vec& p, const vec& n, const vec& v = vec::Zero()) {
    wall w;
    w.point = p;
    w.normal = n.normalized();
    w.velocity = v;
    return w;
  }
  /// Normal stress on the wall (Pa), compression positive.
  scalar stress() const noexcept { return -force.dot(normal) / area; }
  /// Signed distance of a point from the wall plane, positive on the particle side (m).
  scalar distance(const vec& x) const noexcept { return (x - point).dot(normal); }

  /// Checks the wall's parameters.
  void validate() const {
    check::finite_vector("wall.point", point);
    check::finite_vector("wall.normal", normal);
    check::finite_vector("wall.velocity", velocity);
    if (std::abs(static_cast<double>(normal.norm()) - 1.0) > 1e-6)
      throw invalid_parameter("wall.normal.norm", static_cast<double>(normal.norm()),
                              "1 (a unit vector; use wall::plane to normalise)");
    check::positive("wall.area", area);
    if (control == wall_control::servo) {
      check::finite("wall.target_stress", target_stress);
      if (!(relaxation > 0 && relaxation <= 1))
        throw invalid_parameter("wall.relaxation", static_cast<double>(relaxation), "(0, 1]");
      // An infinite limit would leave a wall without contacts standing still (its servo speed
      // A * error / (K dt) is undefined for K = 0).
      if (!(std::isfinite(static_cast<double>(max_speed)) && max_speed > 0))
        throw invalid_parameter("wall.max_speed", static_cast<double>(max_speed),
                                "finite and > 0 for a servo wall (its approach speed when it "
                                "touches nothing)");
    }
  }
};

/// Policy: the scene has rigid walls.
struct rigid_walls {
  static constexpr bool enabled = true;
};
/// Policy: the scene has no walls (no storage, no wall loop).
struct no_walls {
  static constexpr bool enabled = false;
};

}  // namespace lithodem::boundary

#endif
