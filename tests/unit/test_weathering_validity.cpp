// Supported range of the weathering chain: every out-of-range case raises an error that names
// the law and the supported range, and the range ends exactly where the analytic algebra says.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <lithodem/core/units.hpp>
#include <lithodem/weathering/datasets.hpp>
#include <lithodem/weathering/micro_laws.hpp>
#include <string>

using namespace lithodem;
using namespace lithodem::weathering;
using units::from_ka;
using units::to_ka;

namespace {

/// The paper's laws with their validity stretched to 100 ka, as a user's own law set might be:
/// the micro conditions, not (1)-(4), then end the range.
macro_law_set wide_laws() {
  const auto wide = time_range::in_ka(0, 100);
  return {exponential_decay_law("wide (1)", 0.0404 / units::ka, wide),
          exponential_decay_law("wide (2)", 0.0643 / units::ka, wide),
          exponential_decay_law("wide (3)", 0.066 / units::ka, wide),
          linear_law("wide (4)", 0.19, 5.83e-3 / units::ka, wide)};
}

/// Time (ka) at which ks/kn of the derived (12) equals r: (0.59 - s t)/(0.8376 + 3.8 s t) = r.
double time_of_ratio_ka(double r) {
  const double s = 5.83e-3;
  return (0.59 - 0.8376 * r) / (s * (1.0 + 3.8 * r));
}

template <class F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return {};
}

}  // namespace

TEST_CASE("paper chain: t beyond 12 ka is refused by Eq. (4)") {
  const auto chain = paper_chain(basalt_unweathered());
  CHECK(chain.range_limited_by().find("Eq. (4)") != std::string::npos);
  CHECK_NOTHROW(chain.micro(from_ka(12.0)));
  for (double tk : {12.0001, 13.0, 40.0, 1000.0}) {
    CAPTURE(tk);
    try {
      (void)chain.micro(from_ka(tk));
      FAIL("no error");
    } catch (const out_of_range_error& e) {
      CHECK(e.law().find("Eq. (4)") != std::string::npos);
      CHECK(to_ka(e.supported().hi) == doctest::Approx(12.0));
      CHECK(std::string(e.what()).find("[0, 12] ka") != std::string::npos);
      CHECK(e.time() == from_ka(tk));
    }
  }
}

TEST_CASE("paper chain: negative and non-finite times are refused") {
  const auto chain = paper_chain(basalt_unweathered());
  const std::string msg = message_of([&] { (void)chain.micro(from_ka(-0.5)); });
  CHECK(msg.find("Eq. (1)") != std::string::npos);
  CHECK(msg.find("-0.5 ka") != std::string::npos);
  CHECK(msg.find("the whole chain supports [0, 12] ka") != std::string::npos);
  CHECK_THROWS_AS(chain.micro(from_ka(-0.5)), out_of_range_error);
  CHECK_THROWS_AS(chain.micro(std::nan("")), invalid_parameter);
  CHECK_THROWS_AS(chain.micro(std::numeric_limits<double>::infinity()), invalid_parameter);
  CHECK_THROWS_AS(chain.macro(from_ka(12.5)), out_of_range_error);
  CHECK_THROWS_AS(chain.stiffness_ratio(from_ka(12.5)), out_of_range_error);
}

TEST_CASE("with wider laws the calibration range of Eq. (9) ends the range at 27.15 ka") {
  const weathering_chain chain(wide_laws(), macro_micro_relations(paper::coefficients()),
                               basalt_unweathered());
  const time_range r = chain.supported_range();
  // ks/kn falls to 0.3, the lower end of (9)'s calibration, at t = 27.149 ka.
  CHECK(to_ka(r.hi) == doctest::Approx(time_of_ratio_ka(0.3)).epsilon(1e-13));
  CHECK(to_ka(r.hi) == doctest::Approx(27.149).epsilon(1e-4));
  CHECK_FALSE(r.hi_open);
  CHECK(chain.range_limited_by().find("Eq. (9)") != std::string::npos);
  // The end is exact: ks/kn >= 0.3 at r.hi, and the next time is refused.
  CHECK(chain.stiffness_ratio(r.hi) >= 0.3);
  const double after = std::nextafter(r.hi, 2 * r.hi);
  CHECK_THROWS_AS(chain.micro(after), out_of_range_error);
  const std::string msg = message_of([&] { (void)chain.micro(from_ka(28.0)); });
  CHECK(msg.find("Eq. (9)") != std::string::npos);
  CHECK(msg.find("[0.3, 0.9]") != std::string::npos);
  CHECK(msg.find("[0, 27.1493] ka") != std::string::npos);
  // Beyond the pole as well: still named by the first law that fails, (9).
  CHECK(message_of([&] { (void)chain.micro(from_ka(30.5)); }).find("Eq. (9)") != std::string::npos);
}

TEST_CASE("with a calibration range reaching the pole, Eq. (13) ends the range before it") {
  auto c = paper::coefficients();
  c.name = "stretched";
  c.ratio_min = 0.1;
  const weathering_chain chain(wide_laws(), macro_micro_relations(c), basalt_unweathered());
  const time_range r = chain.supported_range();
  // kn's pole at ks/kn = 0.277, t = 29.915 ka; the range is open there.
  CHECK(to_ka(r.hi) == doctest::Approx(time_of_ratio_ka(0.277)).epsilon(1e-13));
  CHECK(r.hi_open);
  CHECK(chain.range_limited_by().find("Eq. (13)") != std::string::npos);
  CHECK(chain.range_limited_by().find("pole at ks/kn = 0.277") != std::string::npos);
  // Just before the pole kn is finite, positive and huge; at and beyond it, an error.
  const double before = std::nextafter(r.hi, 0.0);
  const auto m = chain.micro(before);
  CHECK(std::isfinite(m.kn));
  CHECK(m.kn > 1e3 * chain.micro(0.0).kn);
  CHECK_THROWS_AS(chain.micro(r.hi), out_of_range_error);
  // Between the pole (29.92 ka) and the zero (ks/kn = 0.259, 31.7 ka) kn would be negative.
  const double t_neg = 0.5 * (time_of_ratio_ka(0.277) + time_of_ratio_ka(0.259));
  const std::string msg = message_of([&] { (void)chain.micro(from_ka(t_neg)); });
  CHECK(msg.find("Eq. (13)") != std::string::npos);
  CHECK(msg.find("29.9152) ka") != std::string::npos);
}

TEST_CASE("a calibration range that excludes the fresh rock starts the range later") {
  // ks/kn(0) = 0.704 lies above 0.5: with (9) calibrated on [0.3, 0.5] the chain holds only
  // once ks/kn has fallen to 0.5, at 10.126 ka.
  auto c = paper::coefficients();
  c.name = "narrow";
  c.ratio_max = 0.5;
  const weathering_chain chain(paper::macro_laws(), macro_micro_relations(c), basalt_unweathered());
  const time_range r = chain.supported_range();
  CHECK(to_ka(r.lo) == doctest::Approx(time_of_ratio_ka(0.5)).epsilon(1e-13));
  CHECK_FALSE(r.lo_open);
  CHECK(to_ka(r.hi) == doctest::Approx(12.0));
  CHECK(chain.stiffness_ratio(r.lo) <= 0.5);
  CHECK_THROWS_AS(chain.micro(std::nextafter(r.lo, 0.0)), out_of_range_error);
  const std::string msg = message_of([&] { (void)chain.micro(from_ka(5.0)); });
  CHECK(msg.find("Eq. (9)") != std::string::npos);
  CHECK(msg.find("[10.126, 12] ka") != std::string::npos);
  // Inside, the round trip is exact.
  for (double tk : {10.2, 11.0, 12.0}) {
    const auto m = chain.micro(from_ka(tk));
    const auto back = chain.macro_from_micro(m);
    CHECK(back.nu == doctest::Approx(chain.macro(from_ka(tk)).nu).epsilon(1e-15));
  }
}

TEST_CASE("a nu law that starts with ks/kn <= 0 supports no time at all (Eq. (12))") {
  auto laws = paper::macro_laws();
  laws.poisson_ratio =
      linear_law("nu above a_nu", 0.80, 1e-3 / units::ka, time_range::in_ka(0, 12));
  const weathering_chain chain(laws, macro_micro_relations(paper::coefficients()),
                               basalt_unweathered());
  CHECK(chain.supported_range().empty());
  CHECK(chain.range_limited_by().find("Eq. (12)") != std::string::npos);
  CHECK_THROWS_WITH_AS(chain.micro(0.0), doctest::Contains("Eq. (12)"), out_of_range_error);
}

TEST_CASE("a rock whose Rt/Rc underflows is refused by Eq. (14)") {
  // sigma_c0/sigma_t0 = 600: ln(Rt/Rc) = 6.826 - 1.4987 x 600 < -745, Rc would be infinite.
  const unweathered_rock rock{600e6, 1e6, 50e9};
  const auto chain = paper_chain(rock);
  CHECK(chain.supported_range().empty());
  CHECK_THROWS_WITH_AS(chain.micro(0.0), doctest::Contains("Eq. (14)"), out_of_range_error);
}

TEST_CASE("a strength law without a common validity range is refused") {
  auto laws = paper::macro_laws();
  laws.compressive_strength =
      exponential_decay_law("late (1)", 0.04 / units::ka, time_range::in_ka(20, 30));
  const weathering_chain chain(laws, macro_micro_relations(paper::coefficients()),
                               basalt_unweathered());
  CHECK(chain.supported_range().empty());
  CHECK_THROWS_WITH_AS(chain.micro(from_ka(5)), doctest::Contains("late (1)"), out_of_range_error);
}

TEST_CASE("bad coefficient sets and rocks are refused by name") {
  auto c = paper::coefficients();
  c.d50 = -1.0;
  CHECK_THROWS_WITH_AS(macro_micro_relations{c}, doctest::Contains("d50"), invalid_parameter);
  c = paper::coefficients();
  c.ratio_max = 0.2;
  CHECK_THROWS_WITH_AS(macro_micro_relations{c}, doctest::Contains("ratio_min"), invalid_parameter);
  c = paper::coefficients();
  c.compressive_k1 = 0.0;
  CHECK_THROWS_WITH_AS(macro_micro_relations{c}, doctest::Contains("compressive_k1"),
                       invalid_parameter);
  macro_micro_coefficients unset;
  unset.name = "empty";
  CHECK_THROWS_WITH_AS(macro_micro_relations{unset}, doctest::Contains("[empty].d50"),
                       invalid_parameter);
  CHECK_THROWS_WITH_AS(paper_chain(unweathered_rock{1e6, 1e5, -1.0}), doctest::Contains("E0"),
                       invalid_parameter);
  jiang_fixed_parameters f;
  f.density = 0.0;
  CHECK_THROWS_WITH_AS(weathering_chain(paper::macro_laws(),
                                        macro_micro_relations(paper::coefficients()),
                                        basalt_unweathered(), f),
                       doctest::Contains("density"), invalid_parameter);
}

TEST_CASE("coefficient sets the bond law could not use are refused, naming the coefficient") {
  // A negative slope of Eq. (9) inverts the strength ratio (Rt/Rc > 1 from Eq. (14)).
  auto c = paper::coefficients();
  c.compressive_k1 = -c.compressive_k1;
  const std::string k1 = message_of([&] { macro_micro_relations{c}; });
  CHECK(k1.find("compressive_k1") != std::string::npos);
  CHECK(k1.find("> 0") != std::string::npos);
  // A modulus factor in the wrong units (here 1e300) would give kn ~ 1e-293 N/m.
  c = paper::coefficients();
  c.modulus_c = 1e300;
  const std::string ce = message_of([&] { macro_micro_relations{c}; });
  CHECK(ce.find("modulus_c/d50") != std::string::npos);
  CHECK(ce.find("7.692307692307693e+302") != std::string::npos);
  CHECK(ce.find(", 1000000]") != std::string::npos);
  // The edges of the scale window: the paper's c_E/d50 = 0.461 /m passes, 1e7 /m does not.
  c = paper::coefficients();
  c.modulus_c = 1e6 * c.d50 * (1 - 1e-12);
  CHECK_NOTHROW(macro_micro_relations{c});
  c.modulus_c = 1e7 * c.d50;
  CHECK_THROWS_AS(macro_micro_relations{c}, invalid_parameter);
  c = paper::coefficients();
  c.tensile_c = 1e12;
  const std::string ct = message_of([&] { macro_micro_relations{c}; });
  CHECK(ct.find("tensile_c") != std::string::npos);
}

TEST_CASE("a chain that asks for Rt >= Rc supports no time and names Eq. (14)") {
  // sigma_c/sigma_t = c_t (k_0 - k_1 ln rho): with k_0 = 5e-3 the basalt's ratio 6.29 needs
  // ln rho = (k_0 - 6.29/c_t)/k_1 = 3.4 at t = 0, so Rt/Rc ~ 30.
  auto c = paper::coefficients();
  c.compressive_k0 = 5e-3;
  const weathering_chain chain(paper::macro_laws(), macro_micro_relations(c), basalt_unweathered());
  CHECK(chain.supported_range().empty());
  const std::string m = message_of([&] { (void)chain.micro(0.0); });
  CHECK(m.find("Eq. (14)") != std::string::npos);
  CHECK(m.find("must be < 1") != std::string::npos);
  CHECK(m.find("compressive_k0") != std::string::npos);
  // The paper's own set keeps Rt < Rc over its whole supported range.
  const auto paper = paper_chain(basalt_unweathered());
  for (double t_ka : {0.0, 6.0, 12.0}) {
    const auto mp = paper.micro(from_ka(t_ka));
    CHECK(mp.rt < mp.rc);
  }
}

TEST_CASE("a subnormal stiffness from Eq. (13) ends the supported range") {
  // E0 = 1e-310 Pa passes the rock's own checks but gives kn ~ 2e-310 N/m: subnormal.
  const weathering_chain chain(paper::macro_laws(), macro_micro_relations(paper::coefficients()),
                               unweathered_rock{172.6e6, 27.46e6, 1e-310});
  CHECK(chain.supported_range().empty());
  const std::string m = message_of([&] { (void)chain.micro(0.0); });
  CHECK(m.find("normal doubles") != std::string::npos);
}

TEST_CASE("time_range arithmetic") {
  const auto a = time_range::in_ka(0, 12);
  const time_range b{from_ka(5), from_ka(30), true};
  const auto c = a.intersect(b);
  CHECK(to_ka(c.lo) == doctest::Approx(5.0));
  CHECK(to_ka(c.hi) == doctest::Approx(12.0));
  CHECK_FALSE(c.hi_open);
  CHECK(b.contains(from_ka(29.9)));
  CHECK_FALSE(b.contains(from_ka(30)));
  CHECK(time_range{1.0, 1.0, false}.contains(1.0));
  CHECK(time_range{1.0, 1.0, true}.empty());
  CHECK(time_range{1.0, 1.0, false, true}.empty());
  const time_range open_lo{from_ka(2), from_ka(4), false, true};
  CHECK_FALSE(open_lo.contains(from_ka(2)));
  CHECK(open_lo.contains(from_ka(4)));
  CHECK(open_lo.to_string_ka() == "(2, 4] ka");
  CHECK(a.intersect(open_lo).lo_open);
  CHECK(to_ka(a.intersect(open_lo).hi) == doctest::Approx(4.0));
  CHECK(a.to_string_ka() == "[0, 12] ka");
  CHECK(b.to_string_ka() == "[5, 30) ka");
}
