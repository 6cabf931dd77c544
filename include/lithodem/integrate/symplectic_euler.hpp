/// \file symplectic_euler.hpp
/// \brief Symplectic (semi-implicit) Euler: v(t+dt) = v(t) + dt F(t)/m, x(t+dt) = x(t) + dt
/// v(t+dt).
///
/// First order, symplectic for conservative forces; one force evaluation per step like
/// velocity Verlet, with the velocity and position at the same time level.
#ifndef LITHODEM_INTEGRATE_SYMPLECTIC_EULER_HPP
#define LITHODEM_INTEGRATE_SYMPLECTIC_EULER_HPP

namespace lithodem::integrate {

/// Symplectic Euler with rotation.
struct symplectic_euler {
  /// Nominal global order of accuracy.
  static constexpr int order = 1;
  /// Advances the system by one time step.
  template <class System>
  void step(System& sys) const {
    const auto dt = sys.time_step();
    sys.begin_step();
    sys.kick(dt);
    sys.drift(dt);
    sys.evaluate_forces();
    sys.end_step();
  }
};

}  // namespace lithodem::integrate

#endif
