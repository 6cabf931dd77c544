// Stability at the extremes of the material parameters: stiffness ratio k_s/k_n from 0.01 to
// 1.5, size ratio 100, friction 0 and 1e6. Each case checks the physically correct result.
//
// - k_s/k_n: the critical-step estimate stays a lower bound of the exact Verlet limit (exact
//   from the eigenvalues of the linearised stiffness, tests/support/linearised_modes.hpp) for
//   every ratio, for a free pair (analytic limit) and a pre-compressed lattice; above
//   k_s/k_n = 1/3 the tangential-rotational mode (omega^2 = k_s (2/m + 2 l^2/I) for a pair of
//   discs) governs and the estimate follows it down. A run at the estimate itself is correct
//   (Verlet's energy bound, no slip).
// - Size ratio 100: a disc of 0.1 mm among discs of 10 mm. Detection (cell_grid, rtree) agrees
//   pair for pair with brute force on a bimodal packing; the critical step is set by the small
//   disc; the small disc nested between two fixed large ones comes to the analytic
//   equilibrium overlap.
// - Friction 0: a disc slides down a frictionless incline with a = g sin(theta), without any
//   spin or dissipation. Friction 1e6: it rolls without slip, a = 2/3 g sin(theta); an oblique
//   impact with spin sticks throughout and creates no energy. Infinite, NaN or negative
//   friction is refused with invalid_parameter naming linear.friction and its range.
#include <doctest/doctest.h>

#include "linearised_modes.hpp"
#include "prestressed_lattice.hpp"

#include <lithodem/core/simulation.hpp>
#include <lithodem/detect/brute_force.hpp>
#include <lithodem/detect/cell_grid.hpp>
#include <lithodem/detect/rtree.hpp>
#include <lithodem/integrate/damping.hpp>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

using namespace lithodem;
using lithodem::testing::lattice_spec;
using lithodem::testing::linearised_highest_mode;
using lithodem::testing::verlet_bound;
using vec = dim2::vec;
using wall2 = boundary::wall<dim2>;

namespace {

constexpr double density = 2650, g = 9.81;

contact::linear_params linear(double kn, double ks, double mu) {
  contact::linear_params p;
  p.kn = kn;
  p.ks = ks;
  p.friction = mu;
  return p;
}

}  // namespace

TEST_CASE("stiffness ratio 0.01 to 1.5: the estimate stays below the exact limit, and a run at it "
          "is correct") {
  constexpr double kn = 1.0e6;
  double previous_lattice = 1e300;
  for (const double ratio : {0.01, 0.1, 1.0 / 3.0, 0.5, 1.0, 1.5}) {
    CAPTURE(ratio);
    const double ks = ratio * kn;
    // A free pair of discs touching with an overlap of 1e-3 r: normal mode 2 k_n/m,
    // tangential-rotational mode k_s (2/m + 2 l^2/I) = 6 k_s/m (l = r - overlap/2).
    {
      simulation<dim2, detect::brute_force, contact::linear> s(linear(kn, ks, 10));
      const double r = 0.01, overlap = 1e-5;
      s.add_particle(vec(0, 0), r, density);
      s.add_particle(vec(2 * r - overlap, 0), r, density);
      const double m = s.particles().masses()[0], inertia = s.particles().inertias()[0];
      const double l = r - overlap / 2;
      const double w2 = std::max(2 * kn / m, ks * (2 / m + 2 * l * l / inertia));
      const double exact = 2 / std::sqrt(w2);
      const double est = s.critical_time_step();
      const double eig = linearised_highest_mode(s, {kn, ks, 0}).critical_step();
      CHECK(eig == doctest::Approx(exact).epsilon(1e-9));  // the analytic modes
      CHECK(est <= exact);
      // Gershgorin adds the rows of both springs: 0.82 of the exact step at k_s/k_n = 1/3,
      // where the two modes have the same frequency (sqrt(2 / 2.94)), 0.937 = sqrt(6 / 6.83)
      // where the tangential mode governs, 0.996 at k_s/k_n = 0.01.
      CHECK(est >= 0.8 * exact);
    }
    // The pre-compressed 3 x 3 lattice of tests/support/prestressed_lattice.hpp.
    lattice_spec spec;
    spec.kn = kn;
    simulation<dim2, detect::brute_force, contact::linear> s(linear(kn, ks, 10));
    const int contacts = build_lattice(s, spec);
    const double est = s.critical_time_step();
    const auto exact = linearised_highest_mode(s, {kn, ks, 0});
    const double q = est / exact.critical_step();
    CAPTURE(q);
    CHECK(q <= 1.0);
    CHECK(q >= 0.6);                // measured 0.628 (k_s/k_n = 1/3) to 0.715
    CHECK(est < previous_lattice);  // a stiffer tangential spring never allows a larger step
    previous_lattice = est;
    if (ratio >= 1.0) {
      CHECK(exact.rotational_share > 0.2);  // the top mode turns the discs
    }
    const auto r = lithodem::testing::run_vibration(s, spec, contacts, est, 3000);
    REQUIRE_FALSE(r.error.has_value());
    CHECK(r.friction < 1e-9);
    const double f = est / exact.critical_step();
    CHECK(r.worst_vibration <= 1.05 * verlet_bound(f) + 1e-6);
    CHECK(r.worst_residual < 1e-2);
  }
}

TEST_CASE("size ratio 100: detection agrees with brute force on a bimodal packing") {
  // Nine discs of 10 mm on a slightly open 3 x 3 grid and 600 discs of 0.1 mm thrown into the
  // same square (overlapping each other and the large ones: detection does not care). Skins
  // 0.3 r_min (the default) and 1 r_max.
  const double big = 0.01, small = 1e-4;
  std::mt19937 gen(17);
  std::uniform_real_distribution<double> u(0, 6 * big);
  std::vector<std::pair<vec, double>> discs;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      discs.push_back({vec((2 * i + 1) * big * 1.001, (2 * j + 1) * big * 1.001), big});
  for (int k = 0; k < 600; ++k) {
    const double y = u(gen);  // y before x: one draw per statement, the same on any compiler
    const double x = u(gen);
    discs.push_back({vec(x, y), small});
  }
  auto pairs_of = [&](auto tag, double skin) {
    using detector = decltype(tag);
    simulation<dim2, detector, contact::linear> s;
    for (const auto& [x, r] : discs) s.add_particle(x, r, density);
    s.set_skin(skin);
    s.update_contacts();
    return s.contacts().keys();
  };
  for (const double skin : {0.3 * small, big}) {
    CAPTURE(skin);
    const auto bf = pairs_of(detect::brute_force{}, skin);
    CHECK(bf.size() > 100);  // big-big, big-small and small-small pairs
    CHECK(pairs_of(detect::cell_grid{}, skin) == bf);
    CHECK(pairs_of(detect::rtree{}, skin) == bf);
  }
}

TEST_CASE("size ratio 100: a small disc nested between two large ones sets the step and settles to "
          "the analytic overlap") {
  // Two fixed discs of R = 10 mm touching at the origin; a frictionless disc of r = 0.1 mm
  // sits in the cusp above their contact, on two contacts whose normals make the angle alpha
  // with the horizontal: 2 k_n delta sin(alpha) = m g, with delta = R + r - sqrt(R^2 + y^2)
  // and sin(alpha) = y / sqrt(R^2 + y^2) at the height y of its centre.
  const double R = 0.01, r = 1e-4, kn = 3e4;
  contact::linear_params p = linear(kn, 0.5 * kn, 0.0);
  p.normal_damping = 0.5;
  simulation<dim2, detect::cell_grid, contact::linear, integrate::velocity_verlet, damping::local>
      s(p, damping::local{0.5});
  s.add_particle(vec(-R, 0), R, density);
  s.add_particle(vec(R, 0), R, density);
  s.particles().fixities()[0] = s.particles().fixities()[1] = fix_all;
  const double y_touch = std::sqrt((R + r) * (R + r) - R * R);
  const auto tiny = s.add_particle(vec(0, y_touch + 0.1 * r), r, density);
  s.set_gravity(vec(0, -g));
  const double m = s.particles().masses()[tiny];
  s.set_time_step_from_critical(0.5);
  s.run(20000);
  // Analytic equilibrium height (Newton on 2 k_n delta(y) sin(alpha(y)) = m g).
  double y = y_touch;
  for (int it = 0; it < 50; ++it) {
    auto h = [&](double yy) {
      const double d = std::sqrt(R * R + yy * yy);
      return 2 * kn * (R + r - d) * yy / d - m * g;
    };
    const double dy = 1e-9 * r;
    y -= h(y) / ((h(y + dy) - h(y - dy)) / (2 * dy));
  }
  const auto& x = s.particles().positions()[tiny];
  const double delta = R + r - std::sqrt(R * R + y * y);
  CAPTURE(delta / r);
  CHECK(delta > 1e-4 * r);           // a real overlap, resolved
  CHECK(std::abs(x[0]) < 1e-9 * r);  // symmetric
  CHECK(R + r - std::sqrt(R * R + x[1] * x[1]) == doctest::Approx(delta).epsilon(1e-6));
  CHECK(s.particles().velocities()[tiny].norm() < 1e-9);
  // In the nest: the small disc's two contacts set the estimate, which bounds its exact modes.
  const double est = s.critical_time_step();
  const auto exact = linearised_highest_mode(s, {kn, 0.5 * kn, 0});
  CAPTURE(est / exact.critical_step());
  CHECK(est <= exact.critical_step());
  CHECK(est >= 0.45 * exact.critical_step());  // measured 0.495
  // Governed by the small disc: the large discs alone (free) would allow 100 x more.
  simulation<dim2, detect::cell_grid, contact::linear> large(p);
  large.add_particle(vec(-R, 0), R, density);
  large.add_particle(vec(R, 0), R, density);
  CHECK(large.critical_time_step() > 50 * est);
}

TEST_CASE("friction 0: a disc slides down a frictionless incline at g sin(theta) without spin or "
          "loss") {
  const double theta = 0.3, r = 0.01, kn = 1e6;
  simulation<dim2, detect::brute_force, contact::linear> s(linear(kn, 0.5 * kn, 0.0));
  const vec n(-std::sin(theta), std::cos(theta));  // incline through the origin, normal n
  const vec down(-std::cos(theta), -std::sin(theta));
  s.add_wall(wall2::plane(vec(0, 0), n));
  const double m = particle_store<dim2>::mass_of(r, density);
  const double overlap = m * g * std::cos(theta) / kn;  // at equilibrium across the incline
  s.add_particle((r - overlap) * n, r, density);
  s.set_gravity(vec(0, -g));
  s.set_time_step_from_critical(0.2);
  s.enable_energy_ledger();
  const vec x0 = s.particles().positions()[0];
  const double t_end = 0.2;
  s.run(static_cast<std::uint64_t>(t_end / s.time_step()));
  const double t = s.time();
  const vec dx = s.particles().positions()[0] - x0;
  CHECK(dx.dot(down) == doctest::Approx(0.5 * g * std::sin(theta) * t * t).epsilon(1e-6));
  CHECK(std::abs(dx.dot(n)) < 1e-3 * overlap);  // stays on the incline
  // No tangential force ever: no spin beyond the round-off of n x (F_n n).
  CHECK(std::abs(s.particles().omegas()[0]) * r < 1e-9 * s.particles().velocities()[0].norm());
  const auto e = s.energy();
  CHECK(e.friction_dissipation == 0.0);
  CHECK(std::abs(e.relative_residual()) < 1e-6);
}

TEST_CASE("friction 1e6: a disc rolls down the incline without slip at 2/3 g sin(theta)") {
  const double theta = 0.3, r = 0.01, kn = 1e6;
  simulation<dim2, detect::brute_force, contact::linear> s(linear(kn, 0.5 * kn, 1e6));
  const vec n(-std::sin(theta), std::cos(theta));
  const vec down(-std::cos(theta), -std::sin(theta));
  s.add_wall(wall2::plane(vec(0, 0), n));
  const double m = particle_store<dim2>::mass_of(r, density);
  const double overlap = m * g * std::cos(theta) / kn;
  s.add_particle((r - overlap) * n, r, density);
  s.set_gravity(vec(0, -g));
  s.set_time_step_from_critical(0.2);
  s.enable_energy_ledger();
  const vec x0 = s.particles().positions()[0];
  s.run(static_cast<std::uint64_t>(0.2 / s.time_step()));
  const double t = s.time();
  const vec dx = s.particles().positions()[0] - x0;
  // I = m r^2 / 2: a = g sin(theta) / (1 + I / (m l^2)) with the lever l = r - overlap. The
  // tangential spring (static deflection m g sin(theta) / (3 k_s) = 3e-7 r) oscillates about
  // its load without ever reaching mu F_n: that oscillation is the only deviation.
  const double l = r - overlap;
  const double a = g * std::sin(theta) / (1 + 0.5 * r * r / (l * l));
  CHECK(dx.dot(down) == doctest::Approx(0.5 * a * t * t).epsilon(1e-4));
  const double v = s.particles().velocities()[0].dot(down);
  // Contact point velocity v - l omega (z x n), and z x n = down: rolling is v . down = l omega
  // (counter-clockwise, going down to the left). What slip velocity remains is the undamped
  // stick oscillation of the tangential spring, which starts unloaded: amplitude
  // omega_t F_s / k_s = g sin(theta) sqrt(m / (3 k_s)) (omega_t^2 = k_s (1/m + l^2/I) = 3 k_s/m).
  const double slip = v - l * s.particles().omegas()[0];
  const double stick_amplitude = g * std::sin(theta) * std::sqrt(m / (3 * 0.5 * kn));
  CAPTURE(slip / stick_amplitude);
  CHECK(std::abs(slip) <= 1.05 * stick_amplitude);
  CHECK(std::abs(slip) < 1e-2 * v);
  const auto e = s.energy();
  CHECK(e.friction_dissipation < 1e-12 * e.kinetic_translation);  // sticks: nothing dissipated
  CHECK(std::abs(e.relative_residual()) < 1e-5);
}

TEST_CASE("friction: infinite or negative is refused, naming the parameter and its range") {
  for (const double mu :
       {std::numeric_limits<double>::infinity(), -0.1, std::numeric_limits<double>::quiet_NaN()}) {
    CAPTURE(mu);
    try {
      simulation<dim2, detect::brute_force, contact::linear> s(linear(1e6, 5e5, mu));
      FAIL_CHECK("no invalid_parameter");
    } catch (const invalid_parameter& e) {
      CHECK(e.name() == "linear.friction");
      CHECK(e.valid_range() == "finite and >= 0");
    }
  }
}

TEST_CASE("friction 1e6: an oblique impact with spin sticks, creates no energy and produces no "
          "NaN") {
  const double r = 0.01, kn = 1e6;
  simulation<dim2, detect::brute_force, contact::linear> s(linear(kn, 0.5 * kn, 1e6));
  s.add_particle(vec(0, 0), r, density, vec(0.3, 0.1), 40.0);
  s.add_particle(vec(2 * r + 1e-4, 0.6 * r), r, density, vec(-0.3, 0), -25.0);
  s.set_time_step_from_critical(0.05);
  s.enable_energy_ledger();
  const double e0 = s.energy().mechanical();
  bool touched = false, parted = false;
  for (int k = 0; k < 200000 && !parted; ++k) {
    s.step();
    const bool on = s.touching_contacts() > 0;
    parted = touched && !on;
    touched = touched || on;
  }
  REQUIRE(parted);
  const auto e = s.energy();
  for (const auto& v : s.particles().velocities()) CHECK(v.allFinite());
  // Elastic in every direction (no slip, no dashpot): the energy comes back, except the
  // tangential spring's energy at the instant of parting, booked as friction (O(dt^2)).
  CHECK(e.mechanical() <= e0 * (1 + 1e-3));
  CHECK(e.mechanical() >= e0 * (1 - 2e-2));
  CHECK(std::abs(e.relative_residual()) < 2e-3);
}
