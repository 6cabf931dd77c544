// Pre-compressed square lattices of discs between walls, vibrating about their prestressed
// equilibrium: the linear test scenes of the extreme-case tests (test_extremes_*.cpp).
//
// Discs of radius r on a grid of pitch 2r - delta_0, pushed together by fixed walls so that
// every pair and wall contact overlaps by delta_0: the lattice is in equilibrium, and random
// velocities (and spins) of amplitude 0.1 delta_0 omega_0 (omega_0 = sqrt(k_n / m)) make it
// vibrate without opening or slipping a contact (with a large friction coefficient). It is
// then a linear system, whose exact highest mode linearised_modes.hpp computes.
//
// For a linear system velocity Verlet conserves the modified energy
// E_h = E - (dt^2/8) (K u)^T M^-1 (K u) exactly, and E_h <= E <= E_h / (1 - f^2) with
// f = dt omega_max / 2 < 1. The vibration energy (mechanical energy minus the prestress) thus
// stays within a factor 1 +- f^2 / (1 - f^2) of its initial value (verlet_bound()).
#ifndef LITHODEM_TESTS_PRESTRESSED_LATTICE_HPP
#define LITHODEM_TESTS_PRESTRESSED_LATTICE_HPP

#include <lithodem/boundary/wall.hpp>
#include <lithodem/core/error.hpp>
#include <lithodem/core/simulation.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <random>

namespace lithodem::testing {

/// Geometry and loading of a lattice.
struct lattice_spec {
  double radius = 0.01;     ///< disc radius (m)
  double density = 2650;    ///< kg/m^3
  double kn = 1.0e6;        ///< normal stiffness of the law (N/m), for the prestress energy
  double overlap = 1.0e-4;  ///< delta_0, every contact's overlap (m)
  int nx = 3, ny = 3;       ///< discs along x and y
  bool walls_y = true;      ///< walls below and above too (else only left and right)
  bool rotation = true;     ///< rotation free (else fixed)
  std::uint32_t seed = 5;   ///< random velocities
  double amplitude = 0.1;   ///< velocity amplitude / (delta_0 omega_0)
};

/// Adds the walls and discs of `spec` to a 2D scene; returns the number of contacts.
template <class Scene>
int build_lattice(Scene& s, const lattice_spec& spec) {
  using vec = dim2::vec;
  using wall2 = boundary::wall<dim2>;
  const double r = spec.radius, d0 = spec.overlap, pitch = 2 * r - d0;
  const double lx = (spec.nx - 1) * pitch + 2 * (r - d0);
  const double ly = (spec.ny - 1) * pitch + 2 * (r - d0);
  s.add_wall(wall2::plane(vec(0, 0), vec(1, 0)));
  s.add_wall(wall2::plane(vec(lx, 0), vec(-1, 0)));
  if (spec.walls_y) {
    s.add_wall(wall2::plane(vec(0, 0), vec(0, 1)));
    s.add_wall(wall2::plane(vec(0, ly), vec(0, -1)));
  }
  std::mt19937 gen(spec.seed);
  std::uniform_real_distribution<double> u(-1, 1);
  const double m = particle_store<dim2>::mass_of(r, spec.density);
  const double v = spec.amplitude * d0 * std::sqrt(spec.kn / m);
  const double y0 = spec.walls_y ? r - d0 : 0.0;
  for (int i = 0; i < spec.nx; ++i) {
    for (int j = 0; j < spec.ny; ++j) {
      // One draw per statement (omega, vy, vx), the same on any compiler.
      const double w = spec.rotation ? v / r * u(gen) : 0.0;
      const double uy = u(gen);
      const double ux = u(gen);
      s.add_particle(vec(r - d0 + i * pitch, y0 + j * pitch), r, spec.density, vec(v * ux, v * uy),
                     w);
      if (!spec.rotation) s.particles().fixities().back() = fix_rotation;
    }
  }
  const int pairs = (spec.nx - 1) * spec.ny + spec.nx * (spec.ny - 1);
  return pairs + 2 * spec.ny + (spec.walls_y ? 2 * spec.nx : 0);
}

/// Verlet's bound on the relative change of the vibration energy at f = dt omega_max / 2.
inline double verlet_bound(double f) { return f * f / (1 - f * f); }

/// What a vibration run measured.
struct vibration_run {
  std::optional<instability_error> error;  ///< the guard's error, if it stopped the run
  double worst_vibration = 0;              ///< max |E_vib(t) / E_vib(0) - 1|
  double worst_residual = 0;               ///< max |ledger relative residual|
  double friction = 0;                     ///< friction dissipation / E_vib(0)
  std::uint64_t steps = 0;                 ///< steps taken
  bool finite = true;                      ///< every position finite at the end
};

/// Runs `steps` steps of dt (allowed above the estimate) with the ledger on, recording the
/// vibration energy every step. `contacts` is what build_lattice() returned.
template <class Scene>
vibration_run run_vibration(Scene& s, const lattice_spec& spec, int contacts, double dt,
                            std::uint64_t steps) {
  vibration_run r;
  s.set_time_step(dt, time_step_check::allow_above_critical);
  s.enable_energy_ledger();
  const double rest = contacts * 0.5 * spec.kn * spec.overlap * spec.overlap;
  const double vib0 = s.energy().mechanical() - rest;
  try {
    for (std::uint64_t k = 0; k < steps; ++k) {
      s.step();
      const auto e = s.energy();
      r.worst_vibration = std::max(r.worst_vibration, std::abs((e.mechanical() - rest) / vib0 - 1));
      r.worst_residual = std::max(r.worst_residual, std::abs(e.relative_residual()));
    }
  } catch (const instability_error& e) {
    r.error = e;
  }
  r.steps = s.step_count();
  r.friction = s.energy().friction_dissipation / vib0;
  for (const auto& x : s.particles().positions()) r.finite = r.finite && x.allFinite();
  return r;
}

}  // namespace lithodem::testing

#endif
