// The DEM side of the weathering examples (examples/weathering_series, examples/calibrate):
// one bonded sample prepared once and reused for every parameter set, uniaxial compression
// and direct tension of that sample with a given set of Jiang bond micro-parameters, and the
// small numerical helpers both programs share (coefficient loading, SVG line plots).
//
// Why one sample serves every parameter set: the bonds are installed stress-free at the end
// of the consolidation (contact/jiang_bond.hpp: a bond state holds only its reference
// distance and its own shear force and moment, never a stiffness or a strength), so the bond
// network and the geometry are those of the packing, whatever kn, ks, Rt, Rc the test uses.
// The one trace of the preparation's law is the contact overlap under 529 kPa (about 1e-5 of
// a radius): loaded into a scene with another kn, those overlaps carry 529 kPa x kn/kn_prep,
// which the release of the lateral walls (compression) or the cut (tension) relaxes before
// loading, and which is three orders below the strengths measured. The sample is therefore
// prepared with the micro-parameters of the unweathered rock and loaded, from its checkpoint,
// into a fresh scene built with each parameter set's law (docs/weathering.md, section 10).
#ifndef LITHODEM_EXAMPLES_WEATHERING_DEM_HPP
#define LITHODEM_EXAMPLES_WEATHERING_DEM_HPP

#include "coefficient_json.hpp"
#include "lithodem_include.hpp"
#include "sweep.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <limits>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace weathering_dem {

using namespace lithodem;
namespace fs = std::filesystem;

/// The scene of the weathering examples: the Jiang bond (logarithmic envelope, elliptical
/// interaction, the defaults of docs/contact-laws.md), local damping 0.7.
using law_type = contact::jiang_bond<>;
using scene =
    simulation<dim2, detect::cell_grid, law_type, integrate::velocity_verlet, damping::local>;

/// Local damping coefficient of every run (Potyondy & Cundall 2004; the lab examples' default).
inline constexpr double local_damping = 0.7;

/// Seconds since \p t0.
inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// A coefficient set by name: "paper" or a file, key = value text (weathering/coefficient_file.hpp)
/// or JSON (examples/common/coefficient_json.hpp), as weathering_params reads them.
/// \throws io_error or invalid_parameter.
inline weathering::macro_micro_coefficients load_coefficient_set(const std::string& spec) {
  if (spec == "paper") return weathering::paper::coefficients();
  return examples::read_coefficient_file(spec);
}

/// The unweathered rock by name ("basalt": Table 2, BW0; "rhyolite": Table 1 maxima and the
/// documented default E0, or \p E0 if > 0). \throws invalid_parameter for another name.
inline weathering::unweathered_rock rock_by_name(const std::string& name, double E0 = 0.0) {
  weathering::unweathered_rock r;
  if (name == "basalt") r = weathering::basalt_unweathered();
  else if (name == "rhyolite") r = weathering::rhyolite_unweathered();
  else
    throw invalid_parameter("--rock '" + name + "'", std::numeric_limits<double>::quiet_NaN(),
                            "basalt or rhyolite");
  if (E0 > 0) r.E0 = E0;
  r.validate();
  return r;
}

/// Prepares the bonded sample of \p particles discs (the paper's PSD and aspect ratio,
/// lab::paper_sample) with micro-parameters \p m and saves it to \p path. Returns the
/// preparation time (s). The preparation's steps (\p verbose) and the line that describes the
/// sample go to \p log.
inline double prepare_sample(std::size_t particles, std::uint64_t seed,
                             const weathering::jiang_micro_parameters& m, const fs::path& path,
                             bool verbose, std::ostream& log = std::cout) {
  const auto t0 = std::chrono::steady_clock::now();
  scene sim(lab::jiang_bond_params_from(m), damping::local{local_damping});
  lab::rock_sample_params rp;
  rp.generation = lab::paper_sample(particles, seed);
  rp.generation.density = m.density;
  auto say = [&](const std::string& s) {
    if (verbose) log << "  " << s << '\n' << std::flush;
  };
  const sample::consolidation_result c = lab::prepare_rock_sample(sim, rp, say);
  // Saved under a temporary name and renamed: a kill leaves no half sample that a restarted
  // sweep would take for the prepared one.
  const fs::path tmp = path.string() + ".tmp";
  io::save_checkpoint(sim, tmp);
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec)
    throw io_error("cannot move '" + tmp.string() + "' to '" + path.string() +
                   "': " + ec.message());
  const double s = seconds_since(t0);
  log << "sample: " << sim.particles().size() << " discs, " << c.bonds << " bonds, "
      << units::to_mm(c.width) << " mm x " << units::to_mm(c.height) << " mm, prepared in " << s
      << " s, saved to " << path.string() << '\n'
      << std::flush;
  return s;
}

/// What one laboratory test gives.
struct test_outcome {
  lab::test_summary summary;              ///< E, nu, peak, failures, checks
  std::vector<lab::test_record> records;  ///< the curve
  std::size_t particles = 0;              ///< discs in the test (after the cut, for tension)
  double seconds = 0;                     ///< wall time of the test (set-up and loading)
  std::unique_ptr<scene> sim;             ///< the scene after the test (for the pictures)
  std::size_t first_event = 0;            ///< first breakage event of the loading
};

/// Widens the detection domain of a loaded sample sideways by one sample width on each side,
/// before direct tension. The consolidation leaves a domain two radii beyond the lateral
/// walls; once the walls are gone, fragments of a violent failure (weak bonds, small Rt/Rc)
/// leave it, and the next neighbour-grid rebuild would refuse them (lab::uniaxial_compression
/// widens the domain itself).
inline void widen_domain(scene& sim) {
  box<dim2> d = sim.domain();
  const double w = d.hi[0] - d.lo[0];
  d.lo[0] -= w;
  d.hi[0] += w;
  sim.set_domain(d);
}

/// Steps of a test between two looks at the interrupt flag (sweep::check_stop(), which abandons
/// the test at a stop request): a few milliseconds at 100 discs, under a second at 10,000.
inline constexpr std::uint64_t steps_between_stop_checks = 200;

/// The micro-parameters \p m as JSON (every bit: sweep::number).
inline nlohmann::json micro_to_json(const weathering::jiang_micro_parameters& m) {
  return {{"kn", sweep::number(m.kn)},           {"ks", sweep::number(m.ks)},
          {"rt", sweep::number(m.rt)},           {"rc", sweep::number(m.rc)},
          {"density", sweep::number(m.density)}, {"mu_p", sweep::number(m.mu_p)},
          {"beta_p", sweep::number(m.beta_p)},   {"mu_b", sweep::number(m.mu_b)},
          {"beta_b", sweep::number(m.beta_b)}};
}

/// The micro-parameters written by micro_to_json().
inline weathering::jiang_micro_parameters micro_from_json(const nlohmann::json& j) {
  weathering::jiang_micro_parameters m;
  m.kn = sweep::to_double(j.at("kn"));
  m.ks = sweep::to_double(j.at("ks"));
  m.rt = sweep::to_double(j.at("rt"));
  m.rc = sweep::to_double(j.at("rc"));
  m.density = sweep::to_double(j.at("density"));
  m.mu_p = sweep::to_double(j.at("mu_p"));
  m.beta_p = sweep::to_double(j.at("beta_p"));
  m.mu_b = sweep::to_double(j.at("mu_b"));
  m.beta_b = sweep::to_double(j.at("beta_b"));
  return m;
}

/// The parts of a test's summary that the weathering programs write, as JSON (what a sweep's
/// registry keeps of a run).
inline nlohmann::json summary_to_json(const lab::test_summary& s) {
  return {{"E", sweep::number(s.elastic.E)},
          {"E_gauge", sweep::number(s.elastic.E_gauge)},
          {"nu", sweep::number(s.elastic.nu)},
          {"elastic_ok", s.elastic_ok},
          {"peak_stress", sweep::number(s.peak.stress)},
          {"quasi_static", s.quasi_static},
          {"force_imbalance", sweep::number(s.force_imbalance)},
          {"bonds_at_start", s.bonds_at_start},
          {"broken_tension", s.broken_tension},
          {"broken_shear", s.broken_shear},
          {"broken_rolling", s.broken_rolling}};
}

/// The summary written by summary_to_json() (the other fields keep their defaults).
inline lab::test_summary summary_from_json(const nlohmann::json& j) {
  lab::test_summary s;
  s.elastic.E = sweep::to_double(j.at("E"));
  s.elastic.E_gauge = sweep::to_double(j.at("E_gauge"));
  s.elastic.nu = sweep::to_double(j.at("nu"));
  s.elastic_ok = j.at("elastic_ok").get<bool>();
  s.peak.stress = sweep::to_double(j.at("peak_stress"));
  s.quasi_static = j.at("quasi_static").get<bool>();
  s.force_imbalance = sweep::to_double(j.at("force_imbalance"));
  s.bonds_at_start = j.at("bonds_at_start").get<std::uint64_t>();
  s.broken_tension = j.at("broken_tension").get<std::uint64_t>();
  s.broken_shear = j.at("broken_shear").get<std::uint64_t>();
  s.broken_rolling = j.at("broken_rolling").get<std::uint64_t>();
  return s;
}

/// Uniaxial compression of the saved sample \p sample with micro-parameters \p m. Abandoned
/// (sweep::abandoned) at a stop request.
inline test_outcome run_compression(const fs::path& sample,
                                    const weathering::jiang_micro_parameters& m,
                                    const lab::compression_params& cp = {}) {
  const auto t0 = std::chrono::steady_clock::now();
  test_outcome r;
  r.sim = std::make_unique<scene>(lab::jiang_bond_params_from(m), damping::local{local_damping});
  io::load_checkpoint(*r.sim, sample);
  lab::uniaxial_compression<scene> test(*r.sim, lab::sample_walls(*r.sim), cp);
  while (!test.advance(steps_between_stop_checks)) sweep::check_stop();
  r.summary = test.summary();
  r.records = test.records();
  r.particles = r.sim->particles().size();
  r.first_event = test.first_loading_event();
  r.seconds = seconds_since(t0);
  return r;
}

/// Direct tension of the default dog-bone (lab::make_tension_specimen) cut from the saved
/// sample \p sample, with micro-parameters \p m. Abandoned (sweep::abandoned) at a stop request.
inline test_outcome run_tension(const fs::path& sample, const weathering::jiang_micro_parameters& m,
                                const lab::tension_params& tp = {}) {
  const auto t0 = std::chrono::steady_clock::now();
  test_outcome r;
  r.sim = std::make_unique<scene>(lab::jiang_bond_params_from(m), damping::local{local_damping});
  io::load_checkpoint(*r.sim, sample);
  widen_domain(*r.sim);
  const sample::box_walls walls = lab::sample_walls(*r.sim);
  const box<dim2> region = lab::sample_region(*r.sim, walls);
  const lab::tension_specimen spec = lab::make_tension_specimen(*r.sim, region);
  lab::direct_tension<scene> test(*r.sim, spec, tp);
  while (!test.advance(steps_between_stop_checks)) sweep::check_stop();
  r.summary = test.summary();
  r.records = test.records();
  r.particles = r.sim->particles().size();
  r.first_event = test.first_loading_event();
  r.seconds = seconds_since(t0);
  return r;
}

/// Runs the test that a sweep's run spec names ("test": "ucs" or "tension"; "micro": the
/// micro-parameters, micro_to_json()) on the saved sample \p sample, and gives the test with
/// what the sweep's registry keeps of it (summary, seconds, particles) and its curve
/// (lab::write_records_csv, through \p scratch) as the file \p curve of the output folder.
inline std::pair<test_outcome, sweep::run_output> run_spec(
    const nlohmann::json& spec, const fs::path& sample, const fs::path& scratch,
    const lab::compression_params& cp, const lab::tension_params& tp, const std::string& curve) {
  const bool compression = spec.at("test") == "ucs";
  const weathering::jiang_micro_parameters m = micro_from_json(spec.at("micro"));
  std::pair<test_outcome, sweep::run_output> p;
  p.first = compression ? run_compression(sample, m, cp) : run_tension(sample, m, tp);
  const test_outcome& o = p.first;
  sweep::run_output& r = p.second;
  r.result["summary"] = summary_to_json(o.summary);
  r.result["seconds"] = sweep::number(o.seconds);
  r.result["particles"] = o.particles;
  lab::write_records_csv(scratch / "curve.csv", o.records, o.summary.bonds_at_start);
  r.files.emplace_back(curve, sweep::read_file(scratch / "curve.csv"));
  return p;
}

/// Eqs. (1)-(4) of \p chain on a grid of 241 times from 0 to the last of \p times_ka (within
/// the chain's range) as CSV (time_ka,E_Pa,nu,sigma_c_Pa,sigma_t_Pa): the curves of Fig. 14.
template <class Chain>
std::string analytic_csv(const Chain& chain, const std::vector<double>& times_ka) {
  std::ostringstream an;
  an << "time_ka,E_Pa,nu,sigma_c_Pa,sigma_t_Pa\n";
  an.precision(10);
  const double t_hi = std::min(units::to_ka(chain.supported_range().hi),
                               *std::max_element(times_ka.begin(), times_ka.end()));
  for (int i = 0; i <= 240; ++i) {
    const double tk = t_hi * i / 240.0;
    const weathering::macro_properties m = chain.macro(units::from_ka(tk));
    an << tk << ',' << m.E << ',' << m.nu << ',' << m.sigma_c << ',' << m.sigma_t << '\n';
  }
  return an.str();
}

/// The tag of a weathering time in file names: "t0.1ka".
inline std::string time_tag(double t_ka) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", t_ka);
  return std::string("t") + b + "ka";
}

/// \p v, or NaN where the test could not measure it (\p ok false: no elastic window).
inline double nan_if(bool ok, double v) {
  return ok ? v : std::numeric_limits<double>::quiet_NaN();
}

/// Relative error (a - b) / b.
inline double rel(double a, double b) { return (a - b) / b; }

// ------------------------------------------------------------------ SVG line plots
// A minimal dependency-free plot writer: matplotlib and gnuplot are not part of the project's
// dependencies, and the figures are line plots with markers.

/// One plotted series: points (markers), a line, or both.
struct plot_series {
  std::vector<double> x, y;
  std::string label;
  std::string color = "#1f77b4";
  bool line = true;
  bool markers = false;
  bool dashed = false;
};

/// One panel: axes with ticks, labels and a legend.
struct plot_panel {
  std::string title, xlabel, ylabel;
  std::vector<plot_series> series;
  bool y_from_zero = true;
};

namespace detail {

inline std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

inline std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else o += c;
  }
  return o;
}

// A "nice" tick step for the span (1, 2 or 5 x 10^k, about five ticks).
inline double tick_step(double span) {
  const double raw = span / 5.0;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  return (f < 1.5 ? 1.0 : f < 3.5 ? 2.0 : f < 7.5 ? 5.0 : 10.0) * mag;
}

inline void panel_svg(std::ostream& o, const plot_panel& p, double ox, double oy, double w,
                      double h) {
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (const auto& s : p.series)
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      x0 = std::min(x0, s.x[i]);
      x1 = std::max(x1, s.x[i]);
      y0 = std::min(y0, s.y[i]);
      y1 = std::max(y1, s.y[i]);
    }
  if (!std::isfinite(x0)) x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  if (p.y_from_zero) y0 = std::min(0.0, y0);
  if (x1 <= x0) x1 = x0 + 1;
  if (y1 <= y0) y1 = y0 + 1;
  const double pad = 0.05 * (y1 - y0);
  y1 += pad;
  if (!p.y_from_zero || y0 < 0) y0 -= pad;
  const double L = ox + 70, R = ox + w - 15, T = oy + 30, B = oy + h - 45;
  auto X = [&](double x) { return L + (x - x0) / (x1 - x0) * (R - L); };
  auto Y = [&](double y) { return B - (y - y0) / (y1 - y0) * (B - T); };
  o << "<rect x='" << L << "' y='" << T << "' width='" << R - L << "' height='" << B - T
    << "' fill='none' stroke='black'/>\n";
  o << "<text x='" << (L + R) / 2 << "' y='" << oy + 18 << "' text-anchor='middle' font-size='14'>"
    << esc(p.title) << "</text>\n";
  o << "<text x='" << (L + R) / 2 << "' y='" << B + 36 << "' text-anchor='middle' font-size='12'>"
    << esc(p.xlabel) << "</text>\n";
  o << "<text transform='translate(" << ox + 16 << "," << (T + B) / 2
    << ") rotate(-90)' text-anchor='middle' font-size='12'>" << esc(p.ylabel) << "</text>\n";
  const double dx = tick_step(x1 - x0), dy = tick_step(y1 - y0);
  for (double t = std::ceil(x0 / dx) * dx; t <= x1 + 1e-9 * dx; t += dx)
    o << "<line x1='" << X(t) << "' y1='" << B << "' x2='" << X(t) << "' y2='" << B + 4
      << "' stroke='black'/><text x='" << X(t) << "' y='" << B + 17
      << "' text-anchor='middle' font-size='11'>" << fmt(std::abs(t) < 1e-12 * dx ? 0.0 : t)
      << "</text>\n";
  for (double t = std::ceil(y0 / dy) * dy; t <= y1 + 1e-9 * dy; t += dy)
    o << "<line x1='" << L - 4 << "' y1='" << Y(t) << "' x2='" << L << "' y2='" << Y(t)
      << "' stroke='black'/><text x='" << L - 7 << "' y='" << Y(t) + 4
      << "' text-anchor='end' font-size='11'>" << fmt(std::abs(t) < 1e-12 * dy ? 0.0 : t)
      << "</text>\n";
  double ly = T + 14;
  for (const auto& s : p.series) {
    if (s.line && s.x.size() > 1) {
      o << "<polyline fill='none' stroke='" << s.color << "' stroke-width='1.5'"
        << (s.dashed ? " stroke-dasharray='6,4'" : "") << " points='";
      for (std::size_t i = 0; i < s.x.size(); ++i)
        if (std::isfinite(s.x[i]) && std::isfinite(s.y[i]))
          o << X(s.x[i]) << ',' << Y(s.y[i]) << ' ';
      o << "'/>\n";
    }
    if (s.markers)
      for (std::size_t i = 0; i < s.x.size(); ++i)
        if (std::isfinite(s.x[i]) && std::isfinite(s.y[i]))
          o << "<circle cx='" << X(s.x[i]) << "' cy='" << Y(s.y[i]) << "' r='3.5' fill='" << s.color
            << "'/>\n";
    if (!s.label.empty()) {
      o << "<line x1='" << R - 150 << "' y1='" << ly - 4 << "' x2='" << R - 128 << "' y2='"
        << ly - 4 << "' stroke='" << s.color << "' stroke-width='2'"
        << (s.dashed ? " stroke-dasharray='4,3'" : "") << "/>";
      if (s.markers)
        o << "<circle cx='" << R - 139 << "' cy='" << ly - 4 << "' r='3' fill='" << s.color
          << "'/>";
      o << "<text x='" << R - 122 << "' y='" << ly << "' font-size='11'>" << esc(s.label)
        << "</text>\n";
      ly += 15;
    }
  }
}

}  // namespace detail

/// Writes \p panels side by side in rows of \p columns into the SVG file \p path.
inline void write_plot_svg(const fs::path& path, const std::vector<plot_panel>& panels,
                           std::size_t columns = 2, double panel_w = 460, double panel_h = 330) {
  const std::size_t rows = (panels.size() + columns - 1) / columns;
  std::ofstream o(path);
  if (!o) throw io_error("cannot write '" + path.string() + "'");
  o << "<svg xmlns='http://www.w3.org/2000/svg' width='" << columns * panel_w << "' height='"
    << rows * panel_h
    << "' font-family='sans-serif'>\n<rect width='100%' height='100%' fill='white'/>\n";
  for (std::size_t k = 0; k < panels.size(); ++k)
    detail::panel_svg(o, panels[k], static_cast<double>(k % columns) * panel_w,
                      static_cast<double>(k / columns) * panel_h, panel_w, panel_h);
  o << "</svg>\n";
}

/// The colours of successive series.
inline const char* palette(std::size_t k) {
  static const char* c[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd",
                            "#ff7f0e", "#8c564b", "#17becf", "#7f7f7f"};
  return c[k % 8];
}

}  // namespace weathering_dem

#endif
