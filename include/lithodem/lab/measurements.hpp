/// \file measurements.hpp
/// \brief What a laboratory test records and how it is evaluated: the stress-strain record,
/// Young's modulus and Poisson's ratio from the initial linear part, the peak, the post-peak
/// stop rule, the quasi-static checks and bond failures by mode against strain.
///
/// Definitions (the weathering paper, section 4.1; docs/lab-tests.md):
/// - Strains and stresses are positive in the loading sense of each test: compression
///   positive in uniaxial compression, extension positive in direct tension. The lateral
///   strain uses the same sign, so it is negative while the sample bulges (compression) or
///   contracts (tension), and Poisson's ratio is nu = -d eps_lat / d eps_ax in both tests.
/// - Axial stress: "computed from the unbalanced forces on top and bottom of the sample
///   averaged by the sample width": the mean of the two end forces (platens or grips) over
///   the width (the narrowest width for a direct-tension specimen).
/// - Axial strain: from the platen (grip) displacement over the initial distance between
///   them. A second, local measure (the gauge strain, lab/gauges.hpp) follows two bands of
///   particles inside the sample, as strain gauges on a laboratory specimen do: it excludes
///   the compliance of the platen contacts.
/// - E: "inferred from the slope of the initial linear segment of the stress-strain curve":
///   the least-squares slope of stress against axial strain over the records of the
///   pre-peak branch whose stress lies between fit_range::low and fit_range::high times the
///   peak stress (default 10 % to 50 %, where the curve of a bonded sample is straight: below
///   10 % the seating of the platens, above 50 % the first bond failures bend it).
/// - nu: "the ratio of the incremental lateral strain to the incremental axial strain": minus
///   the least-squares slope of lateral against axial strain over the same records.
/// - Peak: the largest axial stress recorded and the axial strain there.
/// - Bond failures: the bonds broken since the start of loading, by mode, at every record;
///   the failure rate is their number over the bonds intact at the start of loading (Fig. 15b:
///   tension against shear-rolling).
/// - Quasi-static checks: the force balance of the two ends, |sigma_a - sigma_b| over their
///   mean, on the pre-peak records above fit_range::low x peak, and the inertial number
///   I = eps_dot d sqrt(rho / p) (GDR MiDi 2004) at the peak, with d the mean particle
///   diameter, rho the inertial density (density scaling included) and p = sigma_peak / 2
///   the mean stress of a uniaxial 2D state.
#ifndef LITHODEM_LAB_MEASUREMENTS_HPP
#define LITHODEM_LAB_MEASUREMENTS_HPP

#include <lithodem/contact/pair.hpp>
#include <lithodem/core/error.hpp>
#include <lithodem/core/units.hpp>
#include <lithodem/io/csv.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

namespace lithodem::lab {

/// One recorded state of a loading test (SI; positive in the loading sense, see the file
/// comment).
struct test_record {
  std::uint64_t step = 0;                ///< step count of the scene
  double time = 0;                       ///< simulated time (s)
  double axial_strain = 0;               ///< from the platen (grip) displacement (-)
  double gauge_strain = 0;               ///< from the two gauge bands inside the sample (-)
  double lateral_strain = 0;             ///< from the sample's sides (-)
  double axial_stress = 0;               ///< mean of the two end stresses (Pa)
  double stress_bottom = 0;              ///< stress from the bottom platen or grip (Pa)
  double stress_top = 0;                 ///< stress from the top platen or grip (Pa)
  std::uint64_t broken_tension = 0;      ///< bonds broken in tension since loading began
  std::uint64_t broken_compression = 0;  ///< bonds broken in compression since loading began
  std::uint64_t broken_shear = 0;        ///< bonds broken in shear since loading began
  std::uint64_t broken_rolling = 0;      ///< bonds broken in rolling since loading began

  /// Bonds broken since loading began, all modes.
  std::uint64_t broken() const noexcept {
    return broken_tension + broken_compression + broken_shear + broken_rolling;
  }
};

/// The stress window of the elastic fit, as fractions of the peak stress.
struct fit_range {
  double low = 0.1;   ///< lower end / peak stress, [0, high)
  double high = 0.5;  ///< upper end / peak stress, (low, 1]

  /// \throws invalid_parameter naming the bad fraction.
  void validate() const {
    check::in_half_open("fit_range.low", low, 0.0, 1.0);
    check::in_closed("fit_range.high", high, 0.0, 1.0);
    check::less_than("fit_range.low", low, "fit_range.high", high);
  }
};

/// When a loading test stops.
struct stop_rule {
  /// Stop once the stress has fallen below this fraction of the peak after the peak, (0, 1).
  double post_peak_fraction = 0.7;
  /// The drop counts only if the peak is not among the first this many records (a transient
  /// at the start of loading is not a failure), >= 1.
  std::size_t min_records_before_peak = 10;
  /// Stop at this axial strain in any case (-), > 0.
  double max_strain = 0.02;
  /// Refuse a test whose loading to max_strain would take more steps than this, and stop one
  /// with an error that has taken this many (a time step that shrank far), >= 1.
  std::uint64_t max_steps = 1000000000;

  /// \throws invalid_parameter naming the bad field.
  void validate() const {
    check::in_open("stop_rule.post_peak_fraction", post_peak_fraction, 0.0, 1.0);
    if (min_records_before_peak < 1)
      throw invalid_parameter("stop_rule.min_records_before_peak", 0, ">= 1");
    check::positive("stop_rule.max_strain", max_strain);
    if (max_steps < 1) throw invalid_parameter("stop_rule.max_steps", 0, ">= 1");
  }
};

/// Why a loading test stopped.
enum class stop_reason : std::uint8_t {
  running = 0,     ///< not stopped yet
  post_peak_drop,  ///< the stress fell below post_peak_fraction x peak after the peak
  max_strain,      ///< stop_rule::max_strain reached
};

/// Lower-case name of a stop reason.
inline const char* to_string(stop_reason r) noexcept {
  switch (r) {
    case stop_reason::running: return "running";
    case stop_reason::post_peak_drop: return "post_peak_drop";
    case stop_reason::max_strain: return "max_strain";
  }
  return "unknown";
}

/// The peak of a record.
struct peak_point {
  std::size_t index = 0;  ///< record index
  double stress = 0;      ///< peak axial stress (Pa)
  double strain = 0;      ///< axial strain at the peak (-)
};

/// The largest axial stress of the records (the first one if several are equal).
/// \throws invalid_parameter for an empty record.
inline peak_point find_peak(const std::vector<test_record>& r) {
  if (r.empty()) throw invalid_parameter("records.size", 0, ">= 1");
  peak_point p;
  p.stress = r[0].axial_stress;
  p.strain = r[0].axial_strain;
  for (std::size_t k = 1; k < r.size(); ++k) {
    if (r[k].axial_stress > p.stress) {
      p = {k, r[k].axial_stress, r[k].axial_strain};
    }
  }
  return p;
}

/// Evaluates the stop rule on the records so far (call after each new record).
inline stop_reason check_stop(const std::vector<test_record>& r, const stop_rule& rule) {
  if (r.empty()) return stop_reason::running;
  const test_record& last = r.back();
  if (last.axial_strain >= rule.max_strain) return stop_reason::max_strain;
  const peak_point p = find_peak(r);
  if (p.index >= rule.min_records_before_peak && p.index + 1 < r.size() && p.stress > 0 &&
      last.axial_stress < rule.post_peak_fraction * p.stress)
    return stop_reason::post_peak_drop;
  return stop_reason::running;
}

/// Least-squares straight line y = intercept + slope x.
struct line_fit {
  double slope = 0;        ///< dy/dx
  double intercept = 0;    ///< y at x = 0
  double r_squared = 0;    ///< coefficient of determination (1 for collinear points)
  std::size_t points = 0;  ///< number of points used
};

/// Fits a line to (x[k], y[k]). \throws invalid_parameter for fewer than two points, sizes
/// that differ or x values that are all equal.
inline line_fit fit_line(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.size() != y.size())
    throw invalid_parameter("fit_line.y.size", static_cast<double>(y.size()),
                            "equal to x.size() (" + std::to_string(x.size()) + ")");
  if (x.size() < 2)
    throw invalid_parameter("fit_line.points", static_cast<double>(x.size()), ">= 2");
  const double n = static_cast<double>(x.size());
  double mx = 0, my = 0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    mx += x[k];
    my += y[k];
  }
  mx /= n;
  my /= n;
  double sxx = 0, sxy = 0, syy = 0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    sxx += (x[k] - mx) * (x[k] - mx);
    sxy += (x[k] - mx) * (y[k] - my);
    syy += (y[k] - my) * (y[k] - my);
  }
  if (!(sxx > 0)) throw invalid_parameter("fit_line.x spread", sxx, "> 0 (the x values differ)");
  line_fit f;
  f.slope = sxy / sxx;
  f.intercept = my - f.slope * mx;
  f.r_squared = syy > 0 ? sxy * sxy / (sxx * syy) : 1.0;
  f.points = x.size();
  return f;
}

/// Elastic constants from the initial linear part of the curve.
struct elastic_fit {
  double E = 0;                ///< Young's modulus from the axial (platen/grip) strain (Pa)
  double nu = 0;               ///< Poisson's ratio -d eps_lat / d eps_ax (-)
  double E_gauge = 0;          ///< Young's modulus from the gauge strain (Pa)
  double nu_gauge = 0;         ///< Poisson's ratio -d eps_lat / d eps_gauge (-)
  double r_squared = 0;        ///< of the stress-axial strain line
  double r_squared_gauge = 0;  ///< of the stress-gauge strain line
  std::size_t first = 0;       ///< first record of the fit
  std::size_t last = 0;        ///< last record of the fit
  double stress_low = 0;       ///< stress at the first record (Pa)
  double stress_high = 0;      ///< stress at the last record (Pa)
  std::size_t points = 0;      ///< records used
};

/// E and nu over the records of the pre-peak branch with stress in [low, high] x peak: from
/// the first record at or above the lower bound to the last record before the peak at or
/// below the upper bound. \throws invalid_parameter if fewer than three records fall in
/// the window (record more densely, or widen the range).
inline elastic_fit fit_elastic(const std::vector<test_record>& r, const fit_range& range = {}) {
  range.validate();
  const peak_point p = find_peak(r);
  const double lo = range.low * p.stress, hi = range.high * p.stress;
  std::size_t first = p.index + 1;
  for (std::size_t k = 0; k <= p.index; ++k) {
    if (r[k].axial_stress >= lo) {
      first = k;
      break;
    }
  }
  std::size_t last = first;
  bool found = false;
  for (std::size_t k = first; k <= p.index && first <= p.index; ++k) {
    if (r[k].axial_stress <= hi) {
      last = k;
      found = true;
    }
  }
  const std::size_t count = found ? last - first + 1 : 0;
  if (count < 3)
    throw invalid_parameter("fit_elastic: records in the fit window", static_cast<double>(count),
                            ">= 3 (record the curve more densely or widen fit_range)");
  std::vector<double> s, ea, eg, el;
  for (std::size_t k = first; k <= last; ++k) {
    s.push_back(r[k].axial_stress);
    ea.push_back(r[k].axial_strain);
    eg.push_back(r[k].gauge_strain);
    el.push_back(r[k].lateral_strain);
  }
  elastic_fit f;
  const line_fit se = fit_line(ea, s);
  f.E = se.slope;
  f.r_squared = se.r_squared;
  f.nu = -fit_line(ea, el).slope;
  const line_fit sg = fit_line(eg, s);
  f.E_gauge = sg.slope;
  f.r_squared_gauge = sg.r_squared;
  f.nu_gauge = -fit_line(eg, el).slope;
  f.first = first;
  f.last = last;
  f.stress_low = r[first].axial_stress;
  f.stress_high = r[last].axial_stress;
  f.points = count;
  return f;
}

/// Force balance of the two ends: max |sigma_bottom - sigma_top| / |mean| over the pre-peak
/// records whose stress is at least low_fraction x peak (0 if there is none).
inline double max_force_imbalance(const std::vector<test_record>& r, double low_fraction = 0.1) {
  if (r.empty()) return 0;
  const peak_point p = find_peak(r);
  double worst = 0;
  for (std::size_t k = 0; k <= p.index; ++k) {
    const double m = 0.5 * (r[k].stress_bottom + r[k].stress_top);
    if (!(r[k].axial_stress >= low_fraction * p.stress) || !(std::abs(m) > 0)) continue;
    worst = std::max(worst, std::abs(r[k].stress_bottom - r[k].stress_top) / std::abs(m));
  }
  return worst;
}

/// Inertial number I = strain_rate d sqrt(rho / p) (GDR MiDi 2004) of a test at mean stress
/// p (Pa), mean particle diameter d (m) and inertial density rho (kg/m^3); infinity for
/// p <= 0.
inline double inertial_number(double strain_rate, double diameter, double density,
                              double mean_stress) {
  if (!(mean_stress > 0)) return std::numeric_limits<double>::infinity();
  return std::abs(strain_rate) * diameter * std::sqrt(density / mean_stress);
}

/// Limits of the quasi-static checks.
struct quasi_static_limits {
  double force_imbalance = 0.05;  ///< largest accepted end-force imbalance (-)
  double inertial_number = 1e-3;  ///< largest accepted inertial number (-)
};

/// The evaluation of a loading test.
struct test_summary {
  elastic_fit elastic;                         ///< E and nu (valid if elastic_ok)
  bool elastic_ok = false;                     ///< the fit window held enough records
  peak_point peak;                             ///< peak stress and strain
  double force_imbalance = 0;                  ///< max end-force imbalance before the peak (-)
  double force_imbalance_at_peak = 0;          ///< the imbalance at the peak record (-)
  double inertial_number = 0;                  ///< at the peak (-)
  bool quasi_static = false;                   ///< both checks within quasi_static_limits
  std::uint64_t bonds_at_start = 0;            ///< intact bonds when loading began
  std::uint64_t broken_tension = 0;            ///< bonds broken in tension during loading
  std::uint64_t broken_compression = 0;        ///< bonds broken in compression during loading
  std::uint64_t broken_shear = 0;              ///< bonds broken in shear during loading
  std::uint64_t broken_rolling = 0;            ///< bonds broken in rolling during loading
  stop_reason stopped = stop_reason::running;  ///< why the test stopped
};

/// Evaluates a record. \p strain_rate (1/s), \p diameter (mean particle diameter, m) and
/// \p density (inertial, kg/m^3) enter the inertial number.
inline test_summary summarize(const std::vector<test_record>& r, const fit_range& range,
                              const quasi_static_limits& limits, double strain_rate,
                              double diameter, double density, std::uint64_t bonds_at_start,
                              stop_reason stopped) {
  test_summary s;
  s.peak = find_peak(r);
  try {
    s.elastic = fit_elastic(r, range);
    s.elastic_ok = true;
  } catch (const invalid_parameter&) {
    s.elastic_ok = false;  // too few records in the window: reported, not fatal
  }
  s.force_imbalance = max_force_imbalance(r, range.low);
  const test_record& pk = r[s.peak.index];
  const double m = 0.5 * (pk.stress_bottom + pk.stress_top);
  s.force_imbalance_at_peak =
      std::abs(m) > 0 ? std::abs(pk.stress_bottom - pk.stress_top) / std::abs(m) : 0.0;
  s.inertial_number = inertial_number(strain_rate, diameter, density, 0.5 * s.peak.stress);
  s.quasi_static =
      s.force_imbalance <= limits.force_imbalance && s.inertial_number <= limits.inertial_number;
  s.bonds_at_start = bonds_at_start;
  s.broken_tension = r.back().broken_tension;
  s.broken_compression = r.back().broken_compression;
  s.broken_shear = r.back().broken_shear;
  s.broken_rolling = r.back().broken_rolling;
  s.stopped = stopped;
  return s;
}

/// How a loading test was set up and run (reported with its summary).
struct test_setup {
  double width = 0;                  ///< width the stress is taken over (m): sample or neck width
  double length = 0;                 ///< initial distance between the platens or grips (m)
  double strain_rate = 0;            ///< prescribed axial strain rate (1/s)
  double end_velocity = 0;           ///< speed of each platen or grip (m/s)
  double time_step = 0;              ///< time step when loading began (s)
  double mass_scale = 1;             ///< density-scaling factor of the scene (-)
  double mean_diameter = 0;          ///< mean particle diameter (m)
  double inertial_density = 0;       ///< mean particle density times the mass scale (kg/m^3)
  bool at_rest = false;              ///< the sample came to rest before loading
  std::uint64_t rest_steps = 0;      ///< steps taken to bring it to rest
  double rest_mechanical_ratio = 0;  ///< mechanical ratio when loading began
  std::uint64_t loading_steps = 0;   ///< steps of the loading so far

  /// Lists the members for lab/state_archive.hpp, which then writes the padding after
  /// at_rest as zeros (the same state gives the same bytes).
  template <class F>
  void archive_fields(F& f) const {
    f(width);
    f(length);
    f(strain_rate);
    f(end_velocity);
    f(time_step);
    f(mass_scale);
    f(mean_diameter);
    f(inertial_density);
    f(at_rest);
    f(rest_steps);
    f(rest_mechanical_ratio);
    f(loading_steps);
  }
};

/// Refuses a test whose loaded ends move by too little per step for the scene's scalar to
/// resolve. Positions are resolved to epsilon x |x|; an increment below half of that is
/// rounded away, and the lateral motion of the sides (about nu W / L of the ends' motion) is
/// ten times smaller than the ends'. In float, the paper's basalt at 5 /s (time step ~1e-8 s)
/// moves the platens of a 3 cm sample by about 1e-9 m per step, below the 3.5e-9 m to which
/// float resolves a coordinate of 3 cm: nu came out at 0.81 and E 43 % low without any other
/// symptom (docs/speed-accuracy.md). Required: the end
/// displacement per step at least 1000 x the resolution (lateral increments then carry a
/// rounding error below about 1 %).
/// \throws domain_error naming both numbers and what to change.
template <class Scalar>
void check_motion_resolution(double end_step, double coordinate, const char* test) {
  static_assert(std::is_floating_point_v<Scalar>);
  const double resolution =
      static_cast<double>(std::numeric_limits<Scalar>::epsilon()) * std::abs(coordinate);
  if (end_step >= 1000.0 * resolution) return;
  std::ostringstream os;
  os.precision(3);
  os << "lithodem: " << test << ": the loaded ends move " << end_step << " m per step, but "
     << (std::is_same_v<Scalar, float> ? "float" : "this scalar's") << " positions near "
     << coordinate << " m are resolved only to " << resolution
     << " m (required: a step >= 1000 x the resolution); use a double space (dim2), or move the "
        "sample to the origin";
  throw domain_error(os.str());
}

/// The farthest coordinate of a scene's detection domain from the origin (m).
template <class Sim>
double farthest_coordinate(const Sim& sim) {
  const auto& d = sim.domain();
  return std::max(static_cast<double>(d.lo.cwiseAbs().maxCoeff()),
                  static_cast<double>(d.hi.cwiseAbs().maxCoeff()));
}

/// Mean diameter (m), largest radius (m) and mean inertial density (kg/m^3, density
/// scaling included) of a 2D scene's particles.
struct particle_scales {
  double mean_diameter = 0;     ///< mean of 2 r (m)
  double max_radius = 0;        ///< largest radius (m)
  double inertial_density = 0;  ///< mean of mass_scale x mass / (pi r^2 x unit thickness)

  /// The scales of \p sim's particles. \throws invalid_parameter for an empty scene.
  template <class Sim>
  static particle_scales of(const Sim& sim) {
    static_assert(Sim::dim == 2, "particle_scales: 2D scenes");
    const auto& p = sim.particles();
    if (p.size() == 0) throw invalid_parameter("particle_scales: particles", 0, ">= 1");
    particle_scales s;
    for (std::size_t k = 0; k < p.size(); ++k) {
      const double r = static_cast<double>(p.radii()[k]);
      s.mean_diameter += 2 * r;
      s.max_radius = std::max(s.max_radius, r);
      s.inertial_density +=
          static_cast<double>(p.masses()[k]) / (std::numbers::pi * r * r * units::unit_thickness);
    }
    s.mean_diameter /= static_cast<double>(p.size());
    s.inertial_density *= static_cast<double>(p.mass_scale()) / static_cast<double>(p.size());
    return s;
  }
};

/// Bonds broken by mode since a baseline (the start of loading), from the scene's event log.
struct failure_counter {
  std::uint64_t base[5] = {0, 0, 0, 0, 0};  ///< counts of each failure_mode at the baseline
  std::uint64_t events = 0;                 ///< size of the event log at the baseline

  /// Takes the baseline now.
  template <class Sim>
  static failure_counter start(const Sim& sim) {
    failure_counter c;
    for (int m = 0; m < 5; ++m)
      c.base[m] = sim.events().count(static_cast<contact::failure_mode>(m));
    c.events = sim.events().size();
    return c;
  }
  /// Writes the counts since the baseline into \p r.
  template <class Sim>
  void fill(const Sim& sim, test_record& r) const {
    using contact::failure_mode;
    auto n = [&](failure_mode m) { return sim.events().count(m) - base[static_cast<int>(m)]; };
    r.broken_tension = n(failure_mode::tension);
    r.broken_compression = n(failure_mode::compression);
    r.broken_shear = n(failure_mode::shear);
    r.broken_rolling = n(failure_mode::rolling);
  }
};

/// Column names of write_records_csv().
inline std::vector<std::string> record_csv_columns() {
  return {"step",
          "time_s",
          "axial_strain",
          "gauge_strain",
          "lateral_strain",
          "axial_stress_Pa",
          "stress_bottom_Pa",
          "stress_top_Pa",
          "broken_tension",
          "broken_compression",
          "broken_shear",
          "broken_rolling",
          "tension_failure_rate",
          "shear_rolling_failure_rate"};
}

/// Writes one record as a row of \p w (columns of record_csv_columns(); the failure rates are
/// broken bonds over \p bonds_at_start). Rows streamed one by one and write_records_csv()
/// give the same bytes.
inline void write_record_row(io::csv_writer& w, const test_record& x,
                             std::uint64_t bonds_at_start) {
  const double b0 = bonds_at_start > 0 ? static_cast<double>(bonds_at_start) : 1.0;
  w.row({x.step, x.time, x.axial_strain, x.gauge_strain, x.lateral_strain, x.axial_stress,
         x.stress_bottom, x.stress_top, x.broken_tension, x.broken_compression, x.broken_shear,
         x.broken_rolling, static_cast<double>(x.broken_tension) / b0,
         static_cast<double>(x.broken_shear + x.broken_rolling) / b0});
}

/// Writes the record as CSV (columns of record_csv_columns(); strains dimensionless, the
/// failure rates are broken bonds over \p bonds_at_start).
/// \throws io_error if the file cannot be written.
inline void write_records_csv(const std::filesystem::path& path, const std::vector<test_record>& r,
                              std::uint64_t bonds_at_start) {
  io::csv_writer w(path, record_csv_columns());
  for (const auto& x : r) write_record_row(w, x, bonds_at_start);
  w.flush();
}

}  // namespace lithodem::lab

#endif
