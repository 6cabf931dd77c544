// Bad input: every case throws lithodem::invalid_parameter naming the parameter (as the user
// spells it), its value and its valid range, or lithodem::domain_error for a geometric
// precondition (a particle outside the detection domain), with a message that says what to
// do. The scene is left usable: a rejected call changes nothing.
#include <doctest/doctest.h>

#include <lithodem/core/simulation.hpp>
#include <lithodem/detect/cell_grid.hpp>
#include <lithodem/integrate/damping.hpp>

#include <cmath>
#include <functional>
#include <limits>
#include <string>

using namespace lithodem;

namespace {

constexpr double qnan = std::numeric_limits<double>::quiet_NaN();
constexpr double inf = std::numeric_limits<double>::infinity();

using scene2 = simulation<dim2, detect::cell_grid, contact::linear, integrate::velocity_verlet,
                          damping::local>;
using scene3 = simulation<dim3, detect::cell_grid, contact::linear>;
using wall2 = boundary::wall<dim2>;
using vec2 = dim2::vec;
using vec3 = dim3::vec;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// f() must throw invalid_parameter for `name`, the message naming the parameter, the value
// and a valid range that contains `range`.
void expect_invalid(const std::function<void()>& f, const std::string& name,
                    const std::string& range) {
  CAPTURE(name);
  try {
    f();
    FAIL_CHECK("no exception thrown");
  } catch (const invalid_parameter& e) {
    const std::string what = e.what();
    CAPTURE(what);
    CHECK(e.name() == name);
    CHECK(contains(what, "'" + name + "'"));
    CHECK(contains(e.valid_range(), range));
    CHECK(contains(what, "valid range is " + e.valid_range()));
    // The value is in the message ("= nan" for a NaN).
    if (std::isnan(e.value())) {
      CHECK(contains(what, "= nan"));
    } else {
      CHECK_FALSE(contains(what, "= nan"));
    }
  } catch (const std::exception& e) {
    FAIL_CHECK("wrong exception type: " << e.what());
  }
}

scene2 one_particle_scene() {
  scene2 s;
  s.add_particle(vec2(0, 0), 0.01, 2650);
  return s;
}

}  // namespace

TEST_CASE("particles: non-positive or non-finite radius, density, mass, inertia, state") {
  scene2 s;
  for (const double r : {0.0, -0.01, qnan, inf})
    expect_invalid([&] { s.add_particle(vec2(0, 0), r, 2650); }, "particle.radius", "> 0");
  for (const double rho : {0.0, -2650.0, qnan})
    expect_invalid([&] { s.add_particle(vec2(0, 0), 0.01, rho); }, "particle.density", "> 0");
  expect_invalid([&] { s.add_particle_with_mass(vec2(0, 0), 0.01, 0.0, 1e-6); }, "particle.mass",
                 "> 0");
  expect_invalid([&] { s.add_particle_with_mass(vec2(0, 0), 0.01, 1.0, -1e-6); },
                 "particle.inertia", "> 0");
  expect_invalid([&] { s.add_particle(vec2(qnan, 0), 0.01, 2650); }, "particle.position[0]",
                 "finite");
  expect_invalid([&] { s.add_particle(vec2(0, inf), 0.01, 2650); }, "particle.position[1]",
                 "finite");
  expect_invalid([&] { s.add_particle(vec2(0, 0), 0.01, 2650, vec2(0, qnan)); },
                 "particle.velocity[1]", "finite");
  expect_invalid([&] { s.add_particle(vec2(0, 0), 0.01, 2650, vec2(0, 0), qnan); },
                 "particle.angular_velocity", "finite");
  scene3 s3;
  expect_invalid(
      [&] { s3.add_particle(vec3(0, 0, 0), 0.01, 2650, vec3::Zero(), vec3(0, 0, qnan)); },
      "particle.angular_velocity[2]", "finite");
  // Nothing was added by the rejected calls.
  CHECK(s.particles().size() == 0);
  CHECK(s3.particles().size() == 0);
  // A radius changed by hand is checked too.
  s.add_particle(vec2(0, 0), 0.01, 2650);
  expect_invalid([&] { s.particles().set_radius(0, -1.0); }, "particle.radius", "> 0");
  CHECK(s.particles().radii()[0] == 0.01);
}

TEST_CASE("contact law: non-positive or NaN stiffness, negative friction, damping ratio >= 1") {
  auto with = [](auto edit) {
    contact::linear_params p;
    edit(p);
    return p;
  };
  expect_invalid([&] { scene2 s(with([](auto& p) { p.kn = 0; })); }, "linear.kn", "> 0");
  expect_invalid([&] { scene2 s(with([](auto& p) { p.kn = qnan; })); }, "linear.kn", "> 0");
  expect_invalid([&] { scene2 s(with([](auto& p) { p.ks = -1; })); }, "linear.ks", ">= 0");
  expect_invalid([&] { scene2 s(with([](auto& p) { p.ks = qnan; })); }, "linear.ks", ">= 0");
  expect_invalid([&] { scene2 s(with([](auto& p) { p.friction = -0.1; })); }, "linear.friction",
                 ">= 0");
  expect_invalid([&] { scene2 s(with([](auto& p) { p.friction = qnan; })); }, "linear.friction",
                 ">= 0");
  expect_invalid([&] { scene2 s(with([](auto& p) { p.normal_damping = 1.0; })); },
                 "linear.normal_damping", "[0, 1)");
  expect_invalid([&] { scene2 s(with([](auto& p) { p.normal_damping = -0.1; })); },
                 "linear.normal_damping", "[0, 1)");
  expect_invalid([&] { scene2 s(with([](auto& p) { p.tangential_damping = 1.5; })); },
                 "linear.tangential_damping", "[0, 1)");
  contact::linear_rolling_params rp;
  rp.rolling_coefficient = -0.5;
  expect_invalid([&] { simulation<dim2, detect::brute_force, contact::linear_rolling> s(rp); },
                 "linear_rolling.rolling_coefficient", ">= 0");
  rp.rolling_coefficient = 0.5;
  rp.friction = -1;
  expect_invalid([&] { simulation<dim2, detect::brute_force, contact::linear_rolling> s(rp); },
                 "linear_rolling.friction", ">= 0");
  // Replacing the parameters of a running scene is validated the same way and keeps the old
  // parameters on failure.
  scene2 s = one_particle_scene();
  expect_invalid([&] { s.set_law_params(with([](auto& p) { p.kn = -5; })); }, "linear.kn", "> 0");
  CHECK(s.law().params().kn == contact::linear_params{}.kn);
}

TEST_CASE("local damping: alpha outside 0 <= alpha < 1") {
  for (const double a : {1.0, 1.5, -0.1, qnan}) {
    expect_invalid([&] { scene2 s({}, damping::local{a}); }, "local_damping.alpha", "[0, 1)");
    scene2 s;
    expect_invalid([&] { s.set_damping(damping::local{a}); }, "local_damping.alpha", "[0, 1)");
    CHECK(s.damping().alpha == damping::local{}.alpha);
  }
  scene2 ok({}, damping::local{0.0});  // the bounds: 0 is valid
  CHECK(ok.damping().alpha == 0.0);
}

TEST_CASE("gravity and external loads: NaN, infinite, unknown particle") {
  scene2 s = one_particle_scene();
  expect_invalid([&] { s.set_gravity(vec2(0, qnan)); }, "gravity[1]", "finite");
  expect_invalid([&] { s.set_gravity(vec2(-inf, 0)); }, "gravity[0]", "finite");
  CHECK(s.gravity() == vec2::Zero());
  expect_invalid([&] { s.apply_load(7, vec2(1, 0)); }, "apply_load.id", "existing particle");
  expect_invalid([&] { s.apply_load(0, vec2(qnan, 0)); }, "apply_load.force[0]", "finite");
  expect_invalid([&] { s.apply_load(0, vec2(1, 0), qnan); }, "apply_load.torque", "finite");
  CHECK(s.loads().empty());
}

TEST_CASE("walls: NaN or non-unit normal, NaN point or velocity, bad area and servo settings") {
  scene2 s = one_particle_scene();
  expect_invalid([&] { s.add_wall(wall2::plane(vec2(0, 0), vec2(qnan, 1))); }, "wall.normal[0]",
                 "finite");
  expect_invalid([&] { s.add_wall(wall2::plane(vec2(0, 0), vec2(0, 0))); }, "wall.normal.norm",
                 "unit vector");
  wall2 w = wall2::plane(vec2(0, 0), vec2(0, 1));
  w.normal = vec2(0, 2);  // set by hand, not normalised
  expect_invalid([&] { s.add_wall(w); }, "wall.normal.norm", "unit vector");
  expect_invalid([&] { s.add_wall(wall2::plane(vec2(qnan, 0), vec2(0, 1))); }, "wall.point[0]",
                 "finite");
  expect_invalid([&] { s.add_wall(wall2::plane(vec2(0, 0), vec2(0, 1), vec2(0, qnan))); },
                 "wall.velocity[1]", "finite");
  w = wall2::plane(vec2(0, 0), vec2(0, 1));
  w.area = 0;
  expect_invalid([&] { s.add_wall(w); }, "wall.area", "> 0");
  w.area = 1;
  w.control = boundary::wall_control::servo;
  w.max_speed = 0.1;
  w.target_stress = qnan;
  expect_invalid([&] { s.add_wall(w); }, "wall.target_stress", "finite");
  w.target_stress = 1e5;
  for (const double rel : {0.0, 1.5, qnan}) {
    w.relaxation = rel;
    expect_invalid([&] { s.add_wall(w); }, "wall.relaxation", "(0, 1]");
  }
  w.relaxation = 1.0;  // the bound: 1 is valid
  for (const double vmax : {0.0, -1.0, inf}) {
    w.max_speed = vmax;
    expect_invalid([&] { s.add_wall(w); }, "wall.max_speed", "finite and > 0");
  }
  CHECK(s.walls().empty());
  w.max_speed = 0.1;
  CHECK(s.add_wall(w) == 0);
  expect_invalid([&] { s.remove_wall(3); }, "wall index", "[0, 1)");
}

TEST_CASE("time step: zero, negative, NaN, above the critical estimate, not set before stepping") {
  scene2 s = one_particle_scene();
  // Not set: stepping refuses to run instead of dividing by zero.
  expect_invalid([&] { s.step(); }, "time_step", "> 0");
  CHECK(s.step_count() == 0);
  for (const double dt : {0.0, -1e-6, qnan, inf})
    expect_invalid([&] { s.set_time_step(dt); }, "time_step", "> 0");
  const double crit = s.critical_time_step();
  REQUIRE(std::isfinite(crit));
  expect_invalid([&] { s.set_time_step(1.01 * crit); }, "time_step", "critical-step estimate");
  expect_invalid([&] { s.set_time_step(1.01 * crit); }, "time_step", "allow_above_critical");
  CHECK(s.time_step() == 0.0);
  s.set_time_step(crit);  // the estimate itself is accepted
  s.set_time_step(1.5 * crit, time_step_check::allow_above_critical);
  CHECK(s.time_step() == 1.5 * crit);
  for (const double f : {0.0, 1.5, qnan})
    expect_invalid([&] { s.set_time_step_from_critical(f); }, "time_step_safety", "1]");
}

TEST_CASE("a step from the critical estimate of a scene with no free particle is refused") {
  // An empty scene and a scene whose particles are all fixed have no critical step: the
  // estimate is infinite, and a step of infinity would only fail later, inside run().
  scene2 empty;
  expect_invalid([&] { empty.set_time_step_from_critical(0.5); }, "critical time step estimate (s)",
                 "none of the scene's 0 particles is free");
  CHECK(empty.time_step() == 0.0);
  expect_invalid([&] { empty.step(); }, "time_step", "finite and > 0");
  scene2 fixed = one_particle_scene();
  for (auto& f : fixed.particles().fixities()) f = fix_all;
  expect_invalid([&] { fixed.set_time_step_from_critical(0.5); }, "critical time step estimate (s)",
                 "set_time_step(dt)");
  // The escape the message names works: a step set by hand runs the fixed scene.
  fixed.set_time_step(1e-6);
  fixed.run(3);
  CHECK(fixed.step_count() == 3);
}

TEST_CASE("settings: skin, guard, density scaling, threads, domain") {
  scene2 s = one_particle_scene();
  for (const double v : {0.0, -1e-4, qnan}) {
    expect_invalid([&] { s.set_skin(v); }, "skin", "> 0");
    expect_invalid([&] { s.set_guard(v, 0.5); }, "guard.displacement_ratio", "> 0");
    expect_invalid([&] { s.set_guard(0.5, v); }, "guard.overlap_ratio", "> 0");
    expect_invalid([&] { s.set_density_scaling(v); }, "density_scaling", "> 0");
  }
  for (const int n : {0, -2}) expect_invalid([&] { s.set_threads(n); }, "threads", ">= 1");
  CHECK(s.threads() == 1);
  box<dim2> b;
  b.lo = vec2(0, 0);
  b.hi = vec2(1, 0);
  expect_invalid([&] { s.set_domain(b); }, "domain.hi[1]", "> domain.lo[1]");
  b.hi = vec2(qnan, 1);
  expect_invalid([&] { s.set_domain(b); }, "domain.hi[0]", "finite");
}

TEST_CASE("particles outside a set detection domain: domain_error naming the particle") {
  scene2 s;
  box<dim2> b;
  b.lo = vec2(-0.1, -0.1);
  b.hi = vec2(0.1, 0.1);
  s.set_domain(b);
  s.add_particle(vec2(0, 0), 0.01, 2650);
  const particle_id out = s.add_particle(vec2(0.25, 0), 0.01, 2650);
  auto expect_domain_error = [&](const std::function<void()>& f) {
    try {
      f();
      FAIL_CHECK("no exception thrown");
    } catch (const domain_error& e) {
      const std::string what = e.what();
      CAPTURE(what);
      CHECK(contains(what, "particle " + std::to_string(out)));
      CHECK(contains(what, "outside the detection domain"));
      CHECK(contains(what, "set_domain()"));
    }
  };
  // Detected at the next rebuild, whichever call triggers it.
  expect_domain_error([&] { s.critical_time_step(); });
  expect_domain_error([&] { s.update_contacts(); });
  // A particle moved out by hand (after invalidate()) is caught the same way.
  s.particles().positions()[1] = vec2(0.05, 0);
  s.set_time_step(1e-6);
  s.run(2);
  s.particles().positions()[1] = vec2(0.05, -0.5);
  s.invalidate();
  expect_domain_error([&] { s.step(); });
}
