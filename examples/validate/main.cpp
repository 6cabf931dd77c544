// validate: out-of-sample validation of the weathering chain (docs/weathering.md, "Validation
// (out of sample)"). For each rock, each validation seed and each weathering time it runs one
// uniaxial compression and one direct tension exactly as weathering_series does (the
// micro-parameters of the chain, Eqs. 11-14, with the chosen coefficient set; one fresh sample
// per rock and seed, prepared once and reused for every time), and measures the DEM against
// Eqs. (1)-(4) (the paper's measure in Fig. 14) and against the measured data of Tables 1 and 2
// where the paper gives a measurement at that time.
//
//     validate [--rock basalt|rhyolite|both] [--coefficients lithodem|paper|FILE|ROCK=SPEC,...]
//              [--particles N] [--seeds 101,...] [--times ...] [--strain-rate R|fitted]
//              [--strain-rate-ucs R|fitted] [--strain-rate-tension R|fitted] [--jobs N]
//              [--out DIR] [--overwrite] [--resume]
//
// The default seeds 101-105 are reserved for validation: no coefficient set lithodem ships is
// fitted on them (their headers name seed 1), and calibrations must not use them. They were
// fixed here before any validation run; every seed's runs are reported, none is dropped.
//
// Writes into DIR:
//   runs.csv          one row per (rock, seed, time): DEM, Eqs. (1)-(4), signed relative errors;
//                     the table's measurement and the error against it where there is one
//   summary.csv/json  per rock, property and measure (Eqs., table): mean |error| over the runs,
//                     standard deviation over the seeds of each seed's mean |error|, the worst
//                     seed, the worst run, the mean signed error; summary.json also every seed
//   analytic_<rock>.csv  Eqs. (1)-(4) on a fine time grid (the curves of Fig. 14)
//   curves/           every test's record (<rock>_seed<S>_ucs_t<T>ka.csv, ..._tension_...)
//   samples/          the prepared samples (<rock>_seed<S>.ckpt), reused by --resume
//   sweep.json, sweep_runs.jsonl  the sweep's options and its finished runs (sweep.hpp)
// tools/plot_validation.py draws Fig. 14 with error bars (mean +- sd over the seeds) from them.
#include "lithodem_include.hpp"

#include "../weathering_series/weathering_dem.hpp"
#include "lab_example.hpp"
#include "program.hpp"
#include "program_checks.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <tuple>

namespace {

using namespace weathering_dem;

/// The seeds reserved for validation (see the header): fixed before the first validation run.
const std::vector<long long> validation_seeds{101, 102, 103, 104, 105};

/// The paper's nine times of Fig. 14 (weathering_series' default) and three between them.
const std::vector<double> paper_times_ka{0, 0.1, 0.2, 0.5, 1, 2, 5, 10, 12};
const std::vector<double> extra_times_ka{3, 7, 11};

/// Two times in ka are the same time (a table's 1.1 ka against --times 1.1).
bool same_time(double a_ka, double b_ka) { return std::abs(a_ka - b_ka) <= 1e-9; }

/// The four properties, in the order of every table: E (Eq. 3), nu (Eq. 4), sigma_c (Eq. 1),
/// sigma_t (Eq. 2).
constexpr std::size_t n_props = 4;
const std::array<const char*, n_props> prop_name{"E", "nu", "sigma_c", "sigma_t"};
const std::array<const char*, n_props> prop_unit{"_Pa", "", "_Pa", "_Pa"};
const std::array<const char*, n_props> prop_eq{"Eq. (3)", "Eq. (4)", "Eq. (1)", "Eq. (2)"};
/// The paper's agreement in Fig. 14 (relative): 9, 7, 2, 7 %.
const std::array<double, n_props> paper_error{0.09, 0.07, 0.02, 0.07};

/// A measurement of Table 1 (rhyolite: sigma_c, sigma_t) or Table 2 (basalt: all four; BW4
/// has no nu) at one weathering time.
struct table_point {
  std::string row;  ///< "Table 2 BW1", "Table 1 2.6 ka"
  std::array<std::optional<double>, n_props> value;
};

/// The table's measurement of \p rock at \p t_ka, if the paper gives one at that time
/// (weathering/datasets.hpp: Table 2's rows at their estimated times, Table 1's dated domes).
std::optional<table_point> table_at(const std::string& rock, double t_ka) {
  if (rock == "basalt") {
    for (const auto& r : weathering::table2_basalt())
      if (same_time(units::to_ka(r.estimated_time), t_ka))
        return table_point{"Table 2 " + std::string(r.grade), {r.E, r.nu, r.sigma_c, r.sigma_t}};
  } else {
    for (const auto& r : weathering::table1_rhyolite())
      if (same_time(units::to_ka(r.time), t_ka)) {
        char b[48];
        std::snprintf(b, sizeof b, "Table 1 %g ka", units::to_ka(r.time));
        return table_point{b, {std::nullopt, std::nullopt, r.sigma_c, r.sigma_t}};
      }
  }
  return std::nullopt;
}

/// The times of a table that lie in \p range (ka).
std::vector<double> table_times_ka(const std::string& rock, const weathering::time_range& range) {
  std::vector<double> t;
  if (rock == "basalt") {
    for (const auto& r : weathering::table2_basalt())
      if (range.contains(r.estimated_time)) t.push_back(units::to_ka(r.estimated_time));
  } else {
    for (const auto& r : weathering::table1_rhyolite())
      if (range.contains(r.time)) t.push_back(units::to_ka(r.time));
  }
  return t;
}

/// One rock of the validation: its chain, coefficient set, rates and times.
struct rock_setup {
  std::string name;
  std::string spec;  ///< the --coefficients value for this rock (lithodem, paper, FILE)
  weathering::macro_micro_coefficients coeffs;
  std::string source;  ///< "paper" or the file read
  std::optional<lab_example::shipped_set> shipped;
  std::optional<weathering::weathering_chain> chain;
  double rate_ucs = 0, rate_tension = 0;
  std::vector<double> times;
};

/// One (rock, seed, time): the DEM, Eqs. (1)-(4), the table.
struct run_row {
  const rock_setup* rock = nullptr;
  std::uint64_t seed = 0;
  double t_ka = 0;
  std::array<double, n_props> dem{}, eq{};
  std::optional<table_point> table;
  bool ucs_quasi_static = false, tension_quasi_static = false;
  double ucs_s = 0, tension_s = 0;
  bool done = false;

  double err_eq(std::size_t p) const { return rel(dem[p], eq[p]); }
  std::optional<double> err_table(std::size_t p) const {
    if (!table || !table->value[p]) return std::nullopt;
    return rel(dem[p], *table->value[p]);
  }
};

/// The runs of one rock and seed: one sample, 2 x times tests (a phase of the sweep).
struct phase {
  const rock_setup* rock = nullptr;
  std::uint64_t seed = 0;
  std::vector<nlohmann::json> specs;
  std::vector<std::size_t> rows;  ///< indices into the rows, one per time
  std::vector<std::optional<nlohmann::json>> results;
};

/// Fills the rows of \p ph from its results (a row is done when its two tests are).
void fill_rows(const phase& ph, std::vector<run_row>& rows) {
  for (std::size_t k = 0; k < ph.rows.size(); ++k) {
    const auto& u = ph.results[2 * k];
    const auto& d = ph.results[2 * k + 1];
    if (!u || !d) continue;
    run_row& r = rows[ph.rows[k]];
    const lab::test_summary su = summary_from_json(u->at("summary"));
    const lab::test_summary sd = summary_from_json(d->at("summary"));
    r.dem = {nan_if(su.elastic_ok, su.elastic.E), nan_if(su.elastic_ok, su.elastic.nu),
             su.peak.stress, sd.peak.stress};
    r.ucs_quasi_static = su.quasi_static;
    r.tension_quasi_static = sd.quasi_static;
    r.ucs_s = sweep::to_double(u->at("seconds"));
    r.tension_s = sweep::to_double(d->at("seconds"));
    r.done = true;
  }
}

/// Writes runs.csv (the finished rows, in the order rock, seed, time) atomically.
void write_runs_csv(const fs::path& out, const std::vector<run_row>& rows) {
  std::ostringstream c;
  c << "rock,seed,time_ka";
  for (std::size_t p = 0; p < n_props; ++p)
    c << ',' << prop_name[p] << "_dem" << prop_unit[p] << ',' << prop_name[p] << "_eq"
      << prop_unit[p] << ',' << prop_name[p] << "_eq_err";
  c << ",table_row";
  for (std::size_t p = 0; p < n_props; ++p)
    c << ',' << prop_name[p] << "_table" << prop_unit[p] << ',' << prop_name[p] << "_table_err";
  // No wall times: runs.csv depends on the physics alone (a resumed validation writes the same
  // file, bit for bit); summary.json has the times.
  c << ",ucs_quasi_static,tension_quasi_static\n";
  c.precision(10);
  for (const run_row& r : rows) {
    if (!r.done) continue;
    c << r.rock->name << ',' << r.seed << ',' << r.t_ka;
    for (std::size_t p = 0; p < n_props; ++p)
      c << ',' << r.dem[p] << ',' << r.eq[p] << ',' << r.err_eq(p);
    c << ',' << (r.table ? r.table->row : "");
    // No measurement: empty fields (not NaN, which means a run that measured nothing).
    for (std::size_t p = 0; p < n_props; ++p) {
      c << ',';
      if (r.table && r.table->value[p]) c << *r.table->value[p] << ',' << *r.err_table(p);
      else c << ',';
    }
    c << ',' << r.ucs_quasi_static << ',' << r.tension_quasi_static << '\n';
  }
  sweep::write_file_atomic(out / "runs.csv", c.str());
}

/// The errors of one rock, property and measure, over the seeds.
struct error_stats {
  std::size_t runs = 0;        ///< runs with a finite error
  std::size_t not_finite = 0;  ///< runs that measured nothing (NaN): reported, never hidden
  double mean_abs = std::numeric_limits<double>::quiet_NaN();  ///< over the runs
  double mean = std::numeric_limits<double>::quiet_NaN();      ///< signed, over the runs
  double sd_seeds = std::numeric_limits<double>::quiet_NaN();  ///< sd of the seed means
  std::uint64_t worst_seed = 0;
  double worst_seed_mean_abs = std::numeric_limits<double>::quiet_NaN();
  double max_abs = std::numeric_limits<double>::quiet_NaN();  ///< the worst run
  std::uint64_t max_seed = 0;
  double max_t_ka = 0;
  std::vector<std::pair<std::uint64_t, double>> seed_mean_abs;  ///< every seed, in order
};

/// The statistics of \p err (one error or none per row) over the finished rows of \p rock.
template <class Err>
error_stats stats_of(const std::vector<run_row>& rows, const rock_setup& rock,
                     const std::vector<std::uint64_t>& seeds, Err err) {
  error_stats s;
  double sum_abs = 0, sum = 0;
  for (std::uint64_t seed : seeds) {
    double seed_sum = 0;
    std::size_t seed_n = 0;
    for (const run_row& r : rows) {
      if (!r.done || r.rock != &rock || r.seed != seed) continue;
      const std::optional<double> e = err(r);
      if (!e) continue;
      if (!std::isfinite(*e)) {
        ++s.not_finite;
        continue;
      }
      ++s.runs;
      sum_abs += std::abs(*e);
      sum += *e;
      seed_sum += std::abs(*e);
      ++seed_n;
      if (!(std::abs(*e) <= s.max_abs)) {  // also the first (NaN)
        s.max_abs = std::abs(*e);
        s.max_seed = seed;
        s.max_t_ka = r.t_ka;
      }
    }
    if (seed_n > 0) s.seed_mean_abs.emplace_back(seed, seed_sum / static_cast<double>(seed_n));
  }
  if (s.runs == 0) return s;
  s.mean_abs = sum_abs / static_cast<double>(s.runs);
  s.mean = sum / static_cast<double>(s.runs);
  double m = 0;
  for (const auto& [seed, v] : s.seed_mean_abs) {
    m += v;
    if (!(v <= s.worst_seed_mean_abs)) {
      s.worst_seed = seed;
      s.worst_seed_mean_abs = v;
    }
  }
  const double n = static_cast<double>(s.seed_mean_abs.size());
  m /= n;
  if (s.seed_mean_abs.size() > 1) {  // the sample standard deviation (n - 1)
    double q = 0;
    for (const auto& sv : s.seed_mean_abs) q += (sv.second - m) * (sv.second - m);
    s.sd_seeds = std::sqrt(q / (n - 1));
  }
  return s;
}

nlohmann::ordered_json stats_json(const error_stats& s) {
  nlohmann::ordered_json j;
  j["runs"] = s.runs;
  j["not_finite"] = s.not_finite;
  j["mean_abs_error"] = sweep::number(s.mean_abs);
  j["sd_over_seeds"] = sweep::number(s.sd_seeds);
  j["worst_seed"] = s.runs > 0 ? nlohmann::ordered_json(s.worst_seed) : nullptr;
  j["worst_seed_mean_abs_error"] = sweep::number(s.worst_seed_mean_abs);
  j["max_abs_error"] = sweep::number(s.max_abs);
  j["max_abs_error_at"] =
      s.runs > 0 ? nlohmann::ordered_json{{"seed", s.max_seed}, {"time_ka", s.max_t_ka}} : nullptr;
  j["mean_error"] = sweep::number(s.mean);
  j["seeds"] = nlohmann::ordered_json::array();
  for (const auto& [seed, v] : s.seed_mean_abs)
    j["seeds"].push_back({{"seed", seed}, {"mean_abs_error", sweep::number(v)}});
  return j;
}

/// A percentage for the tables ("-" for none).
std::string pct(double v, bool sign = false) {
  if (!std::isfinite(v)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, sign ? "%+.2f %%" : "%.2f %%", 100 * v);
  return b;
}

/// Parses a strain-rate value: a positive number (1/s) or "fitted". \throws usage_error.
std::optional<double> parse_rate(const std::string& option, const std::string& text) {
  if (text == "fitted") return std::nullopt;
  try {
    std::size_t end = 0;
    const double v = std::stod(text, &end);
    if (end == text.size() && std::isfinite(v) && v > 0) return v;
  } catch (const std::exception&) {
  }
  throw program::usage_error(option + " = '" + text +
                             "': valid values are a strain rate > 0 (1/s) or 'fitted'");
}

}  // namespace

int main(int argc, char** argv) {
  sweep::context ctx(argc, argv);
  std::string rock_option = "both";
  std::vector<std::string> coefficient_specs{"lithodem"};
  std::size_t particles = 10000;
  std::vector<long long> seeds_option = validation_seeds;
  std::vector<double> times_option;
  std::string rate_both, rate_ucs_text, rate_tension_text;
  std::string out = "validate_out";
  int jobs = 1;
  bool overwrite = false;
  bool resume = false;
  long long stop_after_runs = 0;
  CLI::App app{"validate: out-of-sample validation of the weathering chain on reserved seeds "
               "against Eqs. (1)-(4) and Tables 1-2 (lithodem " +
               std::string(lithodem::version_string) + ")"};
  app.add_option("--rock", rock_option, "basalt (Table 2), rhyolite (Table 1) or both")
      ->check(CLI::IsMember({"basalt", "rhyolite", "both"}))
      ->capture_default_str();
  app.add_option("--coefficients", coefficient_specs,
                 "macro-micro coefficient set of every rock: lithodem (the set lithodem ships "
                 "for the rock, at the nearest sample size), paper, or a FILE; or per rock, "
                 "ROCK=SPEC (comma separated)")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("-n,--particles", particles, "discs of each sample (the paper: 10000)")
      ->check(CLI::Range(std::size_t{50}, std::size_t{2000000}))
      ->capture_default_str();
  app.add_option("--seeds", seeds_option,
                 "sample seeds (default: 101-105, reserved for validation, never used in "
                 "calibration)")
      ->delimiter(',')
      ->check(program::count_in(0, std::numeric_limits<long long>::max()))
      ->capture_default_str();
  app.add_option("--times", times_option,
                 "weathering times (ka), comma separated; default: the paper's nine (0, 0.1, "
                 "0.2, 0.5, 1, 2, 5, 10, 12), 3, 7, 11 and the times of the rock's table "
                 "measurements within its chain's range (rhyolite: 1.1, 2.6)")
      ->delimiter(',')
      ->check(program::non_empty());
  app.add_option("--strain-rate", rate_both,
                 "axial strain rate of both tests (1/s), or 'fitted': each rock's set's own "
                 "(default: " +
                     io::format_number(lab::compression_params{}.strain_rate) +
                     " /s, as weathering_series)");
  app.add_option("--strain-rate-ucs", rate_ucs_text,
                 "axial strain rate of the compression tests (1/s) or 'fitted' (over "
                 "--strain-rate)");
  app.add_option("--strain-rate-tension", rate_tension_text,
                 "axial strain rate of the tension tests (1/s) or 'fitted' (over --strain-rate)");
  app.add_option("-j,--jobs", jobs,
                 "tests run side by side (on each MPI rank), one thread each (results do not "
                 "depend on it)")
      ->check(program::thread_count())
      ->capture_default_str();
  app.add_option("--out", out, "output folder (a new one, or see --overwrite)")
      ->capture_default_str();
  app.add_flag("--overwrite", overwrite, "replace the results of an earlier run in --out");
  sweep::add_resume_options(app, resume, stop_after_runs, "validation");
  program::add_version(app, "validate");

  // One run: the compression or tension test of the spec (also on the other MPI ranks, which
  // know only the command line, the sample and the spec).
  const sweep::run_function run =
      [&](const nlohmann::json& spec, const fs::path& sample, const fs::path& scratch) {
    lab::compression_params cp;
    lab::tension_params tp;
    cp.strain_rate = tp.strain_rate = sweep::to_double(spec.at("strain_rate"));
    const std::string curve = "curves/" + spec.at("rock").get<std::string>() + "_seed" +
                              std::to_string(spec.at("seed").get<std::uint64_t>()) + "_" +
                              spec.at("test").get<std::string>() + "_" +
                              time_tag(spec.at("t_ka").get<double>()) + ".csv";
    return run_spec(spec, sample, scratch, cp, tp, curve).second;
  };

  const int status = program::run_main("validate", app, argc, argv, [&]() -> int {
    ctx.check_launch();
    if (ctx.worker()) return ctx.serve(run);
    const auto t_start = std::chrono::steady_clock::now();
    sweep::refuse_resume_and_overwrite(resume, overwrite, "validation");

    // The seeds: distinct, at least one.
    std::vector<std::uint64_t> seeds;
    for (long long s : seeds_option) {
      if (std::find(seeds.begin(), seeds.end(), static_cast<std::uint64_t>(s)) != seeds.end())
        throw program::usage_error("--seeds: seed " + std::to_string(s) +
                                   " is given twice; give each seed once");
      seeds.push_back(static_cast<std::uint64_t>(s));
    }
    if (seeds.empty()) throw program::usage_error("--seeds: an empty list; give at least one seed");
    if (app.count("--times") > 0 && times_option.empty())
      throw program::usage_error("--times: an empty list; give at least one time (ka)");

    // The coefficient set of each rock.
    std::vector<std::string> rock_names;
    if (rock_option == "both") rock_names = {"basalt", "rhyolite"};
    else rock_names = {rock_option};
    std::map<std::string, std::string> spec_of;
    for (const std::string& s : coefficient_specs) {
      const auto eq = s.find('=');
      std::string rock, value = s;
      if (eq != std::string::npos &&
          (s.substr(0, eq) == "basalt" || s.substr(0, eq) == "rhyolite")) {
        rock = s.substr(0, eq);
        value = s.substr(eq + 1);
      }
      if (value.empty())
        throw program::usage_error("--coefficients = '" + s +
                                   "': an empty set; valid are lithodem, paper or a FILE");
      if (rock.empty()) {
        for (const char* r : {"basalt", "rhyolite"})
          if (!spec_of.count(r)) spec_of[r] = value;
      } else {
        spec_of[rock] = value;
      }
    }
    const std::optional<double> rate_u =
        parse_rate("--strain-rate-ucs",
                   !rate_ucs_text.empty() ? rate_ucs_text
                   : !rate_both.empty()   ? rate_both
                                        : io::format_number(lab::compression_params{}.strain_rate));
    const std::optional<double> rate_t =
        parse_rate("--strain-rate-tension",
                   !rate_tension_text.empty() ? rate_tension_text
                   : !rate_both.empty()       ? rate_both
                                        : io::format_number(lab::tension_params{}.strain_rate));

    std::vector<rock_setup> rocks(rock_names.size());
    for (std::size_t q = 0; q < rock_names.size(); ++q) {
      rock_setup& r = rocks[q];
      r.name = rock_names[q];
      r.spec = spec_of.count(r.name) ? spec_of[r.name] : "lithodem";
      try {
        if (r.spec == "paper") {
          r.coeffs = weathering::paper::coefficients();
          r.source = "paper";
        } else if (r.spec == "lithodem") {
          r.shipped = lab_example::nearest_shipped_set(r.name, particles);
          r.source = lab_example::find_shipped_set(r.shipped->file).string();
          r.coeffs = lab_example::read_coefficient_file(r.source);
        } else {
          program::check_input_file("--coefficients", r.spec);
          r.coeffs = load_coefficient_set(r.spec);
          r.source = r.spec;
        }
      } catch (const lithodem::error& e) {  // read before the first DEM step: a usage error
        throw program::usage_error("--coefficients = '" + r.spec + "' (" + r.name +
                                   "): " + e.what());
      }
      r.chain.emplace(weathering::paper::macro_laws(), weathering::macro_micro_relations(r.coeffs),
                      rock_by_name(r.name));
      const weathering::time_range range = r.chain->supported_range();
      if (!times_option.empty()) {
        r.times = times_option;
      } else {
        r.times = paper_times_ka;
        r.times.insert(r.times.end(), extra_times_ka.begin(), extra_times_ka.end());
        for (double t : table_times_ka(r.name, range))
          if (std::none_of(r.times.begin(), r.times.end(),
                           [&](double u) { return same_time(u, t); }))
            r.times.push_back(t);
        std::sort(r.times.begin(), r.times.end());
      }
      for (double t : r.times) {  // every time in range before any run
        try {
          r.chain->check(units::from_ka(t));
        } catch (const lithodem::error& e) {
          throw program::usage_error("--times: " + r.name + " with the set '" + r.coeffs.name +
                                     "' (" + range.to_string_ka() + "): " + e.what());
        }
      }
      for (std::size_t i = 0; i < r.times.size(); ++i)
        for (std::size_t k = 0; k < i; ++k)
          if (same_time(r.times[i], r.times[k]))
            throw program::usage_error("--times: " + io::format_number(r.times[i]) +
                                       " ka is given twice");
      // The rates: a number, or the rate the shipped set was fitted at.
      auto fitted = [&](const char* option, double rate) {
        if (!r.shipped || rate <= 0)
          throw program::usage_error(std::string(option) +
                                     " = 'fitted': the coefficient set of the " + r.name + " ('" +
                                     r.spec + "') records no strain rate; give one (1/s)");
        return rate;
      };
      r.rate_ucs = rate_u
                       ? *rate_u
                       : fitted("--strain-rate-ucs", r.shipped ? r.shipped->rate_compression : 0);
      r.rate_tension =
          rate_t ? *rate_t
                 : fitted("--strain-rate-tension", r.shipped ? r.shipped->rate_tension : 0);
      if (r.shipped) {
        if (r.shipped->particles != particles)
          std::cerr << "warning: lithodem ships no set for the " << r.name << " fitted at "
                    << particles << " discs; using the nearest, " << r.coeffs.name << " ("
                    << r.shipped->particles << " discs)\n";
        for (const auto& [rate, fit, test] :
             {std::tuple{r.rate_ucs, r.shipped->rate_compression, "compression"},
              std::tuple{r.rate_tension, r.shipped->rate_tension, "tension"}})
          if (fit > 0 && std::abs(rate - fit) > 1e-9 * fit)
            std::cerr << "warning: " << r.coeffs.name << " was fitted with " << test << " at "
                      << fit << " /s; this validation loads at " << rate
                      << " /s (--strain-rate fitted for the conditions of the fit)\n";
        if (std::find(seeds.begin(), seeds.end(), r.shipped->seed) != seeds.end())
          std::cerr << "warning: seed " << r.shipped->seed << " is the sample " << r.coeffs.name
                    << " was fitted on: its runs are in sample, not a validation\n";
      }
    }

    sweep::refuse_unclaimed_sweep(out, resume, overwrite);
    program::prepare_output_folder("--out", out, overwrite, resume,
                                   {"runs.csv", "summary.csv", "summary.json", "analytic_*",
                                    "curves", "samples", "fig14_validation*", sweep::manifest_name,
                                    sweep::registry_name});
    if (!resume) program::write_config(app, out);  // a resumed sweep keeps the run's own
    fs::create_directories(fs::path(out) / "curves");
    fs::create_directories(fs::path(out) / "samples");
    // The options that define the runs: a resume must give the same.
    sweep::options physics;
    physics.add("--particles", static_cast<std::uint64_t>(particles));
    {
      std::vector<std::string> sd;
      for (std::uint64_t s : seeds) sd.push_back(std::to_string(s));
      physics.add("--seeds", sd);
    }
    for (const rock_setup& r : rocks) {
      physics.add(r.name + ": --coefficients", r.spec);
      physics.add(r.name + ": coefficient set", r.coeffs.name);
      physics.add(r.name + ": times", r.times);
      physics.add(r.name + ": --strain-rate-ucs", r.rate_ucs);
      physics.add(r.name + ": --strain-rate-tension", r.rate_tension);
    }
    ctx.open(out, "validate", physics, resume);
    ctx.stop_after(static_cast<std::size_t>(stop_after_runs));

    // The analytic curves of Fig. 14, and the rows and phases of the sweep.
    std::vector<run_row> rows;
    std::vector<phase> phases;
    for (const rock_setup& r : rocks) {
      sweep::write_file_atomic(fs::path(out) / ("analytic_" + r.name + ".csv"),
                               analytic_csv(*r.chain, r.times));
      std::cout << r.name << ": coefficient set '" << r.coeffs.name << "' (" << r.source << "), "
                << r.times.size() << " times, " << seeds.size() << " seeds, compression at "
                << r.rate_ucs << " /s, tension at " << r.rate_tension << " /s\n";
      for (std::uint64_t seed : seeds) {
        phase ph;
        ph.rock = &r;
        ph.seed = seed;
        for (double t_ka : r.times) {
          run_row row;
          row.rock = &r;
          row.seed = seed;
          row.t_ka = t_ka;
          const weathering::macro_properties m = r.chain->macro(units::from_ka(t_ka));
          row.eq = {m.E, m.nu, m.sigma_c, m.sigma_t};
          row.table = table_at(r.name, t_ka);
          ph.rows.push_back(rows.size());
          rows.push_back(row);
          for (const char* test : {"ucs", "tension"}) {
            nlohmann::json sp;
            sp["rock"] = r.name;
            sp["seed"] = seed;
            sp["t_ka"] = t_ka;
            sp["test"] = test;
            sp["strain_rate"] = sweep::number(test[0] == 'u' ? r.rate_ucs : r.rate_tension);
            sp["micro"] = micro_to_json(r.chain->micro(units::from_ka(t_ka)));
            ph.specs.push_back(sp);
          }
        }
        phases.push_back(std::move(ph));
      }
    }
    std::cout << std::flush;

    std::size_t total_runs = 0;
    for (const phase& ph : phases) total_runs += ph.specs.size();
    std::size_t new_runs = 0;
    double prep_s = 0;
    for (phase& ph : phases) {
      if (sweep::stop_requested()) break;  // the hook or a signal: no new sample either
      const fs::path sample =
          fs::path(out) / "samples" / (ph.rock->name + "_seed" + std::to_string(ph.seed) + ".ckpt");
      if (fs::exists(sample)) {
        std::cerr << "the sample of " << ph.rock->name << " seed " << ph.seed
                  << " prepared before: " << sample.string() << '\n';
      } else {
        std::cerr << "preparing the " << ph.rock->name << " sample of seed " << ph.seed << " ("
                  << particles << " discs; micro-parameters at t = " << ph.rock->times.front()
                  << " ka; reused for every time: the bonds are installed stress-free)\n";
        prep_s += prepare_sample(particles, ph.seed,
                                 ph.rock->chain->micro(units::from_ka(ph.rock->times.front())),
                                 sample, true, std::cerr);
      }
      ctx.share_sample(sample);
      auto on_commit = [&](std::size_t i, const std::vector<std::optional<nlohmann::json>>& res) {
        ++new_runs;
        ph.results = res;
        fill_rows(ph, rows);
        write_runs_csv(out, rows);
        const nlohmann::json& j = *res[i];
        const lab::test_summary s = summary_from_json(j.at("summary"));
        const double t_ka = ph.specs[i].at("t_ka").get<double>();
        std::size_t finished = 0;
        for (const phase& q : phases)
          for (const auto& x : (&q == &ph ? res : q.results)) finished += x.has_value();
        const double elapsed = seconds_since(t_start);
        const double left =
            elapsed / static_cast<double>(new_runs) * static_cast<double>(total_runs - finished);
        char b[256];
        if (i % 2 == 0)
          std::snprintf(b, sizeof b, "UCS: E = %.4g GPa, nu = %.4f, sigma_c = %.4g MPa",
                        units::to_GPa(s.elastic.E), s.elastic.nu, units::to_MPa(s.peak.stress));
        else
          std::snprintf(b, sizeof b, "tension: sigma_t = %.4g MPa", units::to_MPa(s.peak.stress));
        std::fprintf(stderr, "[%zu/%zu] %s seed %llu, t = %g ka, %s (%.1f s); ETA %.0f s\n",
                     finished, total_runs, ph.rock->name.c_str(),
                     static_cast<unsigned long long>(ph.seed), t_ka, b,
                     sweep::to_double(j.at("seconds")), left);
      };
      ph.results = ctx.execute(ph.specs, jobs, run, on_commit);
      fill_rows(ph, rows);
      if (ctx.interrupted()) break;
    }
    write_runs_csv(out, rows);
    std::size_t done_rows = 0;
    for (const run_row& r : rows) done_rows += r.done;

    if (ctx.interrupted() || done_rows < rows.size()) {
      nlohmann::ordered_json j;
      j["complete"] = false;
      j["incomplete_reason"] = ctx.stop_message();
      j["finished_runs"] = ctx.finished_runs();
      j["runs"] = total_runs;
      sweep::write_file_atomic(fs::path(out) / "summary.json", j.dump(2) + "\n");
      throw program::interrupted(ctx.stop_message());
    }

    // The summary: per rock, property and measure.
    std::ostringstream csv;
    csv << "rock,property,measure,runs,not_finite,mean_abs_error,sd_over_seeds,worst_seed,"
           "worst_seed_mean_abs_error,max_abs_error,max_seed,max_time_ka,mean_error,"
           "paper_error\n";
    csv.precision(10);
    nlohmann::ordered_json js;
    js["complete"] = true;
    js["particles"] = particles;
    js["seeds"] = seeds;
    js["seed_policy"] =
        "seeds 101-105 are reserved for validation; no shipped set is fitted on them";
    js["rocks"] = nlohmann::ordered_json::object();
    std::printf("\nout-of-sample errors, DEM against Eqs. (1)-(4) and the paper's tables: %zu "
                "seeds, %zu discs\n",
                seeds.size(), particles);
    std::printf("%-8s %-7s %-8s | %9s %9s %17s %9s %9s | %9s %9s %17s %4s | %5s\n", "rock", "prop",
                "Eq.", "mean|err|", "sd seeds", "worst seed", "worst run", "bias", "table",
                "sd seeds", "worst seed", "n", "paper");
    for (const rock_setup& r : rocks) {
      nlohmann::ordered_json jr;
      jr["coefficients"] = {{"option", r.spec}, {"name", r.coeffs.name}, {"source", r.source}};
      jr["strain_rate_ucs"] = r.rate_ucs;
      jr["strain_rate_tension"] = r.rate_tension;
      jr["times_ka"] = r.times;
      for (std::size_t p = 0; p < n_props; ++p) {
        const error_stats se = stats_of(rows, r, seeds, [&](const run_row& x) {
          return std::optional<double>(x.err_eq(p));
        });
        const error_stats st =
            stats_of(rows, r, seeds, [&](const run_row& x) { return x.err_table(p); });
        for (const auto& [measure, s] : {std::pair{"eq", &se}, std::pair{"table", &st}}) {
          csv << r.name << ',' << prop_name[p] << ',' << measure << ',' << s->runs << ','
              << s->not_finite << ',';
          if (s->runs > 0)
            csv << s->mean_abs << ',' << s->sd_seeds << ',' << s->worst_seed << ','
                << s->worst_seed_mean_abs << ',' << s->max_abs << ',' << s->max_seed << ','
                << s->max_t_ka << ',' << s->mean;
          else csv << ",,,,,,,";
          csv << ',';
          if (measure[0] == 'e') csv << paper_error[p];
          csv << '\n';
          nlohmann::ordered_json jp = stats_json(*s);
          if (measure[0] == 'e') jp["paper_error"] = paper_error[p];
          jr[prop_name[p]][measure[0] == 'e' ? "eq" : "table"] = jp;
        }
        auto seed_text = [](const error_stats& s) {
          if (s.runs == 0) return std::string("-");
          return std::to_string(s.worst_seed) + ": " + pct(s.worst_seed_mean_abs);
        };
        std::printf("%-8s %-7s %-8s | %9s %9s %17s %9s %9s | %9s %9s %17s %4zu | %5s%s\n",
                    r.name.c_str(), prop_name[p], prop_eq[p], pct(se.mean_abs).c_str(),
                    pct(se.sd_seeds).c_str(), seed_text(se).c_str(), pct(se.max_abs).c_str(),
                    pct(se.mean, true).c_str(), pct(st.mean_abs).c_str(), pct(st.sd_seeds).c_str(),
                    seed_text(st).c_str(), st.runs, pct(paper_error[p]).c_str(),
                    se.not_finite + st.not_finite > 0 ? "  (runs without a value)" : "");
      }
      js["rocks"][r.name] = jr;
    }
    std::size_t not_quasi = 0;
    double test_s = 0;
    for (const run_row& r : rows) {
      not_quasi += !r.ucs_quasi_static + !r.tension_quasi_static;
      test_s += r.ucs_s + r.tension_s;
    }
    js["tests_not_quasi_static"] = not_quasi;
    js["timing_s"] = {{"preparation", prep_s},
                      {"tests", test_s},
                      {"total", seconds_since(t_start)}};
    sweep::write_file_atomic(fs::path(out) / "summary.csv", csv.str());
    sweep::write_file_atomic(fs::path(out) / "summary.json", js.dump(2) + "\n");
    std::printf("mean|err| over every run; sd over the seeds of each seed's mean |error|; worst "
                "seed: the largest seed mean |error|; worst run: the largest |error|; bias: the "
                "mean signed error; table: Tables 1-2 at the times they give (n runs)\n");
    if (not_quasi > 0)
      std::printf("%zu tests were not quasi-static (runs.csv, ucs/tension_quasi_static)\n",
                  not_quasi);
    std::printf("time: samples %.1f s, validation %.1f s in all\n", prep_s, seconds_since(t_start));
    std::printf("outputs in %s: runs.csv summary.csv summary.json analytic_*.csv curves/ "
                "samples/\n",
                out.c_str());
    std::printf("plot: %s tools/plot_validation.py %s\n", program::plot_python().c_str(),
                out.c_str());
    return 0;
  });
  ctx.finish(status);
  return status;
}
