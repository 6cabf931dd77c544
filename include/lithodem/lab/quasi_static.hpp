/// \file quasi_static.hpp
/// \brief Whether a laboratory test was quasi-static, judged from its own record (without
/// running it twice), and the loading rate that a sample needs to be loaded quasi-statically.
///
/// A test is quasi-static when its result no longer depends on the loading rate: halving the
/// rate moves E and nu by less than 0.5 % and the strength by less than 1 % (issue 16). A test
/// cannot see its own half-rate twin, so it is judged by indicators that track that
/// convergence (measured in docs/speed-accuracy.md, "Quasi-static indicators"):
///
/// - **End-force balance.** |sigma_bottom - sigma_top| / |mean| on the pre-peak records at or
///   above fit_range::low x peak: the largest value, the mean over those records and the value
///   at the peak. Both ends move in lithodem's tests, so the two end forces stay balanced even
///   while a stress wave runs through the sample; the balance catches a sample whose ends
///   disagree (a weak sample, a sudden start), not the wave itself.
/// - **Inertial number** I = eps_dot d sqrt(rho / p) at the peak (GDR MiDi 2004, Eur. Phys. J.
///   E 14, 341, eq. 1), d the mean particle diameter, rho the inertial density, p = sigma_peak
///   / 2. It is built on the particle size and does not grow with the sample.
/// - **Wave transits to the peak** N = t_peak / t_wave: the loading time from the first record
///   to the peak over the time a longitudinal wave needs to cross the sample once,
///   t_wave = L / c. c = sqrt(E / rho) is the speed of a longitudinal wave in a thin bar with
///   free sides (Graff 1975, Wave Motion in Elastic Solids, section 2.1, the rod equation
///   c_0^2 = E / rho), with E the secant modulus sigma_peak / eps_peak of the test itself (a
///   lower bound of the tangent modulus, so c and N are on the low, safe side) and rho the
///   inertial density of the particles (density scaling included: scaling the masses by f
///   slows the wave by sqrt(f)). A test whose peak comes after few transits sees the stress
///   rise in steps as each wave front arrives (docs/lab-tests.md). Equivalent form: the strain
///   applied during one transit, eps_dot L / c, is eps_peak / N.
///
/// The verdict requires all checks of quasi_static_criteria; its defaults are set where the
/// 2,000-disc study converged (docs/speed-accuracy.md); they are not yet established at 10,000
/// and 40,000 discs.
#ifndef LITHODEM_LAB_QUASI_STATIC_HPP
#define LITHODEM_LAB_QUASI_STATIC_HPP

#include <lithodem/core/error.hpp>
#include <lithodem/lab/measurements.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

namespace lithodem::lab {

/// Limits of the quasi-static verdict (see the file comment for each indicator).
struct quasi_static_criteria {
  double max_force_imbalance = 0.05;     ///< largest pre-peak end-force imbalance, >= 0 (-)
  double mean_force_imbalance = 1.5e-3;  ///< mean pre-peak end-force imbalance, >= 0 (-)
  double inertial_number = 1e-3;         ///< largest inertial number at the peak, > 0 (-)
  double min_transits_to_peak = 150;     ///< fewest wave transits before the peak, >= 0 (-)

  /// \throws invalid_parameter naming the bad field.
  void validate() const {
    check::non_negative("quasi_static_criteria.max_force_imbalance", max_force_imbalance);
    check::non_negative("quasi_static_criteria.mean_force_imbalance", mean_force_imbalance);
    check::positive("quasi_static_criteria.inertial_number", inertial_number);
    check::non_negative("quasi_static_criteria.min_transits_to_peak", min_transits_to_peak);
  }
};

/// The criteria of uniaxial compression (the defaults): its strength needs the most transits
/// (2,000-disc study, docs/speed-accuracy.md: 2.2 % between 100 and 190 transits).
inline quasi_static_criteria compression_quasi_static_criteria() { return {}; }

/// The criteria of direct tension: its peak comes at a quarter of the compression strain and
/// converged after fewer transits (2,000-disc study: E 0.01 %, strength 0.5 % at 63 transits;
/// E 0.9 %, strength 1.1 % at 32).
inline quasi_static_criteria tension_quasi_static_criteria() {
  quasi_static_criteria c;
  c.min_transits_to_peak = 60;
  return c;
}

/// The criteria of the test named \p test_name ("uniaxial_compression" or "direct_tension",
/// the tests' test_name). \throws invalid_parameter for another name.
inline quasi_static_criteria quasi_static_criteria_for(std::string_view test_name) {
  if (test_name == "uniaxial_compression") return compression_quasi_static_criteria();
  if (test_name == "direct_tension") return tension_quasi_static_criteria();
  throw invalid_parameter("quasi_static_criteria_for: test_name '" + std::string(test_name) + "'",
                          0, "uniaxial_compression or direct_tension");
}

/// The indicators of a test and the verdict.
struct quasi_static_report {
  double max_force_imbalance = 0;      ///< largest pre-peak end-force imbalance (-)
  double mean_force_imbalance = 0;     ///< mean pre-peak end-force imbalance (-)
  double force_imbalance_at_peak = 0;  ///< end-force imbalance at the peak record (-)
  double inertial_number = 0;          ///< at the peak (-)
  double secant_modulus = 0;           ///< sigma_peak / eps_peak (Pa); 0 without a peak
  double wave_speed = 0;               ///< sqrt(secant_modulus / rho) (m/s)
  double transit_time = 0;             ///< length / wave_speed (s)
  double time_to_peak = 0;             ///< loading time from the first record to the peak (s)
  double transits_to_peak = 0;         ///< time_to_peak / transit_time (-)
  double transit_strain = 0;           ///< strain applied during one transit, eps_dot L / c (-)
  bool quasi_static = false;           ///< every check of the criteria holds
  std::string failed;  ///< the checks that failed, comma-separated (empty when quasi_static)
};

/// Speed of a longitudinal wave in a thin bar, c = sqrt(E / rho) (Graff 1975, section 2.1),
/// for modulus \p modulus (Pa) and density \p density (kg/m^3); 0 unless both are positive.
inline double bar_wave_speed(double modulus, double density) {
  if (!(modulus > 0) || !(density > 0)) return 0.0;
  return std::sqrt(modulus / density);
}

/// Judges the test of record \p r (the first record at the start of loading), loaded as
/// \p setup says (length, strain_rate, mean_diameter, inertial_density), against \p criteria;
/// \p low_fraction is the stress fraction of the peak above which the end forces are compared
/// (the fit window's lower end). A record without a peak above zero stress is not
/// quasi-static ("no peak"). \throws invalid_parameter for an empty record or bad criteria.
inline quasi_static_report judge_quasi_static(const std::vector<test_record>& r,
                                              const test_setup& setup,
                                              const quasi_static_criteria& criteria = {},
                                              double low_fraction = 0.1) {
  criteria.validate();
  check::in_half_open("judge_quasi_static.low_fraction", low_fraction, 0.0, 1.0);
  if (r.empty()) throw invalid_parameter("judge_quasi_static: records", 0, ">= 1");
  quasi_static_report q;
  const peak_point p = find_peak(r);
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t k = 0; k <= p.index; ++k) {
    const double m = 0.5 * (r[k].stress_bottom + r[k].stress_top);
    if (!(r[k].axial_stress >= low_fraction * p.stress) || !(std::abs(m) > 0)) continue;
    const double f = std::abs(r[k].stress_bottom - r[k].stress_top) / std::abs(m);
    q.max_force_imbalance = std::max(q.max_force_imbalance, f);
    sum += f;
    ++n;
  }
  q.mean_force_imbalance = n > 0 ? sum / static_cast<double>(n) : 0.0;
  const test_record& pk = r[p.index];
  const double m = 0.5 * (pk.stress_bottom + pk.stress_top);
  q.force_imbalance_at_peak =
      std::abs(m) > 0 ? std::abs(pk.stress_bottom - pk.stress_top) / std::abs(m) : 0.0;
  q.inertial_number = inertial_number(setup.strain_rate, setup.mean_diameter,
                                      setup.inertial_density, 0.5 * p.stress);
  const bool has_peak = p.stress > 0 && p.strain > 0;
  if (has_peak) {
    q.secant_modulus = p.stress / p.strain;
    q.wave_speed = bar_wave_speed(q.secant_modulus, setup.inertial_density);
    q.time_to_peak = pk.time - r.front().time;
    if (q.wave_speed > 0 && setup.length > 0) {
      q.transit_time = setup.length / q.wave_speed;
      q.transits_to_peak = q.time_to_peak / q.transit_time;
      q.transit_strain = std::abs(setup.strain_rate) * q.transit_time;
    }
  }
  auto fail = [&](const char* what) {
    if (!q.failed.empty()) q.failed += ", ";
    q.failed += what;
  };
  if (!has_peak || !(q.transit_time > 0)) fail("no peak");
  if (!(q.max_force_imbalance <= criteria.max_force_imbalance)) fail("max_force_imbalance");
  if (!(q.mean_force_imbalance <= criteria.mean_force_imbalance)) fail("mean_force_imbalance");
  if (!(q.inertial_number <= criteria.inertial_number)) fail("inertial_number");
  if (!(q.transits_to_peak >= criteria.min_transits_to_peak)) fail("transits_to_peak");
  q.quasi_static = q.failed.empty();
  return q;
}

/// The largest strain rate (1/s) at which a sample of length \p length (m, between the loaded
/// ends) and wave speed \p wave_speed (m/s, bar_wave_speed() of its modulus and inertial
/// density) reaches a peak at strain \p strain_at_peak (-) after at least \p min_transits
/// wave transits: from N = t_peak / t_wave with t_peak = eps_peak / eps_dot and
/// t_wave = L / c, eps_dot = eps_peak c / (N L). The strain at the peak comes from an earlier
/// test of the rock (or its target strength over modulus). \throws invalid_parameter naming
/// the bad argument.
inline double quasi_static_rate(
    double length, double wave_speed, double strain_at_peak,
    double min_transits = quasi_static_criteria{}.min_transits_to_peak) {
  check::positive("quasi_static_rate.length", length);
  check::positive("quasi_static_rate.wave_speed", wave_speed);
  check::positive("quasi_static_rate.strain_at_peak", strain_at_peak);
  check::positive("quasi_static_rate.min_transits", min_transits);
  return strain_at_peak * wave_speed / (min_transits * length);
}

/// The rate (1/s) at which a test run at \p setup.strain_rate with indicators \p q would just
/// meet \p criteria: its rate times min(N / N_min, limit / mean imbalance), from N being
/// inversely proportional to the rate (above) and the mean imbalance about proportional to it
/// (measured: docs/speed-accuracy.md, 2,000 discs). An estimate: the strain at the peak and
/// the secant modulus move with the rate too, so the run at this rate is judged again. Above
/// the test's own rate when it passed with room. 0 when \p q has no transits.
inline double quasi_static_rate_from(const quasi_static_report& q, const test_setup& setup,
                                     const quasi_static_criteria& criteria = {}) {
  criteria.validate();
  if (!(q.transits_to_peak > 0) || !(setup.strain_rate > 0)) return 0.0;
  double f = criteria.min_transits_to_peak > 0 ? q.transits_to_peak / criteria.min_transits_to_peak
                                               : std::numeric_limits<double>::infinity();
  if (q.mean_force_imbalance > 0)
    f = std::min(f, criteria.mean_force_imbalance / q.mean_force_imbalance);
  return std::isfinite(f) ? f * setup.strain_rate : 0.0;
}

}  // namespace lithodem::lab

#endif
