// Particle size distributions and exact local void ratios (sample/psd.hpp, sample/homogeneity.hpp).
#include <doctest/doctest.h>
#include <lithodem/sample/homogeneity.hpp>
#include <lithodem/sample/psd.hpp>

#include <cmath>
#include <numbers>
#include <random>

using namespace lithodem;
using sample::psd;

TEST_CASE("the paper PSD has 15 sizes in 0.5-2 mm and a mass-median diameter of 1.3 mm") {
  const psd p = psd::paper_rock();
  CHECK(p.size() == 15);
  CHECK(p.d_min() == doctest::Approx(0.5e-3).epsilon(1e-12));
  CHECK(p.d_max() == doctest::Approx(2.0e-3).epsilon(1e-12));
  CHECK(p.mass_median() == doctest::Approx(1.3e-3).epsilon(1e-9));
  double sum = 0;
  for (double f : p.mass_fractions()) {
    CHECK(f >= 0);
    sum += f;
  }
  CHECK(sum == doctest::Approx(1.0).epsilon(1e-12));
  // 10,000 discs fill the paper's 6.9 cm x 13.8 cm sample at the stated porosity.
  const double porosity = 1.0 - 10000 * p.mean_particle_measure(2) / (0.069 * 0.138);
  CHECK(porosity == doctest::Approx(psd::paper_porosity).epsilon(1e-6));
}

TEST_CASE("stratified sampling reproduces the PSD") {
  const psd p = psd::paper_rock();
  std::mt19937_64 rng(7);
  const auto radii = p.sample_radii(10000, 2, rng);
  REQUIRE(radii.size() == 10000);
  for (double r : radii) {
    CHECK(2 * r >= p.d_min() * (1 - 1e-12));
    CHECK(2 * r <= p.d_max() * (1 + 1e-12));
  }
  // The sample's own mass-median diameter within 1 % of the PSD's (rounding of the counts).
  CHECK(psd::mass_median_of(radii, 2) == doctest::Approx(1.3e-3).epsilon(0.01));
  const auto counts = p.counts(10000, 2);
  std::size_t total = 0;
  for (auto c : counts) total += c;
  CHECK(total == 10000);
}

TEST_CASE("linear and quadratic generators hit their targets or refuse clearly") {
  const psd a = psd::linear_in_mass(0.5e-3, 2e-3, 15, 1.3e-3);
  CHECK(a.mass_median() == doctest::Approx(1.3e-3).epsilon(1e-9));
  const psd b = psd::quadratic_in_mass(0.5e-3, 2e-3, 15, 1.2e-3, 7.5e-7, 2);
  CHECK(b.mass_median() == doctest::Approx(1.2e-3).epsilon(1e-9));
  CHECK(b.mean_particle_measure(2) == doctest::Approx(7.5e-7).epsilon(1e-6));
  CHECK_THROWS_AS(psd::linear_in_mass(0.5e-3, 2e-3, 15, 1.9e-3), invalid_parameter);
  CHECK_THROWS_AS(psd::linear_in_mass(2e-3, 0.5e-3, 15, 1.2e-3), invalid_parameter);
  CHECK_THROWS_AS(psd({1e-3, 0.5e-3}, {1, 1}), invalid_parameter);
  CHECK_THROWS_AS(psd({1e-3}, {-1}), invalid_parameter);
  CHECK_THROWS_WITH_AS(psd({-1e-3}, {1}), doctest::Contains("psd.diameters[0]"), invalid_parameter);
}

TEST_CASE("disc-rectangle intersection areas are exact") {
  const double r = 0.7;
  const double pi = std::numbers::pi;
  CHECK(sample::disc_rectangle_area(0, 0, r, -1, 1, -1, 1) ==
        doctest::Approx(pi * r * r).epsilon(1e-14));
  CHECK(sample::disc_rectangle_area(0, 0, r, 0, 1, -1, 1) ==
        doctest::Approx(0.5 * pi * r * r).epsilon(1e-14));
  CHECK(sample::disc_rectangle_area(0, 0, r, 0, 1, 0, 1) ==
        doctest::Approx(0.25 * pi * r * r).epsilon(1e-14));
  CHECK(sample::disc_rectangle_area(0, 0, r, 2, 3, -1, 1) == 0.0);
  // Circular segment of height h: r^2 acos((r-h)/r) - (r-h) sqrt(2 r h - h^2).
  const double h = 0.2;
  const double seg = r * r * std::acos((r - h) / r) - (r - h) * std::sqrt(2 * r * h - h * h);
  CHECK(sample::disc_rectangle_area(0, 0, r, r - h, 5, -5, 5) ==
        doctest::Approx(seg).epsilon(1e-13));
  CHECK(sample::disc_rectangle_area(0, 0, r, -5, 5, r - h, 5) ==
        doctest::Approx(seg).epsilon(1e-13));
  // A general corner case against a fine midpoint-rule quadrature.
  const double x0 = -0.3, x1 = 0.5, y0 = 0.1, y1 = 0.9;
  double q = 0;
  const int n = 200000;
  for (int k = 0; k < n; ++k) {
    const double x = x0 + (x1 - x0) * (k + 0.5) / n;
    if (std::abs(x) >= r) continue;
    const double s = std::sqrt(r * r - x * x);
    q += std::max(0.0, std::min(y1, s) - std::max(y0, -s)) * (x1 - x0) / n;
  }
  CHECK(sample::disc_rectangle_area(0, 0, r, x0, x1, y0, y1) == doctest::Approx(q).epsilon(1e-8));
}

TEST_CASE("local void ratios of a regular lattice are the lattice's") {
  // Square lattice of touching discs of radius 1 in a 10 x 10 box: porosity 1 - pi/4 in any
  // strip that cuts through whole unit cells.
  sample::packing<dim2> p;
  p.region = box<dim2>{dim2::vec(0, 0), dim2::vec(10, 10)};
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) {
      p.positions.emplace_back(1 + 2 * i, 1 + 2 * j);
      p.radii.push_back(1);
    }
  const auto h = sample::measure_homogeneity(p, 5, 5, 5);
  const double e = (1 - std::numbers::pi / 4) / (std::numbers::pi / 4);
  CHECK(h.void_ratio == doctest::Approx(e).epsilon(1e-12));
  for (double v : h.layer_void_ratio) CHECK(v == doctest::Approx(e).epsilon(1e-12));
  CHECK(h.cells.cov() < 1e-12);
  CHECK(p.porosity() == doctest::Approx(1 - std::numbers::pi / 4).epsilon(1e-12));
}
