// Energy conservation of undamped elastic contacts under velocity Verlet, and closure of the
// energy ledger with every dissipation and work term active.
//
// What "drift" means here. Velocity Verlet is symplectic for forces derived from a potential:
// while contacts persist the energy oscillates with a bounded amplitude O((omega dt)^2) and
// shows no trend. The linear contact force has a kink at onset and release (the force is
// k max(overlap, 0)): each contact event leaves an error of order (omega dt)^2 in the energy
// (measured on a head-on impact: 0.13-0.24 (omega dt)^2, sign depending on the phase of the
// onset within the step). Hence two honest measurements:
//   - collisions: the kinetic energy at instants when no contact is active (then it is the
//     whole energy), compared with the initial one;
//   - persistent contacts: the trend (least-squares slope, and the difference of window
//     averages) of the total energy, not its oscillation.
#include <doctest/doctest.h>

#include <lithodem/boundary/wall.hpp>
#include <lithodem/contact/linear.hpp>
#include <lithodem/core/simulation.hpp>
#include <lithodem/detect/brute_force.hpp>
#include <lithodem/integrate/damping.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

using namespace lithodem;
using vec = dim2::vec;
using wall2 = boundary::wall<dim2>;

namespace {

constexpr double radius = 0.01;   // m
constexpr double density = 2650;  // kg/m^3
constexpr std::uint64_t steps = 100000;

// Number of touching particle-particle and particle-wall contacts.
template <class Scene>
std::size_t touching(const Scene& sim) {
  std::size_t n = sim.touching_contacts();
  for (const auto& w : sim.walls()) n += w.contacts;
  return n;
}

// Least-squares trend of a series over its whole length: slope x length (same unit as y).
double trend(const std::vector<double>& y) {
  const double n = static_cast<double>(y.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t k = 0; k < y.size(); ++k) {
    const double x = static_cast<double>(k) / n;
    sx += x;
    sy += y[k];
    sxx += x * x;
    sxy += x * y[k];
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

// Mean of the last tenth minus mean of the first tenth.
double window_drift(const std::vector<double>& y) {
  const std::size_t w = y.size() / 10;
  double a = 0, b = 0;
  for (std::size_t k = 0; k < w; ++k) {
    a += y[k];
    b += y[y.size() - 1 - k];
  }
  return (b - a) / static_cast<double>(w);
}

struct lattice_result {
  double trend;        // least-squares trend of E/E0 over the run
  double window;       // window-average drift of E/E0
  double oscillation;  // max |E/E0 - 1|
  double vibration;    // kinetic + elastic energy above the prestressed rest state, / E0
  std::size_t min_contacts, max_contacts;
  double friction;  // friction dissipation booked (J)
};

// A 4 x 4 square lattice of discs pre-compressed between four fixed walls: every contact
// (pair and wall) has the overlap d0 = 1 % of the radius, so the lattice is in equilibrium;
// random velocities (and spins) of amplitude v_amp make it vibrate with displacements of
// ~v_amp/omega_0, well below d0, so that no contact ever opens or closes.
lattice_result vibrate_lattice(double ks, double v_amp, double safety) {
  using scene = simulation<dim2, detect::brute_force, contact::linear>;
  contact::linear_params p;
  p.kn = 1.0e6;
  p.ks = ks;
  p.friction = 0.5;  // the vibration needs |F_s| ~ 1 N against mu F_n = 50 N: no slip
  scene sim(p);
  const int n = 4;
  const double d0 = 0.01 * radius;
  const double pitch = 2 * radius - d0;
  const double side = (n - 1) * pitch + 2 * (radius - d0);
  sim.add_wall(wall2::plane(vec(0, 0), vec(1, 0)));
  sim.add_wall(wall2::plane(vec(side, 0), vec(-1, 0)));
  sim.add_wall(wall2::plane(vec(0, 0), vec(0, 1)));
  sim.add_wall(wall2::plane(vec(0, side), vec(0, -1)));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const vec x(radius - d0 + i * pitch, radius - d0 + j * pitch);
      // One draw per statement (omega, vy, vx), the same on any compiler.
      const double uw = u(rng);
      const double uy = u(rng);
      const double ux = u(rng);
      sim.add_particle(x, radius, density, vec(v_amp * ux, v_amp * uy), v_amp / radius * uw);
    }
  }
  sim.set_time_step_from_critical(safety);
  sim.enable_energy_ledger();
  const double e_rest = 40 * 0.5 * p.kn * d0 * d0;  // 24 pair + 16 wall contacts at d0
  const double e0 = sim.energy().mechanical();
  std::vector<double> e;
  e.reserve(steps);
  lattice_result r{};
  r.min_contacts = 1000;
  for (std::uint64_t k = 0; k < steps; ++k) {
    sim.step();
    e.push_back(sim.energy().mechanical() / e0 - 1);
    r.oscillation = std::max(r.oscillation, std::abs(e.back()));
    r.min_contacts = std::min(r.min_contacts, touching(sim));
    r.max_contacts = std::max(r.max_contacts, touching(sim));
  }
  r.trend = trend(e);
  r.window = window_drift(e);
  r.vibration = (e0 - e_rest) / e0;
  r.friction = sim.energy().friction_dissipation;
  return r;
}

}  // namespace

TEST_CASE("elastic discs bouncing in a box: the energy between contacts is conserved") {
  // Four frictionless, undamped discs in a box of four fixed walls, 5 % of a radius apart,
  // so that a run of 1e5 steps holds a few tens of pair and wall contacts. The time step is
  // omega_max dt = 5e-4 with omega_max^2 = 2 k_n / m_min (the stiffest contact, two of the
  // smallest discs). With ~0.2 (omega dt)^2 = 5e-8 per contact event and random signs, some
  // 20-40 events give ~3e-7 at most: the 1e-6 bound holds with margin, while a law that is
  // not conservative (an asymmetric force, a leaking history) or a time step 10 x larger
  // (errors x 100) fails it.
  using scene = simulation<dim2, detect::brute_force, contact::linear>;
  contact::linear_params p;
  p.kn = 1.0e6;
  p.ks = 0;
  p.friction = 0;
  scene sim(p);
  const double gap = 0.05 * radius;
  const double side = 4 * radius + 3 * gap;
  sim.add_wall(wall2::plane(vec(0, 0), vec(1, 0)));
  sim.add_wall(wall2::plane(vec(side, 0), vec(-1, 0)));
  sim.add_wall(wall2::plane(vec(0, 0), vec(0, 1)));
  sim.add_wall(wall2::plane(vec(0, side), vec(0, -1)));
  const double c1 = gap + radius, c2 = 2 * gap + 3 * radius;
  sim.add_particle(vec(c1, c1), radius, density, vec(0.3, 0.11));
  sim.add_particle(vec(c2, c1 + 0.3 * gap), radius, density, vec(-0.25, 0.05));
  sim.add_particle(vec(c1 - 0.2 * gap, c2), radius, density, vec(0.07, -0.31));
  sim.add_particle(vec(c2 + 0.1 * gap, c2 - 0.2 * gap), 0.9 * radius, density, vec(-0.17, 0.23));
  const double m_min = sim.particles().masses()[3];
  sim.set_time_step(5.0e-4 / std::sqrt(2 * p.kn / m_min));
  REQUIRE(touching(sim) == 0);
  const double e0 = sim.energy().mechanical();
  std::size_t events = 0, free_windows = 0, before = 0;
  double worst = 0, last = 0;
  for (std::uint64_t k = 0; k < steps; ++k) {
    sim.step();
    const std::size_t now = touching(sim);
    if (now > before) events += now - before;
    if (now == 0) {
      if (before > 0) ++free_windows;
      last = sim.energy().mechanical() / e0 - 1;
      worst = std::max(worst, std::abs(last));
    }
    before = now;
  }
  CAPTURE(events);
  CAPTURE(free_windows);
  CAPTURE(last);
  CHECK(events >= 15);       // the run is not a free flight
  CHECK(free_windows >= 3);  // and the energy was checked between several collisions
  CHECK(worst < 1e-6);
}

TEST_CASE("vibrating pre-compressed lattice, normal springs only: no energy drift") {
  // A potential force: velocity Verlet is symplectic and the energy has no trend at all at a
  // practical time step (0.2 x the critical-step estimate, omega_0 dt ~ 0.14): the
  // oscillation is ~1e-4 of E0, the trend ~1e-9. The vibration carries ~2 % of E0 (the rest
  // is the prestress), amplitudes ~0.3 d0.
  const lattice_result r = vibrate_lattice(0.0, 0.03, 0.2);
  CAPTURE(r.trend);
  CAPTURE(r.window);
  CAPTURE(r.oscillation);
  CAPTURE(r.vibration);
  REQUIRE(r.min_contacts == 40);  // no contact switching
  REQUIRE(r.max_contacts == 40);
  CHECK(r.vibration > 0.01);
  CHECK(r.oscillation < 1e-3);  // bounded, O((omega dt)^2) of the vibration
  CHECK(std::abs(r.trend) < 1e-6);
  CHECK(std::abs(r.window) < 1e-6);
}

TEST_CASE("vibrating lattice with tangential springs and free rotation: drift below 1e-6") {
  // The incremental tangential spring makes the force history-dependent: the continuous model
  // conserves energy exactly (dE/dt = F.v_rel + d(F_s^2/2k_s)/dt = 0), but it is not derived
  // from a potential, so Verlet's symplecticity no longer bounds the error and a slow trend
  // appears. Measured over 1e5 steps on this lattice, it grows as (amplitude)^4 and about as
  // dt^3 per unit time: 5e-6 of E0 at safety 0.1 with v_amp = 0.03, 1e-6 at 0.1 with 0.02,
  // ~5e-8 at 0.05 with 0.02, the case tested (vibration ~1 % of E0, omega_0 dt ~ 0.05).
  const lattice_result r = vibrate_lattice(5.0e5, 0.02, 0.05);
  CAPTURE(r.trend);
  CAPTURE(r.window);
  CAPTURE(r.oscillation);
  CAPTURE(r.vibration);
  REQUIRE(r.min_contacts == 40);
  REQUIRE(r.max_contacts == 40);
  CHECK(r.friction < 1e-12 * 0.2);  // no slip: the tangential springs stay elastic
  CHECK(r.vibration > 0.005);
  CHECK(std::abs(r.trend) < 1e-6);
  CHECK(std::abs(r.window) < 1e-6);
}

TEST_CASE("energy ledger closes with friction, dashpots, rolling, local damping, gravity and a "
          "moving wall") {
  // Sixteen discs of random size (+-10 %) thrown with random velocities and spins into a box
  // whose floor rises at 5 cm/s: every term of the ledger is active. The balance
  // kinetic + elastic + dissipated - input must stay at its initial value.
  //
  // The dashpot and local-damping powers are evaluated, like the forces, with the half-step
  // velocity: a first-order bookkeeping error of relative size ~ zeta omega dt on what they
  // dissipate (for one impact it is exactly zeta omega_0 dt, test_normal_impact.cpp). The
  // residual therefore halves with dt; at safety 0.005 it is ~6e-4 of the largest term.
  using scene = simulation<dim2, detect::brute_force, contact::linear_rolling,
                           integrate::velocity_verlet, damping::local>;
  auto run = [](double safety) {
    contact::linear_rolling_params p;
    p.kn = 1.0e6;
    p.ks = 5.0e5;
    p.friction = 0.5;
    p.normal_damping = 0.1;
    p.tangential_damping = 0.1;
    p.rolling_coefficient = 0.3;
    damping::local d;
    d.alpha = 0.05;
    scene sim(p, d);
    const double side = 0.1;
    sim.add_wall(wall2::plane(vec(0, 0), vec(1, 0)));
    sim.add_wall(wall2::plane(vec(side, 0), vec(-1, 0)));
    sim.add_wall(wall2::plane(vec(0, 0), vec(0, 1), vec(0, 0.05)));
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-1, 1);
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j < 4; ++j) {
        const vec x(0.0125 + i * 0.025 + 0.001 * u(rng), 0.012 + j * 0.025);
        const double ri = radius * (1 + 0.1 * u(rng));
        // One draw per statement (omega, vy, vx), the same on any compiler.
        const double uw = u(rng);
        const double uy = u(rng);
        const double ux = u(rng);
        sim.add_particle(x, ri, density, vec(0.2 * ux, 0.2 * uy), 10 * uw);
      }
    }
    sim.set_gravity(vec(0, -9.81));
    const double dt = sim.set_time_step_from_critical(safety);
    sim.enable_energy_ledger();
    const auto n = static_cast<std::uint64_t>(0.3 / dt);
    double worst = 0;
    for (std::uint64_t k = 0; k < n; ++k) {
      sim.step();
      if (k % 64 == 0) worst = std::max(worst, std::abs(sim.energy().relative_residual()));
    }
    const auto e = sim.energy();
    worst = std::max(worst, std::abs(e.relative_residual()));
    return std::pair{worst, e};
  };
  const auto [coarse_residual, e] = run(0.005);
  const auto [fine_residual, e_fine] = run(0.0025);
  // Copies, because CAPTURE's lambda cannot capture a structured binding with Clang 14.
  const double coarse = coarse_residual;
  const double fine = fine_residual;
  CAPTURE(coarse);
  CAPTURE(fine);
  CHECK(e.friction_dissipation > 0.01 * e.wall_work);
  CHECK(e.dashpot_dissipation > 0.01 * e.wall_work);
  CHECK(e.damping_dissipation > 0.01 * e.wall_work);
  CHECK(e.wall_work > 0);        // the floor pushes the discs up
  CHECK(e.body_force_work < 0);  // against gravity
  CHECK(coarse < 1e-3);
  CHECK(fine < 0.7 * coarse);  // first order: halves with dt
  CHECK(e_fine.friction_dissipation > 0);
}

TEST_CASE("the ledger books the energy left in the tangential spring of an opening contact") {
  // A spinning disc hits another disc (and a wall) head-on, mu = 10: the contact sticks and
  // loads the tangential spring; it is still loaded at the last step with overlap > 0 (up to
  // (mu k_n v_n dt)^2 / (2 k_s)), and the history reset at opening discards it. The energy is
  // dissipated (in continuous time the vanishing Coulomb limit slides it off) and must be
  // booked as friction: without that the residual is 2-3 % of E0 at omega dt = 0.01; with it,
  // what remains is the O((omega dt)^2) impact error, ~5e-4.
  using scene = simulation<dim2, detect::brute_force, contact::linear>;
  contact::linear_params p;
  p.kn = 1.0e6;
  p.ks = 5.0e5;
  p.friction = 10;
  for (const bool wall : {false, true}) {
    CAPTURE(wall);
    scene sim(p);
    if (wall) {
      sim.add_wall(wall2::plane(vec(0, 0), vec(0, 1)));
      sim.add_particle(vec(0, radius + 1e-4), radius, density, vec(0, -0.2), 10.0);
    } else {
      sim.add_particle(vec(0, 0), radius, density, vec(0.1, 0), 10.0);
      sim.add_particle(vec(2 * radius + 1e-4, 0), radius, density, vec(-0.1, 0), 0.0);
    }
    const double m = sim.particles().masses()[0];
    sim.set_time_step(0.01 / std::sqrt(p.kn / m));
    sim.enable_energy_ledger();
    const double e0 = sim.energy().mechanical();
    bool was = false, done = false;
    for (int k = 0; k < 100000 && !done; ++k) {
      sim.step();
      const bool on = touching(sim) > 0;
      done = was && !on;
      was = on;
    }
    REQUIRE(done);
    const auto e = sim.energy();
    const double lost = e0 - e.mechanical();
    CAPTURE(lost / e0);
    CAPTURE(e.relative_residual());
    CHECK(lost > 0.01 * e0);                     // the impact did lose energy
    CHECK(e.friction_dissipation > 0.9 * lost);  // booked as friction
    CHECK(std::abs(e.relative_residual()) < 2e-3);
  }
}
