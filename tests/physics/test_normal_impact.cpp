// Normal impact of two discs, of a disc on a wall and of two spheres with the linear
// spring-dashpot (contact::linear): coefficient of restitution and contact duration against
// the analytic solution of the damped oscillator, in both dashpot modes.
//
// Relative normal motion during contact: m_eff x'' + c x' + k x = 0, x the overlap, x(0) = 0,
// x'(0) = v0, with omega_0^2 = k / m_eff, c = 2 zeta sqrt(m_eff k), omega_d = omega_0 sqrt(1 -
// zeta^2), gamma = zeta omega_0. Solution x = (v0/omega_d) exp(-gamma t) sin(omega_d t).
//
// (a) dashpot_tension = true: the contact lasts until the overlap returns to zero,
//     t_c = pi / omega_d,  e = exp(-gamma t_c) = exp(-pi zeta / sqrt(1 - zeta^2)).
// (b) no-tension clamp (default): the contact ends when the repulsive force k x + c x' first
//     vanishes, before the overlap does (Schwager & Poeschel 2007, "Coefficient of restitution
//     and linear-dashpot model revisited", Granular Matter 9:465-469). From
//     k x + c x' = 0: tan(omega_d t) = -2 gamma omega_d / (omega_d^2 - gamma^2), i.e.
//     omega_d t_c = pi - 2 atan(gamma / omega_d) (one expression for both of their branches
//     zeta < 1/sqrt(2) and zeta > 1/sqrt(2)), and substituting into x'(t_c) gives
//     e = -x'(t_c)/v0 = exp(-gamma t_c) exactly (the cos/sin terms combine to 1).
//
// Time step. Velocity Verlet hands the dashpot the half-step velocity v(t - dt/2), and the
// dashpot force jumps from 0 to c v0 at the onset, inside a step: both are first-order
// errors of relative size ~ zeta omega_0 dt in the impulse, i.e. ~ zeta omega_0 dt / e in e
// (measured for zeta = 0.3: 0.2-0.4 % at omega_0 dt = 0.01, 1.4-2 % at 0.1, 5-8 % at 0.3,
// proportional to dt). This is the integrator, not the law. omega_0 dt = 2e-4 keeps that
// bound below 1e-3 for every case here (the largest, zeta = 0.5 in tension mode with
// e = 0.163, is 6e-4), so the 0.5 % tolerance tests the law with a margin of >= 5.
// Measured: |e error| <= 6e-5, |t_c error| <= 8e-5 over all cases.
#include <doctest/doctest.h>

#include <lithodem/boundary/wall.hpp>
#include <lithodem/contact/linear.hpp>
#include <lithodem/core/simulation.hpp>
#include <lithodem/detect/brute_force.hpp>

#include <cmath>
#include <numbers>

using namespace lithodem;

namespace {

constexpr double pi = std::numbers::pi;
constexpr double radius = 0.01;     // m
constexpr double density = 2650;    // kg/m^3
constexpr double kn = 1.0e7;        // N/m
constexpr double v0 = 0.5;          // approach speed (m/s); peak overlap ~1 % of the radius
constexpr double w0_dt = 2.0e-4;    // omega_0 dt, see the file comment
constexpr double tolerance = 5e-3;  // the 0.5 %

struct analytic {
  double tc;  // contact duration (s)
  double e;   // coefficient of restitution (-)
};

// The damped linear oscillator, see the file comment.
analytic spring_dashpot(double zeta, double m_eff, bool tension) {
  const double w0 = std::sqrt(kn / m_eff);
  const double s = std::sqrt(1 - zeta * zeta);
  const double wd = w0 * s;
  const double tc = tension ? pi / wd : (pi - 2 * std::atan(zeta / s)) / wd;
  return {tc, std::exp(-zeta * w0 * tc)};
}

struct measured {
  double tc;       // contact duration (s)
  double e;        // coefficient of restitution (-)
  double ledger;   // dashpot dissipation booked by the ledger (J)
  double lost_ke;  // kinetic energy lost in the impact (J)
};

// Runs one impact. Pair: two identical particles approach each other along x, each at v0/2.
// Wall: one particle falls onto the wall y = 0 (3D: z = 0) at v0. The particles start a gap
// of 0.37 v0 dt apart, so that the contact begins inside a step (not on a step boundary), at
// the known time t_on = gap / v0. The contact ends inside the first step after which the
// contact force is zero: t_off is taken at that step's midpoint (error <= dt/2). Free flight
// keeps the velocity, so e is read once the particles have separated.
template <class Space>
measured run_impact(double zeta, bool tension, bool wall, double& m_eff) {
  using scene = simulation<Space, detect::brute_force, contact::linear>;
  using vec = typename Space::vec;
  contact::linear_params p;
  p.kn = kn;
  p.ks = 0;  // head-on: no tangential motion
  p.friction = 0;
  p.normal_damping = zeta;
  p.dashpot_tension = tension;
  scene sim(p);
  const vec axis = wall ? vec(vec::Unit(Space::dim - 1)) : vec(vec::UnitX());
  const double m = particle_store<Space>::mass_of(radius, density);
  m_eff = wall ? m : m / 2;
  const double dt = w0_dt / std::sqrt(kn / m_eff);
  const double gap = 0.37 * v0 * dt;
  if (wall) {
    sim.add_wall(boundary::wall<Space>::plane(vec::Zero(), axis));
    sim.add_particle(vec((radius + gap) * axis), radius, density, vec(-v0 * axis));
  } else {
    sim.add_particle(vec::Zero(), radius, density, vec(0.5 * v0 * axis));
    sim.add_particle(vec((2 * radius + gap) * axis), radius, density, vec(-0.5 * v0 * axis));
  }
  sim.set_time_step(dt);
  sim.enable_energy_ledger();
  const double ke0 = sim.energy().kinetic_translation;
  const auto& f = sim.particles().forces();
  const double t_on = gap / v0;
  double t_off = -1;
  bool touched = false;
  const auto max_steps = static_cast<std::uint64_t>(4 * pi / w0_dt);
  for (std::uint64_t k = 0; k < max_steps; ++k) {
    sim.step();
    const bool on = f[0].norm() > 0;
    if (on) touched = true;
    if (touched && !on) {
      t_off = sim.time() - 0.5 * dt;
      break;
    }
  }
  REQUIRE(t_off > 0);
  // With the clamp the overlap outlives the force: the spring energy k x^2/2 left at t_off
  // can never return (the force is zero) and the ledger books it as dashpot work while the
  // overlap closes. Step on until it has.
  auto open = [&] { return wall ? sim.walls()[0].contacts == 0 : sim.touching_contacts() == 0; };
  for (std::uint64_t k = 0; k < max_steps && !open(); ++k) sim.step();
  REQUIRE(open());
  const auto& v = sim.particles().velocities();
  const double v_out = wall ? v[0].dot(axis) : (v[1] - v[0]).dot(axis);
  const auto e = sim.energy();
  return {t_off - t_on, v_out / v0, e.dashpot_dissipation, ke0 - e.kinetic_translation};
}

template <class Space>
void check_impacts(bool wall) {
  const double zetas_tension[] = {0.0, 0.05, 0.2, 0.5};
  const double zetas_clamp[] = {0.05, 0.2, 0.5, 0.8};  // 0.8 > 1/sqrt(2): the other branch
  for (const bool tension : {true, false}) {
    for (const double zeta : tension ? zetas_tension : zetas_clamp) {
      CAPTURE(Space::dim);
      CAPTURE(wall);
      CAPTURE(tension);
      CAPTURE(zeta);
      double m_eff = 0;
      const measured got = run_impact<Space>(zeta, tension, wall, m_eff);
      const analytic want = spring_dashpot(zeta, m_eff, tension);
      CAPTURE(got.e);
      CAPTURE(want.e);
      CAPTURE(got.tc);
      CAPTURE(want.tc);
      CHECK(std::abs(got.e / want.e - 1) < tolerance);
      CHECK(std::abs(got.tc / want.tc - 1) < tolerance);
      // The ledger books what the impact lost. Its dashpot work uses the same half-step
      // velocity as the force, a first-order bookkeeping error ~ zeta omega_0 dt = 1e-4.
      if (zeta > 0) {
        CAPTURE(got.ledger);
        CAPTURE(got.lost_ke);
        CHECK(std::abs(got.ledger / got.lost_ke - 1) < 1e-3);
      } else {
        CHECK(std::abs(got.lost_ke) < 1e-6 * 0.5 * m_eff * v0 * v0);
      }
    }
  }
}

}  // namespace

TEST_CASE("two-disc normal impact: restitution and duration of the linear spring-dashpot") {
  check_impacts<dim2>(false);
}

TEST_CASE("disc on a wall: restitution and duration with m_eff = m") { check_impacts<dim2>(true); }

TEST_CASE("two-sphere and sphere-wall normal impact (3D)") {
  check_impacts<dim3>(false);
  check_impacts<dim3>(true);
}

TEST_CASE("the clamp makes the restitution larger and the contact shorter than the tension mode") {
  // Schwager & Poeschel's point: without the attractive dashpot force the discs part earlier
  // and lose less energy. Independent of the formulas above.
  for (const double zeta : {0.1, 0.4}) {
    double m_eff = 0;
    const measured clamp = run_impact<dim2>(zeta, false, false, m_eff);
    const measured tension = run_impact<dim2>(zeta, true, false, m_eff);
    CAPTURE(zeta);
    CHECK(clamp.e > tension.e * 1.01);
    CHECK(clamp.tc < tension.tc * 0.99);
  }
}
