/// \file velocity_verlet.hpp
/// \brief Velocity Verlet with rotation (kick-drift-kick), the scheme of LAMMPS fix nve/sphere.
///
/// v(t+dt/2) = v(t) + dt/2 F(t)/m;  x(t+dt) = x(t) + dt v(t+dt/2);  F(t+dt);
/// v(t+dt) = v(t+dt/2) + dt/2 F(t+dt)/m, and the same for rotation. Positions coincide with
/// those of the central-difference (leap-frog) scheme of PFC; velocity-dependent forces
/// (dashpots, local damping) see the half-step velocity. Second order, symplectic for
/// conservative forces.
#ifndef LITHODEM_INTEGRATE_VELOCITY_VERLET_HPP
#define LITHODEM_INTEGRATE_VELOCITY_VERLET_HPP

namespace lithodem::integrate {

/// Velocity Verlet (kick-drift-kick) with rotation.
struct velocity_verlet {
  /// Nominal global order of accuracy.
  static constexpr int order = 2;
  /// Advances the system by one time step.
  template <class System>
  void step(System& sys) const {
    const auto dt = sys.time_step();
    sys.begin_step();
    // One pass for the first half kick and the drift where the system offers it (the same
    // result as kick then drift).
    if constexpr (requires { sys.kick_drift(dt / 2, dt); }) {
      sys.kick_drift(dt / 2, dt);
    } else {
      sys.kick(dt / 2);
      sys.drift(dt);
    }
    // The forces and the second half kick in one pass where the system offers it (the same
    // result).
    if constexpr (requires { sys.evaluate_forces_and_kick(dt / 2); }) {
      sys.evaluate_forces_and_kick(dt / 2);
    } else {
      sys.evaluate_forces();
      sys.kick(dt / 2);
    }
    sys.end_step();
  }
};

}  // namespace lithodem::integrate

#endif
