/// \file energy_ledger.hpp
/// \brief The energy balance of a scene.
///
/// balance = kinetic + elastic + dissipated - input work. For an exact integrator it stays at
/// its initial value; the difference is the residual, the integration error of the energy.
#ifndef LITHODEM_CORE_ENERGY_LEDGER_HPP
#define LITHODEM_CORE_ENERGY_LEDGER_HPP

#include <algorithm>
#include <cmath>

namespace lithodem {

/// Energies and works (J; per unit thickness in 2D).
struct energy_ledger {
  double kinetic_translation = 0;   ///< sum of m v^2/2 (inertial masses)
  double kinetic_rotation = 0;      ///< sum of I omega^2/2 (inertial)
  double elastic_contact = 0;       ///< energy stored in contact springs
  double elastic_bond = 0;          ///< energy stored in intact bonds
  double friction_dissipation = 0;  ///< dissipated by sliding and rolling slip (accumulated)
  double dashpot_dissipation = 0;   ///< dissipated by contact dashpots (accumulated)
  double damping_dissipation = 0;   ///< dissipated by local damping (accumulated)
  double breakage_release = 0;      ///< bond strain energy released at breakage (accumulated)
  double wall_work = 0;             ///< work done by moving walls on the particles (accumulated)
  double body_force_work = 0;       ///< work done by gravity and external loads (accumulated)
  double fixity_work = 0;           ///< work done by prescribed-velocity constraints (accumulated)
  double reference = 0;             ///< balance() when tracking started

  /// Kinetic plus elastic energy.
  double mechanical() const noexcept {
    return kinetic_translation + kinetic_rotation + elastic_contact + elastic_bond;
  }
  /// Everything dissipated so far.
  double dissipated() const noexcept {
    return friction_dissipation + dashpot_dissipation + damping_dissipation + breakage_release;
  }
  /// Work put in by walls, gravity and constraints.
  double input() const noexcept { return wall_work + body_force_work + fixity_work; }
  /// mechanical + dissipated - input: constant for an exact integration.
  double balance() const noexcept { return mechanical() + dissipated() - input(); }
  /// balance() minus its value when tracking started.
  double residual() const noexcept { return balance() - reference; }
  /// residual relative to the largest energy term seen (0 if all are zero).
  double relative_residual() const noexcept {
    const double scale =
        std::max({std::abs(reference), mechanical(), dissipated(), std::abs(input())});
    return scale > 0 ? residual() / scale : 0.0;
  }
};

}  // namespace lithodem

#endif
