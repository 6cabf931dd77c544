// Stability at the extremes of loading: initial overlaps far beyond normal, particles leaving
// a fixed domain, walls driven a large fraction of a radius per step.
//
// - Overlaps: the guard refuses the configuration at step 0 with instability_error naming the
//   worst pair (of a packing, in 2D and 3D; a bonded pair; a particle and a wall, now named as
//   "particle 3, wall 1"). Below the guard's limit (0.45 r) or with the limit raised, the
//   overlap is resolved correctly: the discs fly apart with the spring energy k_n delta^2 / 2.
// - Domain: a particle leaving a fixed domain during a run stops it with domain_error naming
//   the particle, its position and the domain, within skin/2 + v dt of the boundary (the check
//   runs at each detection rebuild). Without a fixed domain (the default) the domain follows a
//   particle that leaves the packing: it flies 1e4 radii on its straight line to round-off and
//   the packing it left evolves exactly as it does without it.
// - Loading rate: a wall hits a resting disc at speed V (elastic, infinite mass: rebound at
//   2 V; peak overlap V / omega). With dt = 0.5 x the estimate (omega dt = 0.54), up to
//   0.2 r per step (peak overlap 0.37 r) the rebound is 2 V within Verlet's error (1.5 %);
//   from 0.3 r per step the overlap passes 0.5 r and the guard stops the run within a few
//   steps, naming the particle and the wall; the overlap is physical (V / omega > 0.5 r), so a
//   rerun at the suggested (halved) step is caught again. Even 100 r per step
//   gives the error, not a tunnelled wall or a NaN (walls are planes: a particle behind one
//   overlaps it).
#include <doctest/doctest.h>

#include <lithodem/contact/jiang_bond.hpp>
#include <lithodem/core/simulation.hpp>
#include <lithodem/detect/brute_force.hpp>
#include <lithodem/detect/cell_grid.hpp>

#include "prestressed_lattice.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <optional>
#include <string>

using namespace lithodem;

namespace {

constexpr double r = 1e-3, density = 2700, kn = 1e7;

contact::linear_params linear() {
  contact::linear_params p;
  p.kn = kn;
  p.ks = 0.5 * kn;
  p.friction = 0.5;
  return p;
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// f() must throw instability_error at a step <= max_step whose message contains every part.
instability_error expect_instability(const std::function<void()>& f, std::uint64_t max_step,
                                     std::initializer_list<std::string> parts) {
  std::optional<instability_error> caught;
  try {
    f();
  } catch (const instability_error& e) {
    caught = e;
  }
  REQUIRE(caught.has_value());
  const std::string what = caught->what();
  CAPTURE(what);
  CHECK(caught->step() <= max_step);
  for (const auto& p : parts) CHECK(contains(what, p));
  CHECK_FALSE(contains(what, "nan"));
  CHECK(std::isfinite(caught->suggested_time_step()));
  CHECK(caught->suggested_time_step() > 0);
  return *caught;
}

}  // namespace

TEST_CASE_TEMPLATE("an overlap of 0.6 r in a packing: instability_error at step 0 naming the worst "
                   "pair",
                   Space, dim2, dim3) {
  using vec = typename Space::vec;
  simulation<Space, detect::cell_grid, contact::linear> s(linear());
  // A row of five touching discs; disc 5 overlaps disc 2 by 0.6 r, disc 6 overlaps disc 4 by
  // 0.55 r: the message names the worse one, (2, 5).
  for (int i = 0; i < 5; ++i) {
    vec x = vec::Zero();
    x[0] = 2 * r * i;
    s.add_particle(x, r, density);
  }
  vec a = vec::Zero(), b = vec::Zero();
  a[0] = 4 * r;
  a[1] = (2 - 0.6) * r;
  b[0] = 8 * r;
  b[1] = -(2 - 0.55) * r;
  s.add_particle(a, r, density);
  s.add_particle(b, r, density);
  s.set_time_step_from_critical();
  const double dt = s.time_step();
  const auto e =
      expect_instability([&] { s.step(); }, 0,
                         {"overlap of 0.6 x the smaller radius between particles 2 and 5",
                          "guard limit 0.5", "at step 0, particle 2"});
  CHECK(e.particle_id() == 2);
  // The configuration as given: the suggestion is safety x its estimate, the step set from it.
  CHECK(e.suggested_time_step() == doctest::Approx(dt).epsilon(1e-12));
  CHECK(s.step_count() == 0);
}

TEST_CASE("an overlap of 0.6 r in a bonded pair and against a wall names them as such") {
  using vec = dim2::vec;
  SUBCASE("bonded pair") {
    contact::jiang_bond_params p;
    simulation<dim2, detect::brute_force, contact::jiang_bond<>> s(p);
    s.add_particle(vec(0, 0), r, density);
    s.add_particle(vec(1.4 * r, 0), r, density);
    REQUIRE(s.install_bonds() == 1);
    s.set_time_step_from_critical();
    expect_instability([&] { s.step(); }, 0, {"between bonded pair 0 and 1"});
  }
  SUBCASE("particle and wall") {
    simulation<dim2, detect::brute_force, contact::linear> s(linear());
    s.add_wall(boundary::wall<dim2>::plane(vec(0, -1), vec(0, 1)));
    s.add_wall(boundary::wall<dim2>::plane(vec(0, 0), vec(1, 0)));
    s.add_particle(vec(5 * r, 0), r, density);
    s.add_particle(vec(0.4 * r, 0), r, density);  // 0.6 r into wall 1
    s.set_time_step_from_critical();
    const auto e =
        expect_instability([&] { s.step(); }, 0, {"between particle and wall: particle 1, wall 1"});
    CHECK(e.particle_id() == 1);
  }
}

TEST_CASE("an overlap just below the guard, or with the guard relaxed, is resolved with the right "
          "energy") {
  using vec = dim2::vec;
  for (const double ov : {0.45, 0.6}) {
    CAPTURE(ov);
    simulation<dim2, detect::brute_force, contact::linear> s(linear());
    s.add_particle(vec(0, 0), r, density);
    s.add_particle(vec((2 - ov) * r, 0), r, density);
    if (ov > 0.5) s.set_guard(0.5, 0.7);
    s.set_time_step_from_critical(0.1);
    s.enable_energy_ledger();
    REQUIRE_NOTHROW(s.run(2000));
    REQUIRE(s.touching_contacts() == 0);
    // Each disc leaves at v with m v^2 = k_n delta^2 / 2 (the tangential spring never loads).
    const auto e = s.energy();
    CHECK(e.kinetic_translation == doctest::Approx(0.5 * kn * ov * ov * r * r).epsilon(5e-3));
    CHECK(std::abs(e.relative_residual()) < 5e-3);
    const auto& v = s.particles().velocities();
    CHECK(v[0][0] == doctest::Approx(-v[1][0]).epsilon(1e-12));
  }
}

TEST_CASE_TEMPLATE("a particle leaving a fixed domain stops the run with domain_error naming it",
                   Space, dim2, dim3) {
  using vec = typename Space::vec;
  simulation<Space, detect::cell_grid, contact::linear> s(linear());
  box<Space> b;
  b.lo = vec::Constant(-0.01);
  b.hi = vec::Constant(0.01);
  s.set_domain(b);
  s.add_particle(vec::Zero(), r, density);
  vec x = vec::Zero(), v = vec::Zero();
  x[0] = 0.005;
  v[0] = 2.0;
  v[1] = 0.5;
  const auto leaver = s.add_particle(x, r, density, v);
  s.set_time_step_from_critical();
  const double dt = s.time_step();
  try {
    s.run(100000);
    FAIL("no domain_error");
  } catch (const domain_error& e) {
    const std::string what = e.what();
    CAPTURE(what);
    CHECK(contains(what, "particle " + std::to_string(leaver) + " at ("));
    CHECK(contains(what, "is outside the detection domain [-0.01, -0.01"));
    CHECK(contains(what, "0.01, 0.01"));
    CHECK(contains(what, "set_domain()"));
    const auto& p = s.particles().positions()[s.particles().slot_of(leaver)];
    CHECK(p.allFinite());
    // Caught at the first rebuild after leaving: less than skin/2 + v dt beyond the boundary.
    CHECK(p[0] > 0.01);
    CHECK(p[0] - 0.01 < 0.5 * s.skin() + 2.1 * dt);
  }
}

TEST_CASE("a particle leaving the packing without a fixed domain: the domain follows it, the "
          "packing is unaffected") {
  using vec = dim2::vec;
  // The vibrating 3 x 3 lattice of tests/support/prestressed_lattice.hpp between two side
  // walls (free above and below), and one disc shot upwards from above it at 0.2 r per step:
  // after 5e4 steps it is 1e4 radii away. The reference is the same lattice without it, with
  // brute-force detection (independent of the domain).
  lithodem::testing::lattice_spec spec;
  spec.kn = kn;
  spec.walls_y = false;
  simulation<dim2, detect::cell_grid, contact::linear> s(linear());
  simulation<dim2, detect::brute_force, contact::linear> ref(linear());
  build_lattice(s, spec);
  build_lattice(ref, spec);
  const double dt = 0.5 * ref.critical_time_step();
  const double R = spec.radius, V = 0.2 * R / dt;
  const vec x0(2 * R, 3 * 2 * R + 3 * R);
  const auto shot = s.add_particle(x0, R, density, vec(0, V));
  s.set_time_step(dt);
  ref.set_time_step(dt);
  constexpr std::uint64_t steps = 50000;
  for (std::uint64_t k = 0; k < steps; ++k) {
    s.step();
    ref.step();
  }
  const auto& x = s.particles().positions();
  const vec xs = x[s.particles().slot_of(shot)];
  CHECK(xs.allFinite());
  CHECK((xs[1] - x0[1]) / R > 9.9e3);
  // A straight line at constant speed (no force ever reaches it): to the round-off of 5e4
  // additions.
  CHECK(xs[0] == x0[0]);
  CHECK(xs[1] == doctest::Approx(x0[1] + V * s.time()).epsilon(1e-10));
  CHECK(s.particles().velocities()[s.particles().slot_of(shot)][1] == V);
  // The lattice: the same trajectory as without the leaver, the same contacts.
  CHECK(s.touching_contacts() == ref.touching_contacts());
  double worst = 0;
  for (const particle_id id : ref.particles().ids())
    worst = std::max(worst, (x[s.particles().slot_of(id)] -
                             ref.particles().positions()[ref.particles().slot_of(id)])
                                    .norm() /
                                R);
  CAPTURE(worst);
  CHECK(worst < 1e-12);
}

namespace {

struct wall_hit {
  std::optional<instability_error> error;
  double rebound = 0;  // final disc velocity / wall speed
  double residual = 0;
};

// A disc at rest r above a floor that rises at V = advance r / dt.
wall_hit hit_by_wall(double advance, double dt_override = 0) {
  using vec = dim2::vec;
  simulation<dim2, detect::cell_grid, contact::linear> s(linear());
  s.add_particle(vec(0, 2 * r), r, density);
  s.add_wall(boundary::wall<dim2>::plane(vec(0, 0), vec(0, 1)));
  const double dt = s.set_time_step_from_critical(0.5);
  const double V = advance * r / dt;
  if (dt_override > 0) s.set_time_step(dt_override);
  s.wall(0).velocity = vec(0, V);
  s.enable_energy_ledger();
  wall_hit h;
  try {
    for (int k = 0; k < 100000; ++k) {
      s.step();
      const double gap = s.particles().positions()[0][1] - s.wall(0).point[1] - r;
      if (gap > r && s.particles().velocities()[0][1] > V) break;  // left the wall behind
    }
  } catch (const instability_error& e) {
    h.error = e;
  }
  for (const auto& v : s.particles().velocities()) CHECK(v.allFinite());
  h.rebound = s.particles().velocities()[0][1] / V;
  h.residual = s.energy().relative_residual();
  return h;
}

}  // namespace

TEST_CASE("a wall driven a large fraction of a radius per step: correct rebound or a clear error") {
  for (const double advance : {0.01, 0.1, 0.2}) {
    CAPTURE(advance);
    const wall_hit h = hit_by_wall(advance);
    REQUIRE_FALSE(h.error.has_value());
    CHECK(h.rebound == doctest::Approx(2.0).epsilon(0.02));  // measured 2.030
    CHECK(std::abs(h.residual) < 0.02);
  }
  for (const double advance : {0.3, 0.5, 1.0}) {
    CAPTURE(advance);
    const wall_hit h = hit_by_wall(advance);
    REQUIRE(h.error.has_value());
    const std::string what = h.error->what();
    CAPTURE(what);
    CHECK(h.error->step() <= 5);
    CHECK(contains(what, "between particle and wall: particle 0, wall 0"));
    // The physical peak overlap V / omega is 0.55 r, 0.92 r, 1.85 r here (omega dt = 0.54):
    // the loading rate is too high for the stiffness whatever the step, and a rerun at the
    // suggested step (half) is caught again.
    const wall_hit again = hit_by_wall(advance, h.error->suggested_time_step());
    CHECK(again.error.has_value());
  }
  const wall_hit far = hit_by_wall(100.0);
  REQUIRE(far.error.has_value());
  CHECK(far.error->step() <= 1);
  CHECK(contains(far.error->what(), "overlap of 99 x the smaller radius"));
}
