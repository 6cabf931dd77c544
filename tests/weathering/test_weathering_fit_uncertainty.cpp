// The fits report their uncertainty (docs/weathering.md, "Fit uncertainty"): on synthetic data
// from known coefficients plus Gaussian noise of known sigma (Boost.Random, fixed seed, the same
// numbers with every standard library), 200 noisy replicates of each fit miss the truth by more
// than 3 reported standard errors no more often than Student's t allows, and the spread (sample
// standard deviation) of every coefficient agrees with the mean reported standard error within
// 20 % (with 200 replicates the spread itself is uncertain by about 1/sqrt(2 x 199) = 5 %).
// Fewer points than coefficients are refused; exactly as many are flagged as exactly determined.
// The Brent and Levenberg-Marquardt refinement of the relation fits gives the coefficients of the
// former golden-section search.
#include <doctest/doctest.h>
#include <lithodem/lithodem.hpp>

#include "../../examples/calibrate/relation_fits.hpp"

#include <boost/math/distributions/students_t.hpp>
#include <boost/random/mersenne_twister.hpp>
#include <boost/random/normal_distribution.hpp>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace {

namespace lw = lithodem::weathering;
using lithodem::units::from_ka;

// Mean and sample standard deviation.
struct spread {
  double mean = 0, sd = 0;
};
spread spread_of(const std::vector<double>& v) {
  spread s;
  for (double x : v) s.mean += x;
  s.mean /= static_cast<double>(v.size());
  for (double x : v) s.sd += (x - s.mean) * (x - s.mean);
  s.sd = std::sqrt(s.sd / static_cast<double>(v.size() - 1));
  return s;
}

// One replicate: the fitted coefficients, their reported standard errors and the fit's dof.
struct estimate {
  std::vector<double> value, se;
  std::size_t dof = 0;
};

// Runs `replicates` noisy fits and checks, for every coefficient:
//  * how many miss the truth by more than 3 reported standard errors: (estimate - truth)/se
//    follows Student's t with the fit's n - p degrees of freedom (Seber & Wild 2003, section
//    5.1), so 2 (1 - F_t(3)) of them are expected outside (2.4 % for 6 dof, 0.3 % for many);
//    the count must not exceed that expectation by more than 4 binomial standard deviations;
//  * the spread (sample standard deviation) of the estimates agrees with the mean reported
//    standard error within 20 %.
void check_uncertainty(const std::vector<double>& truth, int replicates,
                       const std::function<estimate(boost::random::mt19937&)>& fit_once,
                       const char* what) {
  boost::random::mt19937 gen(20261222u);
  std::vector<std::vector<double>> values(truth.size()), errors(truth.size());
  std::vector<int> outside(truth.size(), 0);
  std::size_t dof = 0;
  for (int k = 0; k < replicates; ++k) {
    const estimate e = fit_once(gen);
    REQUIRE(e.value.size() == truth.size());
    REQUIRE(e.dof > 0);
    dof = e.dof;
    for (std::size_t j = 0; j < truth.size(); ++j) {
      REQUIRE(std::isfinite(e.se[j]));
      if (!(std::abs(e.value[j] - truth[j]) < 3 * e.se[j])) ++outside[j];
      values[j].push_back(e.value[j]);
      errors[j].push_back(e.se[j]);
    }
  }
  const double p_out =
      2 * boost::math::cdf(boost::math::complement(
              boost::math::students_t_distribution<double>(static_cast<double>(dof)), 3.0));
  const double n = replicates;
  const double allowed = n * p_out + 4 * std::sqrt(n * p_out * (1 - p_out));
  for (std::size_t j = 0; j < truth.size(); ++j) {
    const spread v = spread_of(values[j]);
    const spread se = spread_of(errors[j]);
    CAPTURE(what);
    CAPTURE(j);
    CAPTURE(v.sd);
    CAPTURE(se.mean);
    CAPTURE(allowed);
    CHECK(outside[j] <= allowed);
    CHECK(std::abs(se.mean / v.sd - 1) < 0.2);
  }
}

// The coefficient set shipped for 10,000 discs: the shape of today's calibration data.
lw::macro_micro_coefficients shipped() {
  // Appended, not concatenated: GCC 12 warns falsely (-Warray-bounds) on string + literal here.
  std::string path = LITHODEM_SOURCE_DIR;
  path += "/examples/calibrate/lithodem_coefficients_10000.txt";
  return lw::load_coefficients(path);
}

std::vector<double> ratios() {
  std::vector<double> r;
  for (int i = 0; i <= 8; ++i) r.push_back(0.5 + 0.05 * i);
  return r;
}

}  // namespace

TEST_CASE("fit uncertainty: Eq. (5) and (6) fits, standard errors match the replicate spread") {
  const lw::macro_micro_coefficients c = shipped();
  const lw::macro_micro_relations rel(c);
  const std::vector<double> r = ratios();
  // Noise of one sigma at every point (the standard errors assume one variance): 0.1 % of E/kn
  // at ks/kn = 0.7, small enough that p_E of the shipped set, a pole well below the data, stays
  // inside the linear regime of the fit.
  const double sigma_e = 0.001 * rel.elastic_modulus(1.0, 0.7);
  auto modulus_once = [&](boost::random::mt19937& g) {
    boost::random::normal_distribution<double> noise(0.0, sigma_e);
    std::vector<double> y;
    for (double x : r) y.push_back(rel.elastic_modulus(1.0, x) + noise(g));
    const relation_fits::modulus_fit f = relation_fits::fit_modulus(r, y, c.d50);
    REQUIRE_FALSE(f.p_at_search_bound);
    return estimate{{f.c, f.q, f.p}, f.fit.standard_errors, f.fit.dof};
  };
  check_uncertainty({c.modulus_c, c.modulus_q, c.modulus_p}, 200, modulus_once, "Eq. (5)");
  auto poisson_once = [&](boost::random::mt19937& g) {
    // 0.001 in nu: at 0.002 the spread of c is already 1.25 x its linearised standard error
    // (the fit leaves the linear regime; docs/weathering.md).
    boost::random::normal_distribution<double> noise(0.0, 0.001);
    std::vector<double> y;
    for (double x : r) y.push_back(rel.poisson_ratio(x) + noise(g));
    const relation_fits::poisson_fit f = relation_fits::fit_poisson(r, y);
    return estimate{{f.a, f.b, f.c}, f.fit.standard_errors, f.fit.dof};
  };
  check_uncertainty({c.poisson_a, c.poisson_b, c.poisson_c}, 200, poisson_once, "Eq. (6)");
}

TEST_CASE("fit uncertainty: Eq. (7) and (9) fits, standard errors match the replicate spread") {
  const lw::macro_micro_coefficients c = shipped();
  const lw::macro_micro_relations rel(c);
  const double sigma_t = 0.02 * rel.tensile_strength(6e4);
  auto tensile_once = [&](boost::random::mt19937& g) {
    boost::random::normal_distribution<double> noise(0.0, sigma_t);
    std::vector<double> rt, st;
    for (double x : {2e4, 3e4, 4.5e4, 6e4, 8e4, 1e5}) {
      rt.push_back(x);
      st.push_back(rel.tensile_strength(x) + noise(g));
    }
    const relation_fits::tensile_fit f = relation_fits::fit_tensile(rt, st, c.d50);
    return estimate{{f.c}, f.fit.standard_errors, f.fit.dof};
  };
  check_uncertainty({c.tensile_c}, 200, tensile_once, "Eq. (7)");
  auto compressive_once = [&](boost::random::mt19937& g) {
    boost::random::normal_distribution<double> noise(0.0, 2e-5);
    std::vector<double> x, y;
    for (double rho : {1e-5, 3e-5, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 1e-1}) {
      x.push_back(std::log(rho));
      y.push_back(c.compressive_k0 - c.compressive_k1 * std::log(rho) + noise(g));
    }
    const relation_fits::compressive_fit f = relation_fits::fit_compressive(x, y);
    return estimate{{f.k0, f.k1}, f.fit.standard_errors, f.fit.dof};
  };
  check_uncertainty({c.compressive_k0, c.compressive_k1}, 200, compressive_once, "Eq. (9)");
}

TEST_CASE("fit uncertainty: the library's decay and linear fits") {
  std::vector<double> t;
  for (double tk : {0.0, 1.0, 2.0, 4.0, 6.0, 8.0, 10.0, 12.0}) t.push_back(from_ka(tk));
  const double rate = 0.05 / from_ka(1.0);  // 0.05 per ka
  for (auto res : {lw::residual_space::linear, lw::residual_space::logarithmic}) {
    CAPTURE(static_cast<int>(res));
    auto decay_once = [&](boost::random::mt19937& g) {
      boost::random::normal_distribution<double> noise(0.0, 0.01);
      // Noise of one sigma in the space of the residual: additive on y/y0 (linear),
      // multiplicative on y (logarithmic).
      std::vector<double> y;
      for (double x : t)
        y.push_back(res == lw::residual_space::linear ? 100e6 * (std::exp(-rate * x) + noise(g))
                                                      : 100e6 * std::exp(-rate * x + noise(g)));
      lw::decay_fit_options o;
      o.residual = res;
      o.free_amplitude = true;
      o.reference = 100e6;
      const lw::decay_fit f = lw::fit_exponential_decay(t, y, o);
      REQUIRE(f.statistics.r_squared > 0.9);
      return estimate{{f.rate, f.amplitude},
                      {f.rate_standard_error, f.amplitude_standard_error},
                      f.statistics.dof()};
    };
    check_uncertainty({rate, 1.0}, 200, decay_once, "exponential decay, free amplitude");
  }
  const double slope = 0.07 / from_ka(12.0);
  auto linear_once = [&](boost::random::mt19937& g) {
    boost::random::normal_distribution<double> noise(0.0, 0.003);
    std::vector<double> y;
    for (double x : t) y.push_back(0.19 + slope * x + noise(g));
    const lw::linear_fit f = lw::fit_linear(t, y);
    return estimate{{f.intercept, f.slope},
                    {f.intercept_standard_error, f.slope_standard_error},
                    f.statistics.dof()};
  };
  check_uncertainty({0.19, slope}, 200, linear_once, "linear");
}

TEST_CASE("fit uncertainty: n < p is refused, n = p is flagged as exactly determined") {
  const lw::macro_micro_relations rel(shipped());
  const std::vector<double> r3{0.5, 0.7, 0.9}, r2{0.5, 0.9};
  std::vector<double> nu3, e3;
  for (double x : r3) nu3.push_back(rel.poisson_ratio(x)), e3.push_back(rel.elastic_modulus(1, x));
  CHECK_THROWS_WITH_AS(relation_fits::fit_poisson(r2, {0.22, 0.25}),
                       doctest::Contains("2 points, at least 3 needed"), std::invalid_argument);
  const relation_fits::poisson_fit fn = relation_fits::fit_poisson(r3, nu3);
  CHECK(fn.fit.exactly_determined());
  CHECK(fn.fit.dof == 0);
  CHECK(std::isnan(fn.fit.r_squared));  // not 1.0000: there is no residual to judge the fit by
  CHECK(std::isnan(fn.se_a()));
  CHECK(relation_fits::describe(fn.fit).find("exactly determined: no residual, no standard "
                                             "errors") == 0);
  const relation_fits::modulus_fit fe = relation_fits::fit_modulus(r3, e3, 0.0013);
  CHECK(fe.fit.exactly_determined());
  CHECK(std::isnan(fe.se_p()));
  const relation_fits::tensile_fit ft = relation_fits::fit_tensile({5e4}, {3e7}, 0.0013);
  CHECK(ft.fit.exactly_determined());
  // Seven points: a residual, dof = 4, and finite standard errors.
  const relation_fits::poisson_fit f7 =
      relation_fits::fit_poisson({0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9},
                                 {0.3, 0.27, 0.251, 0.229, 0.211, 0.196, 0.18});
  CHECK(f7.fit.dof == 4);
  CHECK(std::isfinite(f7.se_c()));
  CHECK(relation_fits::describe(f7.fit).find("dof = 4") != std::string::npos);

  // The library: one point for a one-coefficient decay is exactly determined, none refused;
  // two points for a line (Eq. (4) from the paper's two states) are exactly determined.
  const std::vector<double> t1{from_ka(5.0)}, y1{0.8}, t2{0.0, from_ka(12.0)}, y2{0.19, 0.26};
  CHECK_THROWS_WITH_AS(lw::fit_linear(t1, y1), doctest::Contains("number of points"),
                       lithodem::invalid_parameter);
  lw::decay_fit_options o;
  o.reference = 1.0;
  const lw::decay_fit d = lw::fit_exponential_decay(t1, y1, o);
  CHECK(d.statistics.exactly_determined());
  CHECK(std::isnan(d.rate_standard_error));
  o.free_amplitude = true;
  CHECK_THROWS_AS(lw::fit_exponential_decay(t1, y1, o), lithodem::invalid_parameter);
  const lw::linear_fit l = lw::fit_linear(t2, y2);
  CHECK(l.statistics.exactly_determined());
  CHECK(std::isnan(l.slope_standard_error));
  CHECK(std::isnan(l.statistics.r_squared));
}

namespace {

// The search the relation fits used before Boost's Brent minimiser: a 2000-point grid, then
// golden-section refinement around its best point (kept here only to compare against).
template <class F>
double golden_section_search(F&& f, double lo, double hi, int n = 2000) {
  double best = lo, fb = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= n; ++i) {
    const double x = lo + (hi - lo) * i / n;
    const double v = f(x);
    if (v < fb) fb = v, best = x;
  }
  double a = std::max(lo, best - (hi - lo) / n), b = std::min(hi, best + (hi - lo) / n);
  const double g = 0.5 * (std::sqrt(5.0) - 1);
  double c = b - g * (b - a), d = a + g * (b - a), fc = f(c), fd = f(d);
  for (int it = 0; it < 200 && b - a > 1e-15 * (1 + std::abs(a)); ++it) {
    if (fc < fd) b = d, d = c, fd = fc, c = b - g * (b - a), fc = f(c);
    else a = c, c = d, fc = fd, d = a + g * (b - a), fd = f(d);
  }
  const double m = 0.5 * (a + b);
  return f(m) <= fb ? m : best;
}

}  // namespace

TEST_CASE("fit uncertainty: Brent and Levenberg-Marquardt give the golden-section search's "
          "coefficients") {
  // Data of the shape the shipped 10,000-disc set was fitted to (ks/kn 0.5-0.9), with 1 %
  // noise: p_E of Eq. (5) and c of Eq. (6) by both agree to 1e-4 of the coefficient and 1e-3 of
  // its standard error (measured: 1e-5 and 2e-4 for p_E, 1e-7 and 1e-5 for c; the residual is
  // flat near its minimum, so the golden-section search places it no closer than about
  // sqrt(machine epsilon) allows), and the new optimum's residual is not larger. p_E's standard
  // error here, about 22 against p_E = -0.45, says that such data do not determine the pole.
  const lw::macro_micro_coefficients c = shipped();
  const lw::macro_micro_relations rel(c);
  const std::vector<double> r = ratios();
  boost::random::mt19937 gen(7u);
  boost::random::normal_distribution<double> noise(0.0, 0.01);
  std::vector<double> e, nu;
  for (double x : r) {
    e.push_back(rel.elastic_modulus(1.0, x) * (1 + noise(gen)));
    nu.push_back(rel.poisson_ratio(x) * (1 + noise(gen)));
  }
  const relation_fits::modulus_fit fe = relation_fits::fit_modulus(r, e, c.d50);
  const double margin = 0.02 * r.front();
  auto residual_p = [&](double p) {
    std::vector<double> u(r.size()), v(r.size());
    for (std::size_t i = 0; i < r.size(); ++i) u[i] = r[i] / (r[i] - p), v[i] = 1 / (r[i] - p);
    double a = 0, b = 0;
    return relation_fits::detail::solve2(u, v, e, a, b);
  };
  const double p_old = golden_section_search(residual_p, -20.0, r.front() - margin);
  CHECK(std::abs(fe.p - p_old) < 1e-4 * std::abs(p_old));
  CHECK(std::abs(fe.p - p_old) < 1e-3 * fe.se_p());
  CHECK(residual_p(fe.p) <= residual_p(p_old) * (1 + 1e-12));

  const relation_fits::poisson_fit fn = relation_fits::fit_poisson(r, nu);
  auto residual_c = [&](double cc) {
    std::vector<double> u(r.size()), v(r.size());
    for (std::size_t i = 0; i < r.size(); ++i)
      u[i] = 1 / (1 + cc * r[i]), v[i] = r[i] / (1 + cc * r[i]);
    double a = 0, b = 0;
    return relation_fits::detail::solve2(u, v, nu, a, b);
  };
  const double c_old = golden_section_search(residual_c, -0.95 / r.back(), 50.0);
  CHECK(std::abs(fn.c - c_old) < 1e-4 * std::abs(c_old));
  CHECK(std::abs(fn.c - c_old) < 1e-3 * fn.se_c());
  CHECK(residual_c(fn.c) <= residual_c(c_old) * (1 + 1e-12));
}
