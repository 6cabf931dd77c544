// The quasi-static verdict of a lab test (lab/quasi_static.hpp) on constructed records: a
// slow, balanced test passes every check; a fast, unbalanced one fails the checks it should,
// with the indicators equal to their closed forms; quasi_static_rate() inverts the transit
// count; bad input is refused naming the parameter.
#include <doctest/doctest.h>

#include <lithodem/lithodem.hpp>

#include <cmath>
#include <string>
#include <vector>

using namespace lithodem;

namespace {

// A record loaded at \p rate (1/s): stress E eps up to the peak at strain ep (n_pre records),
// then a linear drop to 70 % over n_post records; record k at time eps_k / rate. The ends
// differ by +-imbalance/2 of their mean.
std::vector<lab::test_record> record(double E, double ep, double rate, double imbalance,
                                     std::size_t n_pre = 200, std::size_t n_post = 20) {
  std::vector<lab::test_record> r;
  const double de = ep / static_cast<double>(n_pre);
  for (std::size_t k = 0; k <= n_pre + n_post; ++k) {
    lab::test_record x;
    x.step = 10 * k;
    x.axial_strain = de * static_cast<double>(k);
    x.time = x.axial_strain / rate;
    const double f =
        k <= n_pre ? 1.0 : 1.0 - 0.3 * static_cast<double>(k - n_pre) / static_cast<double>(n_post);
    x.axial_stress = E * std::min(x.axial_strain, ep) * f;
    x.stress_bottom = (1 + 0.5 * imbalance) * x.axial_stress;
    x.stress_top = (1 - 0.5 * imbalance) * x.axial_stress;
    r.push_back(x);
  }
  return r;
}

lab::test_setup setup(double rate) {
  lab::test_setup s;
  s.length = 0.06;            // m, a 2,000-disc sample's height
  s.width = 0.03;             // m
  s.strain_rate = rate;       // 1/s
  s.mean_diameter = 6e-4;     // m
  s.inertial_density = 2700;  // kg/m^3
  return s;
}

constexpr double E = 50e9, ep = 4e-3;

}  // namespace

TEST_CASE("judge_quasi_static: a slow balanced test passes, indicators in closed form") {
  const double rate = 1.0;
  const auto r = record(E, ep, rate, 1e-3);
  const lab::quasi_static_report q = lab::judge_quasi_static(r, setup(rate));
  const double c = std::sqrt(E / 2700.0);  // m/s, ~4300
  const double t_wave = 0.06 / c, t_peak = ep / rate;
  CHECK(q.secant_modulus == doctest::Approx(E).epsilon(1e-12));
  CHECK(q.wave_speed == doctest::Approx(c).epsilon(1e-12));
  CHECK(q.transit_time == doctest::Approx(t_wave).epsilon(1e-12));
  CHECK(q.time_to_peak == doctest::Approx(t_peak).epsilon(1e-12));
  CHECK(q.transits_to_peak == doctest::Approx(t_peak / t_wave).epsilon(1e-12));  // ~287
  CHECK(q.transit_strain == doctest::Approx(rate * t_wave).epsilon(1e-12));
  // (1.0005 - 0.9995) / 1 on every record above 10 % of the peak.
  CHECK(q.max_force_imbalance == doctest::Approx(1e-3).epsilon(1e-9));
  CHECK(q.mean_force_imbalance == doctest::Approx(1e-3).epsilon(1e-9));
  CHECK(q.force_imbalance_at_peak == doctest::Approx(1e-3).epsilon(1e-9));
  CHECK(q.inertial_number ==
        doctest::Approx(rate * 6e-4 * std::sqrt(2700.0 / (0.5 * E * ep))).epsilon(1e-12));
  CHECK(q.quasi_static);
  CHECK(q.failed.empty());
}

TEST_CASE("judge_quasi_static: a fast unbalanced test fails, naming the checks") {
  // 200 /s: the peak comes after ~1.4 transits; ends 12 % apart.
  const double rate = 200.0;
  const auto r = record(E, ep, rate, 0.12);
  const lab::quasi_static_report q = lab::judge_quasi_static(r, setup(rate));
  CHECK(q.transits_to_peak < 2);
  CHECK(q.max_force_imbalance == doctest::Approx(0.12).epsilon(1e-9));
  CHECK_FALSE(q.quasi_static);
  CHECK(q.failed.find("transits_to_peak") != std::string::npos);
  CHECK(q.failed.find("max_force_imbalance") != std::string::npos);
  CHECK(q.failed.find("mean_force_imbalance") != std::string::npos);
  // The inertial number is 200 times the slow test's, still far below 1e-3 on these scales:
  // it does not see this test (the reason the transit check exists).
  CHECK(q.failed.find("inertial_number") == std::string::npos);

  // Balanced but fast: only the transit check fails.
  const lab::quasi_static_report b = lab::judge_quasi_static(record(E, ep, rate, 0.0), setup(rate));
  CHECK_FALSE(b.quasi_static);
  CHECK(b.failed == "transits_to_peak");
  // Slow but unbalanced on average (a one-sided sample): only the imbalance checks fail.
  const lab::quasi_static_report u = lab::judge_quasi_static(record(E, ep, 1.0, 0.03), setup(1.0));
  CHECK(u.failed == "mean_force_imbalance");
}

TEST_CASE("judge_quasi_static: a transient spike counts in the maximum, not much in the mean") {
  auto r = record(E, ep, 1.0, 0.0);
  r[100].stress_bottom *= 1.1;  // one record 20 % apart (a wave at one instant)
  r[100].stress_top *= 0.9;
  const lab::quasi_static_report q = lab::judge_quasi_static(r, setup(1.0));
  CHECK(q.max_force_imbalance == doctest::Approx(0.2).epsilon(1e-9));
  // One of the 181 records above 10 % of the peak.
  CHECK(q.mean_force_imbalance == doctest::Approx(0.2 / 181).epsilon(1e-9));
  CHECK(q.failed == "max_force_imbalance");
}

TEST_CASE("quasi_static_criteria_for: compression needs more transits than tension") {
  const lab::quasi_static_criteria c = lab::quasi_static_criteria_for("uniaxial_compression");
  const lab::quasi_static_criteria t = lab::quasi_static_criteria_for("direct_tension");
  CHECK(c.min_transits_to_peak > t.min_transits_to_peak);
  // A record with ~100 transits before the peak: tension's criteria pass, compression's fail.
  const double rate = 2.87;  // 1/s: ~287 transits at 1 /s
  const auto r = record(E, ep, rate, 0.0);
  CHECK(lab::judge_quasi_static(r, setup(rate), t).quasi_static);
  CHECK(lab::judge_quasi_static(r, setup(rate), c).failed == "transits_to_peak");
  CHECK_THROWS_WITH_AS(lab::quasi_static_criteria_for("shear"), doctest::Contains("shear"),
                       invalid_parameter);
}

TEST_CASE("judge_quasi_static: a record without a peak is not quasi-static") {
  std::vector<lab::test_record> r(5);
  for (std::size_t k = 0; k < r.size(); ++k) r[k].time = 1e-6 * static_cast<double>(k);
  const lab::quasi_static_report q = lab::judge_quasi_static(r, setup(1.0));
  CHECK_FALSE(q.quasi_static);
  CHECK(q.failed.find("no peak") != std::string::npos);
}

TEST_CASE("quasi_static_rate: the rate at which the peak comes after the required transits") {
  const double c = lab::bar_wave_speed(E, 2700.0);
  const double rate = lab::quasi_static_rate(0.06, c, ep, 40.0);
  CHECK(rate == doctest::Approx(ep * c / (40.0 * 0.06)).epsilon(1e-12));
  const lab::quasi_static_report q = lab::judge_quasi_static(record(E, ep, rate, 0.0), setup(rate));
  CHECK(q.transits_to_peak == doctest::Approx(40.0).epsilon(1e-9));
  // Twice the length: half the rate.
  CHECK(lab::quasi_static_rate(0.12, c, ep, 40.0) == doctest::Approx(0.5 * rate).epsilon(1e-12));
  CHECK(lab::bar_wave_speed(0.0, 2700.0) == 0.0);
}

TEST_CASE("quasi_static_rate_from: the rate that just meets the criteria, from the indicators") {
  // 200 /s, ends 12 % apart: N ~ 1.4 (limit 150), mean imbalance 0.12 (limit 1.5e-3).
  const double rate = 200.0;
  const auto q = lab::judge_quasi_static(record(E, ep, rate, 0.12), setup(rate));
  const lab::quasi_static_criteria c;
  const double by_transits = rate * q.transits_to_peak / c.min_transits_to_peak;
  const double by_imbalance = rate * c.mean_force_imbalance / q.mean_force_imbalance;
  CHECK(lab::quasi_static_rate_from(q, setup(rate), c) ==
        doctest::Approx(std::min(by_transits, by_imbalance)).epsilon(1e-12));
  // Balanced: the transits decide, and a record at that rate has exactly N_min transits.
  const auto b = lab::judge_quasi_static(record(E, ep, rate, 0.0), setup(rate));
  const double slow = lab::quasi_static_rate_from(b, setup(rate), c);
  const auto at = lab::judge_quasi_static(record(E, ep, slow, 0.0), setup(slow));
  CHECK(at.transits_to_peak == doctest::Approx(c.min_transits_to_peak).epsilon(1e-9));
  CHECK(at.quasi_static);
  CHECK(lab::quasi_static_rate_from(lab::quasi_static_report{}, setup(rate), c) == 0.0);
}

TEST_CASE("judge_quasi_static and quasi_static_rate refuse bad input naming it") {
  CHECK_THROWS_AS(lab::judge_quasi_static({}, setup(1.0)), invalid_parameter);
  lab::quasi_static_criteria bad;
  bad.inertial_number = 0;
  CHECK_THROWS_WITH_AS(lab::judge_quasi_static(record(E, ep, 1.0, 0.0), setup(1.0), bad),
                       doctest::Contains("quasi_static_criteria.inertial_number"),
                       invalid_parameter);
  CHECK_THROWS_WITH_AS(lab::quasi_static_rate(-1.0, 4000.0, ep),
                       doctest::Contains("quasi_static_rate.length"), invalid_parameter);
  CHECK_THROWS_WITH_AS(lab::quasi_static_rate(0.06, 4000.0, 0.0),
                       doctest::Contains("quasi_static_rate.strain_at_peak"), invalid_parameter);
}
