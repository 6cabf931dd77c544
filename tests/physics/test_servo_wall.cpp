// Servo-controlled wall: a polydisperse 2D packing in a box whose top wall is driven by the
// servo law of boundary/wall.hpp (PFC servo mechanism) to a target stress.
//
// Checked: after the transient the stress on the top wall, averaged over a window, is within
// 1 % of the target and its instantaneous error stays bounded; the stress is compression
// positive on every wall (the force the particles exert on a wall points against its normal);
// stress x area is the wall force (2D: area = length x unit thickness), so the servo holds the
// force target x area for whatever area it is given; without gravity the wall forces balance;
// the servo follows a step change of the target without overshoot.
#include <doctest/doctest.h>

#include <lithodem/core/simulation.hpp>
#include <lithodem/detect/cell_grid.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

using namespace lithodem;

namespace {

using scene = simulation<dim2, detect::cell_grid, contact::linear, integrate::velocity_verlet,
                         damping::local>;
using wall = boundary::wall<dim2>;
using vec = dim2::vec;

constexpr double r_mean = 1e-3;            // m
constexpr int per_row = 16;                // 16 x 16 particles
constexpr double pitch = 2.4e-3;           // lattice pitch (m): 2 r_max
constexpr double width = per_row * pitch;  // box width (m)

struct box_walls {
  std::size_t bottom, top, left, right;
};

// Jittered square lattice of discs with radii uniform in [0.8, 1.2] r_mean, in a box with
// fixed bottom and side walls and a servo top wall 1 mm above the lattice.
box_walls build(scene& s, double target, double area, std::uint32_t seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> rr(0.8 * r_mean, 1.2 * r_mean), u(-1.0, 1.0);
  for (int iy = 0; iy < per_row; ++iy)
    for (int ix = 0; ix < per_row; ++ix) {
      const double r = rr(gen);
      const double slack = 0.5 * pitch - r;
      const double uy = u(gen);  // y before x: one draw per statement, the same on any compiler
      const double ux = u(gen);
      s.add_particle(vec((ix + 0.5) * pitch + slack * ux, (iy + 0.5) * pitch + slack * uy), r,
                     2650);
    }
  const double height = per_row * pitch + 1e-3;
  box_walls w{};
  w.bottom = s.add_wall(wall::plane(vec(0, 0), vec(0, 1)));
  w.left = s.add_wall(wall::plane(vec(0, 0), vec(1, 0)));
  w.right = s.add_wall(wall::plane(vec(width, 0), vec(-1, 0)));
  wall top = wall::plane(vec(0, height), vec(0, -1));
  top.control = boundary::wall_control::servo;
  top.target_stress = target;
  top.relaxation = 0.5;
  top.area = area;
  top.max_speed = 1.0;  // m/s: approach speed, about 0.4 % of r_min per step
  w.top = s.add_wall(top);
  s.wall(w.bottom).area = width;
  s.wall(w.left).area = height;
  s.wall(w.right).area = height;
  s.set_time_step_from_critical(0.5);
  return w;
}

contact::linear_params params() {
  contact::linear_params p;
  p.kn = 1e8;  // N/m per metre of thickness
  p.ks = 5e7;
  p.friction = 0.5;
  p.normal_damping = 0.1;
  return p;
}

struct window_stats {
  double mean = 0, max_abs_error = 0;
};

// Runs `steps` steps and records the top-wall stress after each.
window_stats hold(scene& s, std::size_t top, double target, std::uint64_t steps) {
  window_stats w;
  s.run(steps, [&](const scene& sim) {
    const double st = sim.wall(top).stress();
    w.mean += st;
    w.max_abs_error = std::max(w.max_abs_error, std::abs(st - target));
  });
  w.mean /= static_cast<double>(steps);
  return w;
}

}  // namespace

TEST_CASE("a servo top wall holds the target stress within 1 %") {
  const double target = 1e6;  // Pa (compression positive)
  scene s(params(), damping::local{0.7});
  const auto w = build(s, target, width, 7);
  s.step();
  REQUIRE(s.wall(w.top).contacts == 0);  // it starts 1 mm above the packing
  // Transient: the wall approaches at max_speed and compacts the packing (about 3000 steps),
  // then the servo settles (within 1 % after about 4000 steps).
  s.run(8000);
  REQUIRE(s.wall(w.top).contacts > 5);
  const auto stats = hold(s, w.top, target, 3000);
  CAPTURE(stats.mean);
  CAPTURE(stats.max_abs_error);
  CHECK(std::abs(stats.mean - target) <= 0.01 * target);
  CHECK(stats.max_abs_error <= 0.01 * target);

  // Sign: every wall is compressed; the particles push the top wall up (+y, against its
  // normal -y) and the bottom wall down.
  CHECK(s.wall(w.top).force[1] > 0);
  CHECK(s.wall(w.bottom).force[1] < 0);
  for (std::size_t k : {w.bottom, w.top, w.left, w.right}) CHECK(s.wall(k).stress() > 0);
  CHECK(s.wall(w.left).force[0] < 0);
  CHECK(s.wall(w.right).force[0] > 0);
  // stress x area = normal force.
  CHECK(s.wall(w.top).stress() * s.wall(w.top).area ==
        doctest::Approx(s.wall(w.top).force[1]).epsilon(1e-12));
  // Static equilibrium without gravity: the wall forces (normal and frictional) sum to zero.
  // The bottom wall alone carries less than the top one: the side walls' friction takes the
  // rest (Janssen), so the balance is checked on the vector sum.
  vec total = vec::Zero();
  for (std::size_t k : {w.bottom, w.top, w.left, w.right}) total += s.wall(k).force;
  CAPTURE(total.transpose());
  CHECK(total.norm() <= 1e-3 * s.wall(w.top).force.norm());
  CHECK(s.wall(w.bottom).stress() < s.wall(w.top).stress());

  // A step change of the target: the servo follows it without overshoot (its gain assumes a
  // rigid packing, which the real one is not: the response is overdamped).
  s.wall(w.top).target_stress = 2 * target;
  double peak = 0;
  s.run(6000, [&](const scene& sim) { peak = std::max(peak, sim.wall(w.top).stress()); });
  CAPTURE(peak);
  CHECK(peak <= 2 * target * 1.01);
  const auto stats2 = hold(s, w.top, 2 * target, 3000);
  CAPTURE(stats2.mean);
  CAPTURE(stats2.max_abs_error);
  CHECK(std::abs(stats2.mean - 2 * target) <= 0.01 * 2 * target);
  CHECK(stats2.max_abs_error <= 0.01 * 2 * target);
}

TEST_CASE("the servo holds the force target x area, for the area it is given") {
  // The same sample with the top wall's area set to twice the box width (as if the sample
  // were twice as wide): the servo holds twice the force.
  const double target = 1e6;
  scene s(params(), damping::local{0.7});
  const auto w = build(s, target, 2 * width, 7);
  s.run(8000);
  const auto stats = hold(s, w.top, target, 3000);
  CAPTURE(stats.mean);
  CHECK(std::abs(stats.mean - target) <= 0.01 * target);
  CHECK(s.wall(w.top).force[1] == doctest::Approx(target * 2 * width).epsilon(0.01));
  // The bottom wall (area = width) reads the force over its own area, as the top wall
  // would if its area were right: about twice the target (less the side-wall friction).
  const double bottom_force = -s.wall(w.bottom).force[1];
  CHECK(s.wall(w.bottom).stress() == doctest::Approx(bottom_force / width).epsilon(1e-12));
  CHECK(s.wall(w.bottom).stress() > 1.5 * target);
}

TEST_CASE("a servo wall needs a finite speed limit") {
  // With max_speed = infinity a wall touching nothing has no defined servo speed
  // (A error / (K dt) with K = 0); it would stand still. add_wall refuses it.
  scene s(params());
  s.add_particle(vec(0, 0.01), 0.01, 2650);
  wall top = wall::plane(vec(0, 0.05), vec(0, -1));
  top.control = boundary::wall_control::servo;
  top.target_stress = 1e5;
  CHECK_THROWS_AS(s.add_wall(top), invalid_parameter);
  top.max_speed = 0.5;
  const auto k = s.add_wall(top);
  s.add_wall(wall::plane(vec(0, 0), vec(0, 1)));
  s.set_time_step(1e-6);
  s.run(100);
  // Out of contact it approaches at max_speed: 100 steps x 1e-6 s x 0.5 m/s, the first step
  // at rest (the servo sets the velocity at the end of each step).
  CHECK(s.wall(k).point[1] == doctest::Approx(0.05 - 99 * 1e-6 * 0.5).epsilon(1e-9));
}
