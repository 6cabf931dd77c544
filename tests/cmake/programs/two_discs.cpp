// Consumer program of the CMake package tests: two equal discs collide head-on with a linear
// spring-dashpot contact and the result is checked against the analytic solution of the
// damped linear oscillator (e.g. Schwager & Poeschel, Phys. Rev. E 57 (1998) 650):
//   omega_0 = sqrt(k_n / m_eff),  contact time t_c = pi / (omega_0 sqrt(1 - zeta^2)),
//   coefficient of restitution e = exp(-pi zeta / sqrt(1 - zeta^2)),
// valid when the dashpot may pull (dashpot_tension) so that the contact ends when the overlap
// vanishes. Exit code 0 when momentum, restitution and contact time agree.
// Built twice by the find_package test: against the installed single header, and against the
// installed headers it needs (not the umbrella, which costs several times the compile time).
#ifdef LITHODEM_CONSUMER_SINGLE_HEADER
#include <lithodem_single/lithodem.hpp>
#else
#include <lithodem/contact/linear.hpp>
#include <lithodem/core/simulation.hpp>
#include <lithodem/detect/brute_force.hpp>
#include <lithodem/integrate/damping.hpp>
#include <lithodem/integrate/velocity_verlet.hpp>
#include <lithodem/version.hpp>
#endif

#include <cmath>
#include <cstdio>
#include <numbers>

namespace ld = lithodem;

int main() {
  using scene =
      ld::simulation<ld::dim2, ld::detect::brute_force, ld::contact::linear,
                     ld::integrate::velocity_verlet, ld::damping::none, ld::boundary::no_walls>;
  ld::contact::linear_params p;
  p.kn = 1.0e6;  // N/m (per metre of thickness)
  p.ks = 5.0e5;
  p.friction = 0.5;
  p.normal_damping = 0.1;
  p.dashpot_tension = true;
  scene sim(p);

  const double r = 1.0e-3, rho = 2700.0, v0 = 0.1;
  sim.add_particle({-1.05 * r, 0.0}, r, rho, {v0, 0.0});
  sim.add_particle({1.05 * r, 0.0}, r, rho, {-v0, 0.0});

  const double m = sim.particles().masses()[0];
  const double m_eff = 0.5 * m;
  const double zeta = p.normal_damping;
  const double w0 = std::sqrt(p.kn / m_eff);
  const double t_c = std::numbers::pi / (w0 * std::sqrt(1.0 - zeta * zeta));
  const double e_exact = std::exp(-std::numbers::pi * zeta / std::sqrt(1.0 - zeta * zeta));

  const double dt = t_c / 400.0;
  sim.set_time_step(dt);
  const double p0 = m * (v0 - v0);
  bool touched = false;
  std::uint64_t steps_in_contact = 0;
  for (int k = 0; k < 20000; ++k) {
    sim.step();
    if (sim.touching_contacts() > 0) {
      touched = true;
      ++steps_in_contact;
    } else if (touched) {
      break;
    }
  }
  const auto& v = sim.particles().velocities();
  const double e = (v[1][0] - v[0][0]) / (2.0 * v0);
  const double t_contact = static_cast<double>(steps_in_contact) * dt;
  const double momentum = m * (v[0][0] + v[1][0]) - p0;

  std::printf("lithodem %s: restitution %.6f (analytic %.6f), contact time %.6e s (analytic "
              "%.6e s), momentum error %.3e kg m/s\n",
              ld::version_string, e, e_exact, t_contact, t_c, momentum);
  bool ok = touched;
  ok = ok && std::abs(e - e_exact) <= 0.005 * e_exact;      // 0.5 %
  ok = ok && std::abs(t_contact - t_c) <= 2.0 * dt;         // within the step resolution
  ok = ok && std::abs(momentum) <= 1e-12 * m * v0;          // exact to round-off
  ok = ok && std::abs(v[0][1]) + std::abs(v[1][1]) == 0.0;  // head-on: no lateral motion
  std::puts(ok ? "two_discs: OK" : "two_discs: FAILED");
  return ok ? 0 : 1;
}
