// calibrate: the parametric study of the weathering paper's section 3.3 (Figs. 9-12) with
// lithodem's own sample and tests, and the coefficients of the macro-micro relations
// Eqs. (5)-(10) fitted to it, written as a coefficient file that weathering_params and
// weathering_series accept (--coefficients FILE).
//
//     calibrate [--particles N] [--seed S] [--out DIR] [--quick] [study lists]
//
// Around a base state (the paper's basalt at t = 0: kn, ks/kn, Rt, Rc of Eqs. 11-14, Table 3)
// one bonded sample is prepared and tested with
//   (a) ks/kn varied (uniaxial compression): E/kn and nu against ks/kn, Eqs. (5) and (6)
//       (the paper's Figs. 9 and 10);
//   (b) Rt varied at fixed Rt/Rc (direct tension): sigma_t against Rt, Eq. (7) (Fig. 11);
//   (c) Rt/Rc varied for several ks/kn and Rt (uniaxial compression): sigma_c d50^2/Rt against
//       ln(Rt/Rc), Eqs. (8)-(10) (Fig. 12);
//   (d) optional (--path-times): Rt/Rc varied around the weathering chain's micro-parameters
//       at the given times, with (5)-(7) from (a) and (b) and a prior (9) (--path-prior, or
//       the fit of (c)), or the whole prior set (--path-chain prior): Eq. (9) fitted where
//       the series uses it. Without an explicit --strength-ratios, (d) replaces the grid (c).
//       --path-tension adds a direct tension test per time, first, and fits Eq. (7) to those
//       alone; the compression runs then use the Rt of that fit.
// --from-study FILE,... adds the runs of earlier studies (study.csv, or a weathering_series
// series_details.csv) to the fits; the grid studies then run only where their lists are given.
// --compressive-runs series fits Eq. (9) to the series' compression runs alone (the chain's own
// Rt/Rc at each time: a further pass after a series), not to the grid or the path's factors.
// --elastic-runs chain|all fits Eqs. (5)-(6) to the compression runs along the chain (study
// (d), series) instead of, or as well as, study (a)'s.
// --jobs N runs N tests side by side (one thread each); the results do not depend on it.
// Writes into DIR: study.csv (every run), coefficients.txt (the fitted set, key = value),
// fit_report.json (coefficients, fit quality, the chain's supported range with the set) and
// calibration.svg (each fit beside the paper's curve, four panels).
// study.csv grows as the runs finish (with sweep.json and sweep_runs.jsonl: the options and
// the finished runs); --resume continues an interrupted study; built with MPI, mpirun -n K
// spreads the runs (docs/sweeps.md).
#include "lithodem_include.hpp"

#include "../weathering_series/weathering_dem.hpp"
#include "program.hpp"
#include "program_checks.hpp"
#include "relation_fits.hpp"

#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>

namespace {

using namespace weathering_dem;

/// One run of the study.
struct run {
  std::string study;  // "ratio", "tensile", "compressive", "path", "path-tensile", "series",
                      // "series-tensile"
  weathering::jiang_micro_parameters m;
  double E = 0, nu = 0, sigma_c = 0, sigma_t = 0, seconds = 0;
  bool quasi_static = false;
};

/// Columns of a CSV header by name.
std::map<std::string, std::size_t> columns_of(const std::string& header) {
  std::map<std::string, std::size_t> c;
  std::istringstream is(header);
  std::string name;
  for (std::size_t k = 0; std::getline(is, name, ','); ++k) c[name] = k;
  return c;
}

/// The runs of an earlier study, read from its study.csv (examples/calibrate) or from the
/// series_details.csv of weathering_series (one compression and one tension run along the
/// chain per time: studies "series" and "series-tensile", which the fits treat as study (d)'s
/// "path" and "path-tensile"). \throws io_error naming the file.
std::vector<run> read_runs(const std::string& file,
                           const weathering::jiang_micro_parameters& base) {
  std::ifstream in(file);
  if (!in) throw io_error("cannot read --from-study file '" + file + "'");
  std::string line;
  std::getline(in, line);
  const auto col = columns_of(line);
  auto need = [&](const char* name) {
    const auto it = col.find(name);
    if (it == col.end())
      throw io_error("--from-study file '" + file + "': no column '" + name +
                     "' (expected calibrate's study.csv or weathering_series' series_details.csv)");
    return it->second;
  };
  const bool series = col.count("time_ka") > 0;
  std::vector<run> runs;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::vector<std::string> f;
    std::istringstream is(line);
    for (std::string x; std::getline(is, x, ',');) f.push_back(x);
    auto num = [&](const char* name) {
      const std::size_t k = need(name);
      if (k >= f.size())
        throw io_error("--from-study file '" + file + "': short line '" + line + "'");
      return std::stod(f[k]);
    };
    weathering::jiang_micro_parameters m = base;
    m.kn = num("kn_N_per_m");
    m.ks = num("ks_over_kn") * m.kn;
    m.rt = num("Rt_N");
    m.rc = num("Rc_N");
    if (series) {
      run u{"series",
            m,
            num("E_dem_Pa"),
            num("nu_dem"),
            num("sigma_c_dem_Pa"),
            0,
            num("ucs_s"),
            num("ucs_quasi_static") != 0};
      run d{"series-tensile",
            m,
            num("E_tension_dem_Pa"),
            0,
            0,
            num("sigma_t_dem_Pa"),
            num("tension_s"),
            num("tension_quasi_static") != 0};
      runs.push_back(u);
      runs.push_back(d);
    } else {
      run r{f.at(need("study")), m,
            num("E_Pa"),         num("nu"),
            num("sigma_c_Pa"),   num("sigma_t_Pa"),
            num("seconds"),      num("quasi_static") != 0};
      runs.push_back(r);
    }
  }
  return runs;
}

/// Tension runs: study (b) and those along the chain.
bool is_tension(const run& r) {
  return r.study == "tensile" || r.study == "path-tensile" || r.study == "series-tensile";
}

/// Tension runs along the chain (study (d) with --path-tension, or a series).
bool is_tension_along_chain(const run& r) {
  return r.study == "path-tensile" || r.study == "series-tensile";
}

/// Compression runs along the chain (study (d), or a series).
bool is_compression_along_chain(const run& r) { return r.study == "path" || r.study == "series"; }

/// Writes study.csv with the runs \p runs (atomically: rewritten after every finished run, it
/// holds every finished run at any moment).
void write_study(const fs::path& out, const std::vector<run>& runs) {
  std::ostringstream f;
  f << "study,ks_over_kn,kn_N_per_m,Rt_N,Rc_N,Rt_over_Rc,E_Pa,nu,sigma_c_Pa,sigma_t_Pa,quasi_"
       "static,seconds\n";
  f.precision(17);  // every bit: --from-study refits exactly
  for (const run& r : runs)
    f << r.study << ',' << r.m.ks_over_kn() << ',' << r.m.kn << ',' << r.m.rt << ',' << r.m.rc
      << ',' << r.m.rt_over_rc() << ',' << r.E << ',' << r.nu << ',' << r.sigma_c << ','
      << r.sigma_t << ',' << r.quasi_static << ',' << r.seconds << '\n';
  sweep::write_file_atomic(out / "study.csv", f.str());
}

/// The run \p r with the measured values of the sweep result \p j.
run with_result(run r, const nlohmann::json& j) {
  r.E = sweep::to_double(j.at("E"));
  r.nu = sweep::to_double(j.at("nu"));
  r.sigma_c = sweep::to_double(j.at("sigma_c"));
  r.sigma_t = sweep::to_double(j.at("sigma_t"));
  r.seconds = sweep::to_double(j.at("seconds"));
  r.quasi_static = j.at("quasi_static").get<bool>();
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  sweep::context ctx(argc, argv);
  std::size_t particles = 300;
  std::uint64_t seed = 1;
  std::string out = "calibrate_out";
  std::string load_sample;
  std::string name;
  bool quick = false;
  std::vector<double> ratios{0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9};
  std::vector<double> rt_factors{0.5, 0.75, 1.0, 1.25, 1.5};
  // Rt/Rc down to 1e-4: with a lithodem set, Eq. (14) asks for Rt/Rc of about 2e-3 at t = 0
  // and 1e-4 at 12 ka (docs/weathering.md, section 10); the fit must cover what the chain uses.
  std::vector<double> strength_ratios{0.0001, 0.0003, 0.001, 0.003, 0.01, 0.1};
  std::vector<double> sc_ratios{0.5, 0.7};
  std::vector<double> sc_rt_factors{0.6, 1.0};
  std::vector<double> path_times;
  std::vector<double> path_rho_factors{0.5, 1.0, 2.0};
  std::string path_prior;
  std::string path_rock = "basalt";
  std::string path_chain = "fitted";
  bool path_tension = false;
  std::string compressive_runs = "all";
  std::string elastic_runs = "ratio";
  std::vector<std::string> from_study;
  int jobs = 1;
  bool overwrite = false;
  bool resume = false;
  long long stop_after_runs = 0;
  lab::compression_params cp;
  lab::tension_params tp;
  CLI::App app{"calibrate: parametric DEM study and fit of the macro-micro relations, Eqs. "
               "(5)-(10) (lithodem " +
               std::string(lithodem::version_string) + ")"};
  app.add_option("-n,--particles", particles, "discs of the study's sample")
      ->check(CLI::Range(std::size_t{50}, std::size_t{2000000}))
      ->capture_default_str();
  app.add_option("--seed", seed, "seed of the sample generation")
      ->check(program::count_in(0, std::numeric_limits<long long>::max()))
      ->capture_default_str();
  app.add_option("--out", out, "output folder (a new one, or see --overwrite)")
      ->capture_default_str();
  app.add_flag("--overwrite", overwrite, "replace the results of an earlier run in --out");
  sweep::add_resume_options(app, resume, stop_after_runs, "study");
  app.add_option("--name", name,
                 "name of the coefficient set (default: lithodem-<N>discs-seed<S>)");
  app.add_option("--load-sample", load_sample, "use this saved sample instead of preparing one")
      ->check(CLI::ExistingFile);
  app.add_flag("--quick", quick, "smoke variant: 100 discs, 3 + 2 + 2 runs");
  app.add_option("--ratios", ratios, "ks/kn of study (a); their range is the calibration range")
      ->delimiter(',')
      ->check(program::non_empty())
      ->capture_default_str();
  app.add_option("--rt-factors", rt_factors, "Rt / Rt0 of study (b)")
      ->delimiter(',')
      ->check(program::non_empty())
      ->capture_default_str();
  app.add_option("--strength-ratios", strength_ratios, "Rt/Rc of study (c)")
      ->delimiter(',')
      ->check(program::non_empty())
      ->capture_default_str();
  app.add_option("--sc-ratios", sc_ratios, "ks/kn of study (c)")
      ->delimiter(',')
      ->check(program::non_empty())
      ->capture_default_str();
  app.add_option("--sc-rt-factors", sc_rt_factors, "Rt / Rt0 of study (c)")
      ->delimiter(',')
      ->check(program::non_empty())
      ->capture_default_str();
  app.add_option("--path-times", path_times,
                 "study (d): compression at the chain's micro-parameters at these times (ka), with "
                 "the fitted "
                 "(5)-(7) and the (9) of --path-prior")
      ->delimiter(',')
      ->check(program::non_empty());
  app.add_option("--path-rho-factors", path_rho_factors,
                 "study (d): Rt/Rc of the chain times each factor")
      ->delimiter(',')
      ->check(program::non_empty())
      ->capture_default_str();
  app.add_option("--path-prior", path_prior,
                 "study (d): coefficient set (paper or FILE) whose k_0, k_1 place Rt/Rc (default: "
                 "the fit of study (c))");
  app.add_option("--path-chain", path_chain,
                 "study (d): 'fitted' ((5)-(7) of this study, (9) of --path-prior) or 'prior' (the "
                 "whole --path-prior set)")
      ->check(CLI::IsMember({"fitted", "prior"}))
      ->capture_default_str();
  app.add_flag("--path-tension", path_tension,
               "study (d): also a direct tension test at each time; Eq. (7) is then fitted to "
               "these alone");
  app.add_option("--from-study", from_study,
                 "runs of earlier studies (study.csv of calibrate, series_details.csv of "
                 "weathering_series) "
                 "added to the fits; the grid studies (a)-(c) then run only where their lists are "
                 "given")
      ->delimiter(',')
      ->check(CLI::ExistingFile);
  app.add_option(
         "--compressive-runs", compressive_runs,
         "runs Eq. (9) is fitted to: 'all' (studies (c), (d) and series read with --from-study) or "
         "'series' (only the compression runs of series_details.csv files: the chain's own Rt/Rc)")
      ->check(CLI::IsMember({"all", "series"}))
      ->capture_default_str();
  app.add_option("--elastic-runs", elastic_runs,
                 "runs Eqs. (5)-(6) are fitted to: 'ratio' (study (a)), 'chain' (the compression "
                 "runs along "
                 "the chain: study (d) and series read with --from-study) or 'all'")
      ->check(CLI::IsMember({"ratio", "chain", "all"}))
      ->capture_default_str();
  app.add_option("--path-rock", path_rock, "study (d): basalt or rhyolite")
      ->check(CLI::IsMember({"basalt", "rhyolite"}))
      ->capture_default_str();
  app.add_option("--strain-rate-ucs", cp.strain_rate,
                 "axial strain rate of the compression tests (1/s)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--strain-rate-tension", tp.strain_rate,
                 "axial strain rate of the tension tests (1/s)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("-j,--jobs", jobs,
                 "runs side by side (on each MPI rank), one thread each (results do not depend "
                 "on it)")
      ->check(program::thread_count())
      ->capture_default_str();
  program::add_version(app, "calibrate");

  // One run of the study (also on the other MPI ranks, which know only the command line, the
  // sample and the run's spec).
  const sweep::run_function run_one =
      [&](const nlohmann::json& spec, const fs::path& sample, const fs::path&) {
    const weathering::jiang_micro_parameters m = micro_from_json(spec.at("micro"));
    const std::string study = spec.at("study").get<std::string>();
    sweep::run_output o;
    if (is_tension(run{study, m})) {
      const test_outcome t = run_tension(sample, m, tp);
      o.result = {{"E", sweep::number(t.summary.elastic.E)},
                  {"nu", sweep::number(t.summary.elastic.nu)},
                  {"sigma_c", 0.0},
                  {"sigma_t", sweep::number(t.summary.peak.stress)},
                  {"seconds", sweep::number(t.seconds)},
                  {"quasi_static", t.summary.quasi_static}};
    } else {
      const test_outcome t = run_compression(sample, m, cp);
      o.result = {{"E", sweep::number(t.summary.elastic.E)},
                  {"nu", sweep::number(t.summary.elastic.nu)},
                  {"sigma_c", sweep::number(t.summary.peak.stress)},
                  {"sigma_t", 0.0},
                  {"seconds", sweep::number(t.seconds)},
                  {"quasi_static", t.summary.quasi_static && t.summary.elastic_ok}};
    }
    return o;
  };

  const int status = program::run_main("calibrate", app, argc, argv, [&]() -> int {
    ctx.check_launch();
    if (ctx.worker()) return ctx.serve(run_one);
    sweep::refuse_resume_and_overwrite(resume, overwrite, "study");
    if (quick) {
      if (app.count("--particles") == 0) particles = 100;
      // ks/kn up to 0.7 only: at 100 discs a ks/kn = 1 sample may fail inside the E window
      // (E 10 GPa, nu 3 in one realisation) and spoil the three-point fit of Eq. (5).
      ratios = {0.4, 0.55, 0.7};
      rt_factors = {0.5, 1.0};
      strength_ratios = {0.03, 0.1};
      sc_ratios = {0.7};
      sc_rt_factors = {1.0};
    }
    if (name.empty())
      name = "lithodem-" + std::to_string(particles) + "discs-seed" + std::to_string(seed);

    {
      const auto t_start = std::chrono::steady_clock::now();
      auto require = [](const std::vector<double>& v, std::size_t n, const char* flag) {
        if (v.size() < n)
          throw invalid_parameter(std::string(flag) + ": number of values", double(v.size()),
                                  ">= " + std::to_string(n));
        for (double x : v) check::positive(flag, x);
      };
      // Study (d) replaces the grid of study (c) unless --strength-ratios is given as well;
      // with --from-study each grid study runs only if its list is given.
      const bool path = !path_times.empty();
      const bool from = !from_study.empty();
      const bool run_a = !from || app.count("--ratios") > 0;
      const bool run_b = !from || app.count("--rt-factors") > 0;
      const bool grid_c = (!path && !from) || app.count("--strength-ratios") > 0;
      if (run_a) require(ratios, 3, "--ratios");
      if (run_b) require(rt_factors, 1, "--rt-factors");
      if (path_chain == "prior" && path_prior.empty())
        throw invalid_parameter("--path-prior", std::numeric_limits<double>::quiet_NaN(),
                                "a coefficient set (paper or FILE): --path-chain prior follows its "
                                "chain");
      if (grid_c) {
        require(strength_ratios, 2, "--strength-ratios");
        require(sc_ratios, 1, "--sc-ratios");
        require(sc_rt_factors, 1, "--sc-rt-factors");
        for (double x : strength_ratios)
          if (x >= 1)
            throw invalid_parameter("--strength-ratios (Rt/Rc)", x,
                                    "< 1 (the Jiang bond needs Rc > Rt)");
      }
      if (path) {
        require(path_rho_factors, 1, "--path-rho-factors");
        for (double t : path_times)
          if (!(t >= 0)) throw invalid_parameter("--path-times (ka)", t, ">= 0");
        if (!grid_c && !from && path_prior.empty())
          throw invalid_parameter("--path-prior", std::numeric_limits<double>::quiet_NaN(),
                                  "a coefficient set (paper or FILE): study (c) does not run, so "
                                  "its fit cannot "
                                  "place Rt/Rc along the chain");
        if (!grid_c && !from && path_times.size() * path_rho_factors.size() < 2)
          throw invalid_parameter("--path-times x --path-rho-factors: number of runs",
                                  double(path_times.size() * path_rho_factors.size()),
                                  ">= 2 (Eq. (9) has two coefficients)");
      }
      // Every input read and every output folder checked before the first DEM run.
      if (!path_prior.empty() && path_prior != "paper") {
        program::check_input_file("--path-prior", path_prior);
        try {
          (void)load_coefficient_set(path_prior);
        } catch (const lithodem::error& e) {
          throw program::usage_error("--path-prior = '" + path_prior + "': " + e.what());
        }
      }
      const weathering::jiang_micro_parameters base = lab::paper_basalt_micro(0.0);
      std::vector<run> runs;
      for (const std::string& f : from_study) {
        std::vector<run> r;
        try {
          r = read_runs(f, base);
        } catch (const lithodem::error& e) {
          throw program::usage_error(e.what());  // names the file and what is wrong
        } catch (const std::exception& e) {      // a number that does not parse (std::stod)
          throw program::usage_error("--from-study = '" + f + "': " + e.what());
        }
        std::printf("--from-study %s: %zu runs\n", f.c_str(), r.size());
        runs.insert(runs.end(), r.begin(), r.end());
      }
      if (!load_sample.empty()) {
        program::check_input_file("--load-sample", load_sample);
        if (fs::exists(load_sample + ".json"))
          program::check_json_file("--load-sample", load_sample + ".json");
        if (overwrite &&
            fs::weakly_canonical(fs::path(load_sample)).parent_path() == fs::weakly_canonical(out))
          throw program::usage_error(
              "--load-sample = '" + load_sample + "' lies in --out = '" + out +
              "', which --overwrite clears: give another --out or move the sample");
      }
      sweep::refuse_unclaimed_sweep(out, resume, overwrite);
      program::prepare_output_folder("--out", out, overwrite, resume,
                                     {"coefficients.txt", "fit_report.json", "study.csv",
                                      "calibration.svg", "sample.ckpt*", sweep::manifest_name,
                                      sweep::registry_name});
      // The options that define the runs and the fits: a resume must give the same.
      sweep::options physics;
      physics.add("--particles", static_cast<std::uint64_t>(particles));
      physics.add("--seed", seed);
      physics.add("--name", name);
      physics.add("--load-sample", load_sample);
      physics.add("--quick", quick);
      physics.add("--ratios", ratios);
      physics.add("--rt-factors", rt_factors);
      physics.add("--strength-ratios", strength_ratios);
      physics.add("--sc-ratios", sc_ratios);
      physics.add("--sc-rt-factors", sc_rt_factors);
      physics.add("--path-times", path_times);
      physics.add("--path-rho-factors", path_rho_factors);
      physics.add("--path-prior", path_prior);
      physics.add("--path-chain", path_chain);
      physics.add("--path-tension", path_tension);
      physics.add("--path-rock", path_rock);
      physics.add("--from-study", from_study);
      physics.add("--compressive-runs", compressive_runs);
      physics.add("--elastic-runs", elastic_runs);
      physics.add("--strain-rate-ucs", cp.strain_rate);
      physics.add("--strain-rate-tension", tp.strain_rate);
      ctx.open(out, "calibrate", physics, resume);
      ctx.stop_after(static_cast<std::size_t>(stop_after_runs));
      if (!resume) program::write_config(app, out);  // a resumed sweep keeps the run's own
      const weathering::macro_micro_coefficients paper = weathering::paper::coefficients();
      const double d50 = paper.d50;  // the study's sample has the paper's PSD (lab::paper_sample)
      std::printf("calibration study around the paper's basalt at t = 0: kn = %.4g N/m, ks/kn = "
                  "%.4f, Rt = %.4g N, "
                  "Rt/Rc = %.4g\n",
                  base.kn, base.ks_over_kn(), base.rt, base.rt_over_rc());
      fs::path sample = load_sample;
      double prep_s = 0;
      if (sample.empty() && (run_a || run_b || grid_c || path)) {
        sample = fs::path(out) / "sample.ckpt";
        if (!(resume && fs::exists(sample)))
          prep_s = prepare_sample(particles, seed, base, sample, false);
      }
      ctx.share_sample(sample);
      const std::size_t total =
          runs.size() + (run_a ? ratios.size() : 0) + (run_b ? rt_factors.size() : 0) +
          (grid_c ? strength_ratios.size() * sc_ratios.size() * sc_rt_factors.size() : 0) +
          path_times.size() * (path_rho_factors.size() + (path_tension ? 1 : 0));
      std::size_t done = runs.size();
      auto report = [&](const run& r) {
        std::printf("[%zu/%zu] %-12s ks/kn = %.3f, Rt = %.4g N, Rt/Rc = %.4g: ", done, total,
                    r.study.c_str(), r.m.ks_over_kn(), r.m.rt, r.m.rt_over_rc());
        if (is_tension(r)) std::printf("sigma_t = %.4g MPa", units::to_MPa(r.sigma_t));
        else
          std::printf("E = %.4g GPa, nu = %.4f, sigma_c = %.4g MPa", units::to_GPa(r.E), r.nu,
                      units::to_MPa(r.sigma_c));
        std::printf(" (%.1f s%s)\n", r.seconds, r.quasi_static ? "" : ", not quasi-static");
        std::fflush(stdout);
      };
      // Runs a list of tests (--jobs side by side on each MPI rank) and appends them to runs in
      // list order, so that study.csv and the fits do not depend on --jobs or the ranks.
      // study.csv is rewritten after every finished run; an interrupt writes what is finished
      // and a fit_report.json marked incomplete, and ends with status 3.
      auto execute = [&](const std::vector<run>& list) {
        std::vector<nlohmann::json> specs;
        for (const run& r : list)
          specs.push_back({{"study", r.study}, {"micro", micro_to_json(r.m)}});
        auto finished = [&](const std::vector<std::optional<nlohmann::json>>& res) {
          std::vector<run> v = runs;
          for (std::size_t i = 0; i < list.size(); ++i)
            if (res[i]) v.push_back(with_result(list[i], *res[i]));
          return v;
        };
        const auto res =
            ctx.execute(specs, jobs, run_one,
                        [&](std::size_t i, const std::vector<std::optional<nlohmann::json>>& r) {
          ++done;
          report(with_result(list[i], *r[i]));
          write_study(out, finished(r));
            });
        write_study(out, finished(res));
        if (ctx.interrupted()) {
          nlohmann::ordered_json rep;
          rep["complete"] = false;
          rep["incomplete_reason"] = ctx.stop_message();
          rep["name"] = name;
          rep["finished_runs"] = ctx.finished_runs();
          sweep::write_file_atomic(fs::path(out) / "fit_report.json", rep.dump(2) + "\n");
          throw program::interrupted(ctx.stop_message());
        }
        runs = finished(res);
      };
      {
        std::vector<run> list;
        // (a) ks/kn
        for (double r : run_a ? ratios : std::vector<double>{}) {
          weathering::jiang_micro_parameters m = base;
          m.ks = r * m.kn;
          list.push_back({"ratio", m});
        }
        // (b) Rt at fixed Rt/Rc
        for (double f : run_b ? rt_factors : std::vector<double>{}) {
          weathering::jiang_micro_parameters m = base;
          m.rt = f * base.rt;
          m.rc = f * base.rc;
          list.push_back({"tensile", m});
        }
        // (c) Rt/Rc for several ks/kn and Rt
        if (grid_c)
          for (double r : sc_ratios)
            for (double f : sc_rt_factors)
              for (double rho : strength_ratios) {
                weathering::jiang_micro_parameters m = base;
                m.ks = r * m.kn;
                m.rt = f * base.rt;
                m.rc = m.rt / rho;
                list.push_back({"compressive", m});
              }
        execute(list);
      }

      // Fits of (5)-(7). Eq. (7) is fitted to the tension runs along the chain where there are
      // any (study (d) with --path-tension, or a series read with --from-study): sigma_t/Rt
      // depends on the other micro-parameters too (Rt/Rc, ks/kn), and the chain's are not
      // study (b)'s base state (docs/weathering.md, section 10).
      std::vector<double> ra, ea, na, rtb, stb;
      auto tensile_points = [&] {
        const bool along = std::any_of(runs.begin(), runs.end(), is_tension_along_chain);
        rtb.clear();
        stb.clear();
        for (const run& r : runs)
          if (along ? is_tension_along_chain(r) : r.study == "tensile") {
            rtb.push_back(r.m.rt);
            stb.push_back(r.sigma_t);
          }
      };
      auto elastic_point = [&](const run& r) {
        const bool ratio = r.study == "ratio";
        if (elastic_runs == "ratio") return ratio;
        return is_compression_along_chain(r) || (elastic_runs == "all" && ratio);
      };
      auto elastic_points = [&] {
        ra.clear();
        ea.clear();
        na.clear();
        for (const run& r : runs) {
          if (!elastic_point(r)) continue;
          // A 2D Poisson's ratio outside (0, 1), or E <= 0, is no elastic measurement: the
          // sample failed inside the E window (seen with 100 discs at ks/kn 0.9-1). Fitting it
          // would give garbage coefficients; say which run and what to change instead.
          if (!(r.nu > 0 && r.nu < 1) || !(r.E > 0)) {
            std::ostringstream os;
            os << "the " << r.study << " run at ks/kn = " << r.m.ks_over_kn()
               << " gave E = " << units::to_GPa(r.E) << " GPa, nu = " << r.nu
               << ": not an elastic measurement (a 2D nu lies in (0, 1)); the sample "
               << "failed inside the E window. Use more particles, a lower --ratios maximum or a "
                  "lower strain rate";
            throw std::domain_error(os.str());
          }
          ra.push_back(r.m.ks_over_kn());
          ea.push_back(r.E / r.m.kn);
          na.push_back(r.nu);
        }
      };
      elastic_points();
      tensile_points();
      // With --elastic-runs chain, (5)-(6) are fitted after study (d) (below); before it they
      // are needed only where (d) follows the chain of this study's own fits.
      const bool deferred_elastic =
          elastic_runs == "chain" && path && path_chain == "prior" && ra.size() < 3;
      relation_fits::modulus_fit fe =
          deferred_elastic ? relation_fits::modulus_fit{} : relation_fits::fit_modulus(ra, ea, d50);
      relation_fits::poisson_fit fn =
          deferred_elastic ? relation_fits::poisson_fit{} : relation_fits::fit_poisson(ra, na);
      // Without tension runs yet, (7) can wait for study (d)'s own (--path-tension) when the
      // chain is the prior's (--path-chain prior); otherwise the fit names what is missing.
      const bool deferred_tension = rtb.empty() && path && path_tension && path_chain == "prior";
      relation_fits::tensile_fit ft = deferred_tension ? relation_fits::tensile_fit{}
                                                       : relation_fits::fit_tensile(rtb, stb, d50);
      auto compressive_points = [&](std::vector<double>& lnc, std::vector<double>& kc) {
        lnc.clear();
        kc.clear();
        for (const run& r : runs)
          if (compressive_runs == "series"
                  ? r.study == "series"
                  : r.study == "compressive" || is_compression_along_chain(r)) {
            lnc.push_back(std::log(r.m.rt_over_rc()));
            kc.push_back(r.sigma_c * d50 * d50 / r.m.rt);
          }
      };
      auto with_fits = [&](double k0, double k1, const std::string& set_name) {
        weathering::macro_micro_coefficients s;
        s.name = set_name;
        s.d50 = d50;
        s.modulus_c = fe.c;
        s.modulus_q = fe.q;
        s.modulus_p = fe.p;
        s.poisson_a = fn.a;
        s.poisson_b = fn.b;
        s.poisson_c = fn.c;
        s.tensile_c = ft.c;
        s.compressive_k0 = k0;
        s.compressive_k1 = k1;
        // The calibration range of ks/kn: the span of the ks/kn study's runs.
        s.ratio_min = *std::min_element(ra.begin(), ra.end());
        s.ratio_max = *std::max_element(ra.begin(), ra.end());
        s.validate();
        return s;
      };
      std::vector<double> lnc, kc;
      // (d) Rt/Rc around the chain: the micro-parameters the weathering chain asks for at each
      // time with the (5)-(7) just fitted, which set kn, ks/kn and Rt, and a prior (9), which
      // places Rt/Rc; Rt/Rc is then varied by the factors around it. (9) is fitted where the
      // series will use it: along the chain, Rt/Rc, ks/kn and Rt move together (docs/weathering.md,
      // section 10), which a grid over them covers only coarsely.
      std::string prior_name;
      if (path) {
        double k0 = 0, k1 = 0;
        weathering::macro_micro_coefficients pr;
        if (!path_prior.empty()) {
          pr = load_coefficient_set(path_prior);
          k0 = pr.compressive_k0;
          k1 = pr.compressive_k1;
          prior_name = pr.name;
        } else {
          compressive_points(lnc, kc);
          const relation_fits::compressive_fit f0 = relation_fits::fit_compressive(lnc, kc);
          k0 = f0.k0;
          k1 = f0.k1;
          prior_name = "study (c)";
        }
        const bool whole_prior = path_chain == "prior";
        // The chain of study (d) with c_t of Eq. (7): the prior's or study (b)'s, then that of the
        // tension runs along the chain once they are done.
        double c_t = whole_prior ? pr.tensile_c : ft.c;
        auto chain_with = [&] {
          weathering::macro_micro_coefficients s =
              whole_prior ? pr : with_fits(k0, k1, name + "-prior");
          s.tensile_c = c_t;
          return weathering::weathering_chain(weathering::paper::macro_laws(),
                                              weathering::macro_micro_relations(s),
                                              rock_by_name(path_rock));
        };
        if (whole_prior)
          std::printf("study (d): %s chain of the set %s\n", path_rock.c_str(), prior_name.c_str());
        else
          std::printf("study (d): %s chain with the (5)-(7) fitted here and k_0 = %.5g, k_1 = %.5g "
                      "of %s\n",
                      path_rock.c_str(), k0, k1, prior_name.c_str());
        if (path_tension) {
          // First the tension runs at the chain's micro-parameters, and Eq. (7) refitted to them
          // alone; the compression runs then use the Rt of that Eq. (7), which is the Rt the
          // fitted set will ask for (Eq. (9) is fitted where the series will use it).
          const weathering::weathering_chain chain = chain_with();
          std::vector<run> list;
          for (double t : path_times)
            list.push_back({"path-tensile", chain.micro(units::from_ka(t))});
          std::fflush(stdout);
          execute(list);
          tensile_points();
          ft = relation_fits::fit_tensile(rtb, stb, d50);
          c_t = ft.c;
          std::printf("study (d): Eq. (7) refitted to the tension runs along the chain: c_t = "
                      "%.5g\n",
                      ft.c);
        }
        const weathering::weathering_chain chain = chain_with();
        std::vector<run> list;
        for (double t : path_times) {
          const weathering::jiang_micro_parameters at = chain.micro(units::from_ka(t));
          for (double f : path_rho_factors) {
            weathering::jiang_micro_parameters m = at;
            m.rc = m.rt / (at.rt_over_rc() * f);
            if (!(m.rc > m.rt))
              throw invalid_parameter("--path-rho-factors (Rt/Rc of the chain at " +
                                          std::to_string(t) + " ka times it)",
                                      at.rt_over_rc() * f, "< 1 (the Jiang bond needs Rc > Rt)");
            list.push_back({"path", m});
          }
        }
        std::fflush(stdout);
        execute(list);
      }
      if (elastic_runs != "ratio" && path) {
        elastic_points();
        fe = relation_fits::fit_modulus(ra, ea, d50);
        fn = relation_fits::fit_poisson(ra, na);
      }
      compressive_points(lnc, kc);
      if (lnc.size() < 2)
        throw invalid_parameter(
            "--compressive-runs " + compressive_runs + ": compression runs for Eq. (9)",
            double(lnc.size()),
            compressive_runs == "series"
                ? ">= 2 (give a series_details.csv of weathering_series with --from-study)"
                : ">= 2 (Eq. (9) has two coefficients)");
      const relation_fits::compressive_fit fc = relation_fits::fit_compressive(lnc, kc);
      weathering::macro_micro_coefficients c = with_fits(fc.k0, fc.k1, name);
      // The Rt/Rc range of Eq. (9): the span of the compression runs it is fitted to (the chain
      // refuses Rt/Rc outside it, docs/weathering.md, "Domain guard").
      c.strength_ratio_min = std::exp(*std::min_element(lnc.begin(), lnc.end()));
      c.strength_ratio_max = std::exp(*std::max_element(lnc.begin(), lnc.end()));
      c.validate();
      {
        std::ostringstream f;
        f << "# fitted by examples/calibrate: " << particles << " discs, seed " << seed << ", "
          << runs.size() << " runs\n";
        // The fits' uncertainty (relation_fits.hpp): standard errors, RSS, dof and R^2.
        f << "# Eq. (5): "
          << relation_fits::describe(fe.fit, {"modulus_c", "modulus_q", "modulus_p"})
          << "\n# Eq. (6): "
          << relation_fits::describe(fn.fit, {"poisson_a", "poisson_b", "poisson_c"})
          << "\n# Eq. (7): " << relation_fits::describe(ft.fit, {"tensile_c"}) << "\n# Eq. (9): "
          << relation_fits::describe(fc.fit, {"compressive_k0", "compressive_k1"}) << "\n";
        weathering::write_coefficients(f, c);
        sweep::write_file_atomic(fs::path(out) / "coefficients.txt", f.str());
      }
      write_study(out, runs);
      auto qj = [](const relation_fits::quality& q) {
        return nlohmann::json{{"rms", q.rms},
                              {"rms_relative", q.rms_relative},
                              {"r_squared", q.r_squared},
                              {"points", q.points},
                              {"rss", q.rss},
                              {"dof", q.dof},
                              {"exactly_determined", q.exactly_determined()},
                              {"standard_errors", q.standard_errors}};
      };
      nlohmann::ordered_json rep;
      rep["complete"] = true;
      rep["name"] = name;
      rep["particles"] = particles;
      rep["seed"] = seed;
      rep["runs"] = runs.size();
      rep["eq5_modulus"] = {{"modulus_c", fe.c},
                            {"modulus_q", fe.q},
                            {"modulus_p", fe.p},
                            {"p_at_search_bound", fe.p_at_search_bound},
                            {"quality_E_over_kn", qj(fe.fit)},
                            {"runs", elastic_runs}};
      rep["eq6_poisson"] = {{"poisson_a", fn.a},
                            {"poisson_b", fn.b},
                            {"poisson_c", fn.c},
                            {"c_at_search_bound", fn.c_at_search_bound},
                            {"quality_nu", qj(fn.fit)}};
      rep["eq7_tensile"] = {{"tensile_c", ft.c}, {"quality_sigma_t_Pa", qj(ft.fit)}};
      rep["eq9_compressive"] = {{"compressive_k0", fc.k0},
                                {"compressive_k1", fc.k1},
                                {"quality_k_d50sq", qj(fc.fit)},
                                {"runs", compressive_runs}};
      rep["strain_rate"] = {{"compression", cp.strain_rate}, {"tension", tp.strain_rate}};
      if (path)
        rep["path_study"] = {
            {"rock", path_rock},   {"times_ka", path_times}, {"rho_factors", path_rho_factors},
            {"prior", prior_name}, {"chain", path_chain},    {"tension", path_tension},
            {"grid_c", grid_c}};
      if (from) rep["from_study"] = from_study;
      std::printf("\nfitted coefficient set '%s' (paper's in brackets):\n", name.c_str());
      std::printf("  Eq. (5) c_E = %.4g [%.4g], q_E = %.4g [%.4g], p_E = %.4g [%.4g]; rms %.2f %% "
                  "of E/kn%s\n",
                  fe.c, paper.modulus_c, fe.q, paper.modulus_q, fe.p, paper.modulus_p,
                  100 * fe.fit.rms_relative,
                  fe.p_at_search_bound ? " (p_E at the search bound)" : "");
      std::printf("          %s\n", relation_fits::describe(fe.fit, {"c_E", "q_E", "p_E"}).c_str());
      std::printf("  Eq. (6) a = %.4g [%.4g], b = %.4g [%.4g], c = %.4g [%.4g]; rms %.4f in nu%s\n",
                  fn.a, paper.poisson_a, fn.b, paper.poisson_b, fn.c, paper.poisson_c, fn.fit.rms,
                  fn.c_at_search_bound ? " (c at the search bound)" : "");
      std::printf("          %s\n", relation_fits::describe(fn.fit, {"a", "b", "c"}).c_str());
      std::printf("  Eq. (7) c_t = %.5g [%.5g]; rms %.2f %% of sigma_t\n", ft.c, paper.tensile_c,
                  100 * ft.fit.rms_relative);
      std::printf("          %s\n", relation_fits::describe(ft.fit, {"c_t"}).c_str());
      std::printf("  Eq. (9) k0 = %.5g [%.5g], k1 = %.5g [%.5g]; rms %.2f %% of sigma_c d50^2/Rt\n",
                  fc.k0, paper.compressive_k0, fc.k1, paper.compressive_k1,
                  100 * fc.fit.rms_relative);
      std::printf("          %s\n", relation_fits::describe(fc.fit, {"k0", "k1"}).c_str());
      std::printf("  calibration range ks/kn in [%g, %g], Rt/Rc in [%g, %g]\n", c.ratio_min,
                  c.ratio_max, c.strength_ratio_min, c.strength_ratio_max);
      for (const char* rock : {"basalt", "rhyolite"}) {
        const weathering::weathering_chain chain(weathering::paper::macro_laws(),
                                                 weathering::macro_micro_relations(c),
                                                 rock_by_name(rock));
        const auto& sr = chain.supported_range();
        const bool empty = !(sr.hi >= sr.lo);
        rep["supported_time_ka"][rock] = {units::to_ka(sr.lo), units::to_ka(sr.hi)};
        rep["limited_by"][rock] = chain.range_limited_by();
        std::printf("  chain with this set, %s: supported t in [%g, %g] ka (limited by %s)%s\n",
                    rock, units::to_ka(sr.lo), units::to_ka(sr.hi),
                    chain.range_limited_by().c_str(),
                    empty || sr.lo > 0 || sr.hi < units::from_ka(12.0)
                        ? "  -- does not cover [0, 12] ka"
                        : "");
      }
      rep["timing_s"] = {{"preparation", prep_s}, {"total", seconds_since(t_start)}};
      sweep::write_file_atomic(fs::path(out) / "fit_report.json", rep.dump(2) + "\n");

      // Figures: each fit beside the paper's curve.
      const relation_fits::modulus_fit pe{paper.modulus_c, paper.modulus_q,
                                          paper.modulus_p, d50,
                                          false,           {}};
      const relation_fits::poisson_fit pn{
          paper.poisson_a, paper.poisson_b, paper.poisson_c, false, {}};
      auto curve =
          [](double lo, double hi, auto f, std::string label, const char* color, bool dashed) {
        plot_series s;
        for (int i = 0; i <= 100; ++i) {
          const double x = lo + (hi - lo) * i / 100.0;
          s.x.push_back(x);
          s.y.push_back(f(x));
        }
        s.label = std::move(label);
        s.color = color;
        s.dashed = dashed;
        return s;
      };
      auto points =
          [](std::vector<double> x, std::vector<double> y, std::string label, const char* color) {
        plot_series s{std::move(x), std::move(y), std::move(label), color, false, true, false};
        return s;
      };
      const double rlo = std::min(c.ratio_min, 0.3), rhi = std::max(c.ratio_max, 0.9);
      std::vector<plot_panel> p(4);
      p[0] = {"(a) Eq. (5): E/kn against ks/kn (Fig. 9)",
              "ks/kn",
              "E/kn (-, per m thickness)",
              {points(ra, ea, "DEM (lithodem)", "#d62728"),
               curve(rlo, rhi, fe, "fit", "#d62728", false),
               curve(rlo, rhi, pe, "paper's Eq. (5)", "#1f77b4", true)}};
      p[1] = {"(b) Eq. (6): nu against ks/kn (Fig. 10)",
              "ks/kn",
              "nu",
              {points(ra, na, "DEM (lithodem)", "#d62728"),
               curve(rlo, rhi, fn, "fit", "#d62728", false),
               curve(rlo, rhi, pn, "paper's Eq. (6)", "#1f77b4", true)}};
      std::vector<double> rtk, stm;
      for (std::size_t i = 0; i < rtb.size(); ++i)
        rtk.push_back(rtb[i] / 1e3), stm.push_back(units::to_MPa(stb[i]));
      const double rt_hi = *std::max_element(rtb.begin(), rtb.end()) * 1.1;
      p[2] = {"(c) Eq. (7): sigma_t against Rt (Fig. 11)",
              "Rt (kN)",
              "sigma_t (MPa)",
              {points(rtk, stm, "DEM (lithodem)", "#d62728"),
               curve(
                   0, rt_hi / 1e3, [&](double x) { return units::to_MPa(ft(x * 1e3)); }, "fit",
                   "#d62728", false),
               curve(
                   0, rt_hi / 1e3,
                   [&](double x) { return units::to_MPa(x * 1e3 / (paper.tensile_c * d50 * d50)); },
                   "paper's Eq. (7)", "#1f77b4", true)}};
      const double llo = *std::min_element(lnc.begin(), lnc.end()),
                   lhi = *std::max_element(lnc.begin(), lnc.end());
      std::vector<plot_series> pc;
      std::size_t k = 0;
      for (double r : grid_c ? sc_ratios : std::vector<double>{})
        for (double f : sc_rt_factors) {
          plot_series s;
          for (const run& x : runs)
            if (x.study == "compressive" && std::abs(x.m.ks_over_kn() - r) < 1e-9 &&
                std::abs(x.m.rt - f * base.rt) < 1e-6 * base.rt) {
              s.x.push_back(std::log(x.m.rt_over_rc()));
              s.y.push_back(x.sigma_c * d50 * d50 / x.m.rt * 1e3);
            }
          char lab[64];
          std::snprintf(lab, sizeof lab, "ks/kn %.2g, Rt x %.2g", r, f);
          s.label = lab;
          s.color = palette(2 + k++);
          s.line = false;
          s.markers = true;
          pc.push_back(s);
        }
      {
        plot_series s;
        for (const run& x : runs)
          if (is_compression_along_chain(x)) {
            s.x.push_back(std::log(x.m.rt_over_rc()));
            s.y.push_back(x.sigma_c * d50 * d50 / x.m.rt * 1e3);
          }
        s.label = "along the chain (d)";
        s.color = "#000000";
        s.line = false;
        s.markers = true;
        if (!s.x.empty()) pc.push_back(s);
      }
      pc.push_back(curve(
          llo, lhi, [&](double x) { return 1e3 * fc(x); }, "fit", "#d62728", false));
      pc.push_back(curve(
          llo, lhi,
          [&](double x) { return 1e3 * (paper.compressive_k0 - paper.compressive_k1 * x); },
          "paper's Eq. (9)", "#1f77b4", true));
      p[3] = {"(d) Eqs. (8)-(10): sigma_c d50^2/Rt against ln(Rt/Rc) (Fig. 12)", "ln(Rt/Rc)",
              "sigma_c d50^2/Rt (x 1e-3)", pc};
      write_plot_svg(fs::path(out) / "calibration.svg", p);
      std::printf("time: sample %.1f s, study %.1f s in all\n", prep_s, seconds_since(t_start));
      std::printf("outputs in %s: coefficients.txt fit_report.json study.csv calibration.svg\n",
                  out.c_str());
      return 0;
    }
  });
  ctx.finish(status);
  return status;
}
