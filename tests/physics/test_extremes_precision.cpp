// Stability at the extremes of position: a float scene far from the origin.
//
// Positions are resolved no better than eps |x| (eps = 1.2e-7 in float, 2.2e-16 in double),
// and a contact's force comes from its overlap, typically 1e-3 to 1e-2 of a radius. Measured
// on the settling scene of test_dimensions.cpp (discs of 4 and 6 mm come to rest on a floor,
// overlaps m g / k_n of 0.7 to 1 % of a radius), translated by X along both axes, in float:
//
//   X (m)                    0       1       3       10      30      100     1e3     1e4
//   eps |x| / r_min          1.5e-6  3.1e-5  9.1e-5  3.0e-4  9.0e-4  3.0e-3  3.0e-2  0.30
//   worst overlap error      4e-5    1.3e-3  5e-3    1.3e-2  2.3e-2  0.10    1.45    6.0
//
// and the discs "at rest" jitter at up to 3.5 cm/s at 1 km: silent garbage. In double the same
// scene at 1e5 m is still right to 3e-7.
//
// What lithodem does: every detection rebuild (off the force loop) throws domain_error when
// eps max|x_d| exceeds precision_limit x the smallest radius (default 1e-4, i.e. a 1 % overlap
// resolved to 1 %: |x| up to ~840 r_min in float, 4.5e11 r_min in double), naming the
// particle, the scalar and what to do. set_precision_limit() moves the limit (+inf: off).
#include <doctest/doctest.h>

#include <lithodem/core/simulation.hpp>
#include <lithodem/detect/cell_grid.hpp>
#include <lithodem/integrate/damping.hpp>

#include <cmath>
#include <limits>
#include <string>

using namespace lithodem;

namespace {

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// The settling scene of test_dimensions.cpp translated by (X, X). Returns the worst relative
// error of the three overlaps against m g / k_n. `limit` <= 0 keeps the default limit.
template <class Space>
double settle_offset(double X, double limit = 0) {
  using S = typename Space::scalar;
  using vec = typename Space::vec;
  const double g = 9.81, rho = 2650, r1 = 6e-3, r2 = 4e-3;
  const double m1 = particle_store<Space>::mass_of(S(r1), S(rho));
  const double m2 = particle_store<Space>::mass_of(S(r2), S(rho));
  contact::linear_params p;
  p.kn = m1 * g / (0.01 * r1);
  p.ks = 0.5 * p.kn;
  p.friction = 0.5;
  p.normal_damping = 0.3;
  p.tangential_damping = 0.3;
  simulation<Space, detect::cell_grid, contact::linear, integrate::velocity_verlet, damping::local>
      s(p, damping::local{0.3});
  if (limit > 0) s.set_precision_limit(static_cast<S>(limit));
  // (X, X[, X]) + (px, py[, 0]), rounded once to the scalar.
  const auto at = [X](double px, double py) {
    vec v = vec::Constant(static_cast<S>(X));
    v[0] = static_cast<S>(X + px);
    v[1] = static_cast<S>(X + py);
    return v;
  };
  vec up = vec::Zero();
  up[1] = 1;
  s.add_wall(boundary::wall<Space>::plane(at(0, 0), up));
  const auto a = s.add_particle(at(0.02, r1), S(r1), S(rho));
  const auto b = s.add_particle(at(0.05, r2), S(r2), S(rho));
  const auto c = s.add_particle(at(0.05, 3 * r2), S(r2), S(rho));
  s.set_gravity(static_cast<S>(-g) * up);
  s.set_time_step_from_critical(S(0.5));
  s.run(4000);
  const auto y = [&](particle_id id) {
    return static_cast<double>(s.particles().positions()[s.particles().slot_of(id)][1]) - X;
  };
  const double e1 = (r1 - y(a)) / (m1 * g / p.kn) - 1;
  const double e2 = (r2 - y(b)) / (2 * m2 * g / p.kn) - 1;
  const double e3 = (2 * r2 - (y(c) - y(b))) / (m2 * g / p.kn) - 1;
  return std::max({std::abs(e1), std::abs(e2), std::abs(e3)});
}

}  // namespace

TEST_CASE("float far from the origin: accurate below the precision limit, refused above it") {
  // Below the limit (eps |x| / r_min = 1.5e-6, 3.1e-5, 9.1e-5): the overlaps are right to what
  // the resolution allows.
  CHECK(settle_offset<dim2f>(0.0) < 5e-4);
  CHECK(settle_offset<dim2f>(1.0) < 5e-3);
  CHECK(settle_offset<dim2f>(3.0) < 1e-2);
  // Above it: domain_error at the first rebuild, naming the particle and the remedies.
  for (const double X : {10.0, 1e3, 1e5}) {
    CAPTURE(X);
    try {
      (void)settle_offset<dim2f>(X);
      FAIL_CHECK("no domain_error");
    } catch (const domain_error& e) {
      const std::string what = e.what();
      CAPTURE(what);
      CHECK(contains(what, "lithodem: particle 1 at ("));  // the farthest from the origin
      CHECK(contains(what, "is too far from the origin for float positions"));
      CHECK(contains(what, "x the smallest radius (precision limit 0.0001)"));
      CHECK(contains(what, "use a double space"));
      CHECK(contains(what, "set_precision_limit()"));
    }
  }
  // The same in 3D.
  CHECK_THROWS_AS((void)settle_offset<dim3f>(1e3), domain_error);
}

TEST_CASE("float far from the origin without the check: the result is garbage; double is fine") {
  // Why the check exists: with the limit off, 1 km in float gives overlaps wrong by order 1.
  const double err = settle_offset<dim2f>(1e3, std::numeric_limits<double>::infinity());
  CAPTURE(err);
  CHECK(err > 0.2);
  // In double the resolution at 1e5 m is 2.2e-11 m = 5.5e-9 r_min: right to 1e-6.
  CHECK(settle_offset<dim2>(1e5) < 1e-6);
  CHECK(settle_offset<dim3>(1e5) < 1e-6);
}

TEST_CASE("the precision limit is exact, checked again at every rebuild, and validated") {
  using vec = dim2f::vec;
  const float r = 1e-3f;
  const double eps = std::numeric_limits<float>::epsilon();
  // The threshold coordinate: eps |x| = 1e-4 r.
  const double x_limit = 1e-4 * r / eps;
  for (const double f : {0.99, 1.01}) {
    CAPTURE(f);
    simulation<dim2f, detect::cell_grid, contact::linear> s;
    s.add_particle(vec(static_cast<float>(f * x_limit), 0), r, 2650);
    if (f < 1) {
      CHECK_NOTHROW(s.critical_time_step());
    } else {
      CHECK_THROWS_AS(s.critical_time_step(), domain_error);
    }
  }
  // A particle thrown away from the origin is stopped at the rebuild where it passes the limit.
  {
    simulation<dim2f, detect::cell_grid, contact::linear> s;
    s.add_particle(vec(0, 0), r, 2650);
    s.add_particle(vec(0.01f, 0), r, 2650, vec(20.0f, 0));
    s.set_time_step_from_critical();
    try {
      s.run(1000000);
      FAIL_CHECK("no domain_error");
    } catch (const domain_error& e) {
      CAPTURE(e.what());
      CHECK(contains(e.what(), "particle 1 at ("));
      const double x = s.particles().positions()[1][0];
      CHECK(x > x_limit);
      CHECK(x < x_limit + 0.5 * s.skin() + 20.0 * s.time_step() * 1.01);
    }
  }
  // Relaxed, the same particle passes; the limit itself is validated.
  simulation<dim2f, detect::cell_grid, contact::linear> s;
  s.add_particle(vec(static_cast<float>(10 * x_limit), 0), r, 2650);
  s.set_precision_limit(1e-2f);
  CHECK(s.precision_limit() == 1e-2f);
  CHECK_NOTHROW(s.critical_time_step());
  for (const float bad : {0.0f, -1e-4f, std::numeric_limits<float>::quiet_NaN()}) {
    try {
      s.set_precision_limit(bad);
      FAIL_CHECK("no invalid_parameter");
    } catch (const invalid_parameter& e) {
      CHECK(e.name() == "precision_limit");
      CHECK(contains(e.valid_range(), "> 0"));
    }
  }
  CHECK(s.precision_limit() == 1e-2f);
  s.set_precision_limit(std::numeric_limits<float>::infinity());  // off
  s.particles().positions()[0] = vec(1e6f, 0);
  s.invalidate();
  CHECK_NOTHROW(s.critical_time_step());
}
