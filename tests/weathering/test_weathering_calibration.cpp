// The calibration side of the weathering module (examples/calibrate; docs/weathering.md,
// section 10): the fits of the functional forms of Eqs. (5)-(10) recover known coefficients
// from exact data, and the weathering chain built on the calibrated coefficient set shipped
// with the examples (examples/calibrate/lithodem_coefficients.txt, 2000 discs, and
// lithodem_coefficients_10000.txt, the paper's 10,000 discs, calibrated along the basalt
// chain, and lithodem_coefficients_10000_rhyolite.txt along the rhyolite's) supports [0, 12] ka and
// returns the macro laws (1)-(4) to machine precision at every t there (the round trip).
#include <doctest/doctest.h>
#include <lithodem/lithodem.hpp>

#include "../../examples/calibrate/relation_fits.hpp"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace {

using namespace lithodem;
namespace lw = lithodem::weathering;
constexpr double eps = std::numeric_limits<double>::epsilon();

const std::string calibrated_file =
    std::string(LITHODEM_SOURCE_DIR) + "/examples/calibrate/lithodem_coefficients.txt";
// The set calibrated at the paper's size (docs/weathering.md, section 10).
const std::string calibrated_file_10k =
    std::string(LITHODEM_SOURCE_DIR) + "/examples/calibrate/lithodem_coefficients_10000.txt";
const std::string calibrated_file_10k_rhyolite =
    std::string(LITHODEM_SOURCE_DIR) +
    "/examples/calibrate/lithodem_coefficients_10000_rhyolite.txt";

double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }

}  // namespace

TEST_CASE("calibration fits: the forms of Eqs. (5)-(9) recover the paper's coefficients from exact "
          "data") {
  const lw::macro_micro_coefficients p = lw::paper::coefficients();
  const lw::macro_micro_relations rel59(p);
  const std::vector<double> r{0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9};
  std::vector<double> e_over_kn, nu;
  for (double x : r) {
    e_over_kn.push_back(rel59.elastic_modulus(1.0, x) / 1.0);  // E/kn at kn = 1 N/m: Eq. (5)
    nu.push_back(rel59.poisson_ratio(x));                      // Eq. (6)
  }
  const relation_fits::modulus_fit fe = relation_fits::fit_modulus(r, e_over_kn, p.d50);
  // The 1D search ends in a golden-section refinement to ~1e-15 of the interval; the other
  // coefficients follow from a 2x2 linear solve, so all come back to ~1e-9 or better.
  CHECK(rel(fe.c, p.modulus_c) < 1e-7);
  CHECK(rel(fe.q, p.modulus_q) < 1e-7);
  CHECK(rel(fe.p, p.modulus_p) < 1e-7);
  CHECK(fe.fit.rms_relative < 1e-9);
  CHECK_FALSE(fe.p_at_search_bound);
  const relation_fits::poisson_fit fn = relation_fits::fit_poisson(r, nu);
  CHECK(rel(fn.a, p.poisson_a) < 1e-7);
  CHECK(rel(fn.b, p.poisson_b) < 1e-7);
  CHECK(rel(fn.c, p.poisson_c) < 1e-7);
  CHECK(fn.fit.r_squared > 1 - 1e-12);

  const std::vector<double> rt{4e4, 6e4, 8e4, 1e5};
  std::vector<double> st;
  for (double x : rt) st.push_back(rel59.tensile_strength(x));  // Eq. (7)
  const relation_fits::tensile_fit ft = relation_fits::fit_tensile(rt, st, p.d50);
  CHECK(rel(ft.c, p.tensile_c) < 1e-13);

  std::vector<double> ln_rho, k;
  for (double rho : {0.003, 0.01, 0.03, 0.075, 0.2}) {
    ln_rho.push_back(std::log(rho));
    k.push_back(rel59.compressive_strength(8e4, 8e4 / rho) * p.d50 * p.d50 / 8e4);  // Eqs. (8)-(10)
  }
  const relation_fits::compressive_fit fc = relation_fits::fit_compressive(ln_rho, k);
  CHECK(rel(fc.k0, p.compressive_k0) < 1e-12);
  CHECK(rel(fc.k1, p.compressive_k1) < 1e-12);
}

TEST_CASE("calibration fits: noisy data give the least-squares optimum, bad input is refused") {
  // Eq. (6) with a known perturbation: the fitted curve's residual is smaller than the
  // residual of the generating coefficients (the fit is the optimum, not a guess near it).
  const lw::macro_micro_relations rel59(lw::paper::coefficients());
  const std::vector<double> r{0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9};
  const double noise[] = {0.004, -0.003, 0.002, -0.004, 0.001, 0.003, -0.002};
  std::vector<double> nu;
  for (std::size_t i = 0; i < r.size(); ++i) nu.push_back(rel59.poisson_ratio(r[i]) + noise[i]);
  const relation_fits::poisson_fit fn = relation_fits::fit_poisson(r, nu);
  double ss_gen = 0;
  for (double n : noise) ss_gen += n * n;
  CHECK(fn.fit.rms < std::sqrt(ss_gen / 7.0));
  CHECK(fn.fit.rms > 0);

  CHECK_THROWS_AS(relation_fits::fit_modulus({0.3, 0.5}, {1.0, 1.1}, 0.0013),
                  std::invalid_argument);
  CHECK_THROWS_AS(relation_fits::fit_poisson({0.3, 0.5, 0.7}, {0.2, 0.2}), std::invalid_argument);
  CHECK_THROWS_AS(relation_fits::fit_tensile({1.0}, {std::nan("")}, 0.0013), std::invalid_argument);
  CHECK_THROWS_AS(relation_fits::fit_compressive({-3.0, -3.0}, {1e-3, 2e-3}),
                  std::invalid_argument);
}

TEST_CASE("calibrated coefficient sets: files load, chain supports [0, 12] ka, round trip to "
          "machine precision") {
  for (const std::string& file :
       {calibrated_file, calibrated_file_10k, calibrated_file_10k_rhyolite}) {
    CAPTURE(file);
    const lw::macro_micro_coefficients c = lw::load_coefficients(file);
    CHECK(c.name.rfind("lithodem-", 0) == 0);
    // A set fitted on lithodem's DEM differs from the paper's: the E/kn relation is about 2.5 x
    // the paper's at ks/kn = 0.7 (docs/weathering.md, section 10).
    const lw::macro_micro_relations rc(c), rp(lw::paper::coefficients());
    CHECK(rc.elastic_modulus(1.0, 0.7) > 1.5 * rp.elastic_modulus(1.0, 0.7));
    for (const lw::unweathered_rock& rock :
         {lw::basalt_unweathered(), lw::rhyolite_unweathered()}) {
      const lw::weathering_chain chain(lw::paper::macro_laws(), rc, rock);
      CHECK(chain.supported_range().lo == 0.0);
      CHECK(units::to_ka(chain.supported_range().hi) == doctest::Approx(12.0).epsilon(1e-15));
      double worst = 0;
      const double t_hi = chain.supported_range().hi;
      for (int i = 0; i <= 2400; ++i) {
        const double t = t_hi * i / 2400.0;
        const lw::jiang_micro_parameters m = chain.micro(t);
        REQUIRE(m.kn > 0);
        REQUIRE(m.ks > 0);
        REQUIRE(m.rc > m.rt);
        const lw::macro_properties a = chain.macro(t), b = chain.macro_from_micro(m);
        worst = std::max({worst, rel(b.E, a.E), rel(b.nu, a.nu), rel(b.sigma_c, a.sigma_c),
                          rel(b.sigma_t, a.sigma_t)});
      }
      CHECK(worst <= 8 * eps);
      CHECK_THROWS_AS(chain.micro(units::from_ka(12.5)), lw::out_of_range_error);
    }
  }
}
