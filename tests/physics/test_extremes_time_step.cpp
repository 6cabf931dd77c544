// Stability at the extremes: the time step, from 0.1 x the critical-step estimate to just
// above the true critical step, in three scenes whose highest mode is of a different kind:
//   A. translation only: a chain of five discs pre-compressed between two walls, rotation
//      fixed (normal springs along the chain, tangential springs across it);
//   B. rotation and tangential springs: a 3 x 3 square lattice pre-compressed in a box of four
//      walls, rotation free, k_s = k_n / 2, no slip (mu = 10);
//   C. rolling springs: scene B with linear_rolling and beta = 6, where the rolling mode
//      governs (the estimate falls by 1.8 x from beta = 0, and the highest exact mode is
//      mostly rotational).
// Every contact overlaps by delta_0 = 1 % of the radius and the particles get random
// velocities (and spins) of 0.1 delta_0 omega_0: the vibration never opens a contact nor slips
// one, so the scene is a linear system with the stiffness matrix of tests/support/
// linearised_modes.hpp, whose largest eigenvalue gives the exact Verlet limit 2 / omega_max.
//
// Below the exact limit the run must be correct: for a linear system velocity Verlet
// conserves the modified energy E_h = E - (dt^2/8) (K u)^T M^-1 (K u) exactly, and
// E_h <= E <= E_h / (1 - f^2) with f = dt omega_max / 2. The vibration energy (mechanical
// energy minus the prestress) therefore stays within a factor 1 +- f^2/(1 - f^2) of its initial
// value: a tolerance that scales with f, derived, not fitted. Above the limit the run must be
// caught by the guard (instability_error) or stay physically correct; the ledger tells which.
//
// Measured (estimate / exact critical step): A 0.966 (= sin(5 pi/12), the Gershgorin bound of a
// chain of five), B 0.714, C 0.878. So the estimate is conservative by 3.5 %, 29 % and 12 %.
// Above the exact limit, A is caught by the guard within a few hundred steps and B within a
// few thousand; C (rolling slip caps the rolling springs) is NOT caught by the guard: the
// ledger residual jumps to ~1 (energy made from nothing and burnt by rolling slip), which is
// what this file checks, so that the gap stays visible (docs/stability.md).
//
// A fourth case, a free pair released from an overlap, shows the other undetected side: above
// the limit of the mode it excites, the pair flies apart with energy made from nothing, at a
// moderate speed the guard rightly ignores; only the ledger sees it.
#include <doctest/doctest.h>

#include "linearised_modes.hpp"
#include "prestressed_lattice.hpp"

#include <lithodem/core/simulation.hpp>
#include <lithodem/detect/brute_force.hpp>

#include <cmath>
#include <numbers>
#include <string>
#include <utility>

using namespace lithodem;
using lithodem::testing::lattice_spec;
using lithodem::testing::linearised_highest_mode;
using lithodem::testing::spring_constants;
using lithodem::testing::verlet_bound;
using lithodem::testing::vibration_run;

namespace {

constexpr double kn = 1.0e6, ks = 5.0e5;

enum class scene_kind { chain, lattice, rolling_lattice };

template <class Law>
using scene_t = simulation<dim2, detect::brute_force, Law>;

struct scene_case {
  scene_kind kind;
  double beta = 6;

  lattice_spec spec() const {
    lattice_spec s;
    s.kn = kn;
    if (kind == scene_kind::chain) {
      s.nx = 5;
      s.ny = 1;
      s.walls_y = false;
      s.rotation = false;
      s.seed = 3;
    }
    return s;
  }
  // Calls fn(scene, contacts) on a fresh scene.
  template <class Fn>
  auto with_scene(Fn&& fn) const {
    if (kind == scene_kind::rolling_lattice) {
      contact::linear_rolling_params p;
      p.kn = kn;
      p.ks = ks;
      p.friction = 10;  // no slip: |F_s| ~ 0.1 N against mu F_n = 1000 N
      p.rolling_coefficient = beta;
      scene_t<contact::linear_rolling> s(p);
      const int contacts = build_lattice(s, spec());
      return fn(s, contacts);
    }
    contact::linear_params p;
    p.kn = kn;
    p.ks = ks;
    p.friction = 10;
    scene_t<contact::linear> s(p);
    const int contacts = build_lattice(s, spec());
    return fn(s, contacts);
  }
  spring_constants springs() const {
    // k_r = k_n (beta r_c)^2 / 12 per rad of Jiang angle = / 24 per rad of relative rotation.
    return {kn, ks, kind == scene_kind::rolling_lattice ? kn * beta * beta / 24 : 0.0};
  }
  double estimate() const {
    return with_scene([](auto& s, int) { return static_cast<double>(s.critical_time_step()); });
  }
  lithodem::testing::highest_mode exact() const {
    return with_scene([this](auto& s, int) { return linearised_highest_mode(s, springs()); });
  }
  vibration_run run(double dt, std::uint64_t steps) const {
    return with_scene([&](auto& s, int contacts) {
      return lithodem::testing::run_vibration(s, spec(), contacts, dt, steps);
    });
  }
};

void check_correct(const scene_case& c, double dt, double exact_dt, std::uint64_t steps) {
  const double f = dt / exact_dt;
  CAPTURE(f);
  const vibration_run r = c.run(dt, steps);
  CAPTURE(r.worst_vibration);
  CAPTURE(r.worst_residual);
  REQUIRE_FALSE(r.error.has_value());
  CHECK(r.finite);
  CHECK(r.friction < 1e-9);  // no slip: the system stayed linear
  // The rigorous linear bound, with 5 % for the O(amplitude / r) geometric nonlinearity
  // (measured: 0.2-0.4 of the bound at f <= 0.6, less above).
  CHECK(r.worst_vibration <= 1.05 * verlet_bound(f) + 1e-6);
  // The vibration does change with f (the bound is not vacuous): at least f^2 / 20 of it.
  CHECK(r.worst_vibration >= 0.05 * f * f);
  // And the ledger closes (measured: below 1e-2 up to the exact limit).
  CHECK(r.worst_residual < 1e-2);
}

// Caught by the guard within `within` steps, with a suggestion that then runs correctly.
void check_caught(const scene_case& c, double dt, double est, double exact_dt,
                  std::uint64_t within) {
  CAPTURE(dt / exact_dt);
  const vibration_run r = c.run(dt, within);
  REQUIRE(r.error.has_value());
  const auto& e = *r.error;
  const std::string what = e.what();
  CAPTURE(what);
  CHECK(what.find("step " + std::to_string(e.step())) != std::string::npos);
  CHECK(what.find("particle " + std::to_string(e.particle_id())) != std::string::npos);
  CHECK(what.find("Reduce the time step to at most") != std::string::npos);
  CHECK(e.particle_id() < 9);
  CHECK(e.suggested_time_step() > 0);
  CHECK(e.suggested_time_step() <= 0.5 * est * (1 + 1e-12));
  check_correct(c, e.suggested_time_step(), exact_dt, 2000);
}

constexpr std::uint64_t sweep_steps = 4000;

}  // namespace

TEST_CASE("time step sweep, translation only: a chain of discs, exact limit sin(5 pi/12) above the "
          "estimate") {
  const scene_case c{scene_kind::chain};
  const double est = c.estimate();
  const auto exact = c.exact();
  // Gershgorin row sum of an inner disc 4 k_n / m; the chain's top mode 4 k_n/m sin^2(5 pi/12).
  CHECK(est / exact.critical_step() ==
        doctest::Approx(std::sin(5 * std::numbers::pi / 12)).epsilon(1e-6));
  CHECK(exact.rotational_share == 0.0);
  for (const double f : {0.1, 0.3, 0.6, 0.9, 1.0, 1.02}) {
    CAPTURE(f);
    check_correct(c, f * est, exact.critical_step(), sweep_steps);
  }
  // 1.05 and 1.2 x the estimate are 1.014 and 1.159 x the exact limit. The top mode grows by
  // |lambda| = 2 f^2 - 1 + 2 f sqrt(f^2 - 1) = 1.4 and 3.0 per step until contacts open; the
  // rattling that follows gains energy until an overlap passes the guard's 0.5 r: caught at
  // steps 310 and 25.
  check_caught(c, 1.05 * est, est, exact.critical_step(), 1000);
  check_caught(c, 1.2 * est, est, exact.critical_step(), 100);
}

TEST_CASE("time step sweep, rotation and tangential springs: a lattice, estimate 0.71 of the exact "
          "limit") {
  const scene_case c{scene_kind::lattice};
  const double est = c.estimate();
  const auto exact = c.exact();
  const double ratio = est / exact.critical_step();
  CAPTURE(ratio);
  CHECK(ratio <= 1.0);  // conservative
  CHECK(ratio == doctest::Approx(0.714).epsilon(0.01));
  for (const double f : {0.1, 0.3, 0.6, 0.9, 1.0}) {
    CAPTURE(f);
    check_correct(c, f * est, exact.critical_step(), sweep_steps);
  }
  // Up to the exact limit the run is correct (the estimate is the conservative side) ...
  check_correct(c, 0.98 * exact.critical_step(), exact.critical_step(), sweep_steps);
  // ... and beyond it the guard stops it (measured: at step 417).
  check_caught(c, 1.05 * exact.critical_step(), est, exact.critical_step(), 2000);
}

TEST_CASE("time step sweep, rolling springs: the rolling mode governs, and above its limit only "
          "the ledger sees it") {
  const scene_case c{scene_kind::rolling_lattice, 6.0};
  const scene_case no_rolling{scene_kind::rolling_lattice, 0.0};
  const double est = c.estimate();
  const auto exact = c.exact();
  CAPTURE(exact.rotational_share);
  CHECK(est < no_rolling.estimate() / 1.5);  // the rolling springs set the step
  CHECK(exact.rotational_share > 0.5);       // and the highest exact mode is a rotation
  const double ratio = est / exact.critical_step();
  CAPTURE(ratio);
  CHECK(ratio <= 1.0);
  CHECK(ratio == doctest::Approx(0.878).epsilon(0.01));
  for (const double f : {0.1, 0.3, 0.6, 0.9, 1.0}) {
    CAPTURE(f);
    check_correct(c, f * est, exact.critical_step(), sweep_steps);
  }
  check_correct(c, 0.98 * exact.critical_step(), exact.critical_step(), sweep_steps);
  // Above the limit the rolling mode grows until the rolling limit M* = F_n B / 6 caps it: the
  // springs slip, nothing moves fast, the guard stays silent and no NaN appears. The ledger
  // shows the energy made from nothing: a residual of the order of everything in the scene.
  const vibration_run r = c.run(1.05 * exact.critical_step(), 20000);
  CAPTURE(r.worst_residual);
  CAPTURE(r.friction);
  CHECK_FALSE(r.error.has_value());
  CHECK(r.finite);
  CHECK(r.friction > 1.0);        // rolling slip burnt more than the whole vibration energy
  CHECK(r.worst_residual > 0.3);  // against < 1e-2 below the limit
}

TEST_CASE("a free pair released from an overlap: accurate at small steps; above its limit the "
          "guard is silent, the ledger is not") {
  // Two free discs overlapping by 1 % of r, k_s = k_n / 2: the release excites only the normal
  // mode (omega^2 = 2 k_n / m), whose exact limit is 1.31 x the estimate (the estimate is set
  // by the tangential-rotational mode, 6 k_s / m, and Gershgorin's 0.937 of it). Nothing
  // dissipates, so the energy the pair leaves with must equal the spring energy it started
  // with, k_n delta^2 / 2. The contact lasts pi / omega = 2.4 / f steps: at f >= 0.5 only one
  // or two, and the energy is off by what Verlet does in so few steps (measured 15 % at 0.5,
  // 43 % at 0.9). Above the normal limit (f = 1.5, 2) the mode grows for those steps and the
  // pair flies apart with more energy than it had (x 1.32, x 2.35): no particle moves far in
  // one step and no overlap grows, so the guard stays silent; the ledger's residual shows it.
  auto release = [](double f) {
    contact::linear_params p;
    p.kn = kn;
    p.ks = ks;
    scene_t<contact::linear> s(p);
    const double r = 0.01;
    s.add_particle(dim2::vec(0, 0), r, 2650);
    s.add_particle(dim2::vec(2 * r - 1e-2 * r, 0), r, 2650);
    s.set_time_step(f * s.critical_time_step(), time_step_check::allow_above_critical);
    s.enable_energy_ledger();
    const double e0 = 0.5 * kn * 1e-4 * r * r;
    CHECK(s.energy().mechanical() == doctest::Approx(e0).epsilon(1e-12));
    REQUIRE_NOTHROW(s.run(2000));
    CHECK(s.touching_contacts() == 0);
    for (const auto& v : s.particles().velocities()) CHECK(v.allFinite());
    const auto e = s.energy();
    return std::pair{e.mechanical() / e0, e.relative_residual()};
  };
  {
    const auto [ratio, residual] = release(0.05);
    CHECK(std::abs(ratio - 1) < 1e-6);  // measured 4.7e-8
    CHECK(std::abs(residual) < 1e-6);
  }
  {
    const auto [ratio, residual] = release(0.1);
    CHECK(std::abs(ratio - 1) < 5e-3);  // measured 1.6e-3
    CHECK(std::abs(residual) < 5e-3);
  }
  for (const double f : {1.5, 2.0}) {
    CAPTURE(f);
    const auto [ratio, residual] = release(f);
    CHECK(ratio > 1.2);     // energy made from nothing
    CHECK(residual > 0.2);  // and the ledger books it as such (measured 0.24, 0.57)
  }
}
