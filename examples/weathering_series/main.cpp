// weathering_series: the weathering paper's DEM series (section 4, Figs. 14-16). For each
// weathering time the micro-parameters come from the analytic chain (Eqs. 11-14 derived from
// the macro laws 1-4 and the macro-micro relations 5-10 of the chosen coefficient set,
// weathering/micro_laws.hpp, mapped onto the Jiang bond by lab::jiang_bond_params_from); one
// bonded sample, prepared once, is tested in uniaxial compression and in direct tension with
// them, and the measured E, nu, sigma_c, sigma_t are compared with Eqs. (1)-(4).
//
//     weathering_series --rock basalt [--coefficients paper|FILE] [--particles N] [--out DIR]
//                       [--times 0,0.1,...] [--E0 GPa] [--seed S] [--load-sample FILE] [--jobs N]
//
// FILE is a coefficient set in the key = value format (weathering/coefficient_file.hpp), e.g.
// the one examples/calibrate writes. Writes into DIR:
//   series.csv        one row per time: time_ka, E_dem_Pa, E_analytic_Pa, nu_dem, nu_analytic,
//                     sigma_c_dem_Pa, sigma_c_analytic_Pa, sigma_t_dem_Pa, sigma_t_analytic_Pa
//   series.json       largest errors, fall of each property from the first to the last time
//   series_details.csv the same with the micro-parameters, checks and run times
//   analytic.csv      Eqs. (1)-(4) on a fine time grid (the curves of Fig. 14)
//   fig14.svg         E, nu, sigma_c, sigma_t against t: DEM points, analytic curves
//   fig15.svg         stress-strain curves and bond failure rate by mode (0, 2, 5, 10, 12 ka)
//   curves/           every test's record (lab::write_records_csv columns)
//   fig16/            post-failure pictures of the first (unweathered) and last time, both tests
//   sample.ckpt       the prepared sample (reused by --load-sample)
//   sweep.json, sweep_runs.jsonl  the sweep's options and its finished runs: each run is
//                     written when it finishes, and --resume continues an interrupted series;
//                     built with MPI, mpirun -n K spreads the runs (docs/sweeps.md)
#include "lithodem_include.hpp"

#include "program.hpp"
#include "program_checks.hpp"
#include "weathering_dem.hpp"

#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>
#include <limits>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>

namespace {

using namespace weathering_dem;

/// One row of the series.
struct row {
  double t_ka = 0;
  weathering::jiang_micro_parameters micro;
  weathering::macro_properties analytic;
  lab::test_summary ucs, dt;
  double ucs_s = 0, dt_s = 0;
};

/// A test's summary and wall time, for the progress lines.
struct summary_view {
  lab::test_summary s;
  double seconds = 0;
};

/// Writes series.csv and series_details.csv with the rows \p done (the times whose two tests
/// are finished, in the order of --times), each atomically: rewritten after every finished
/// run, they hold every finished time at any moment.
void write_tables(const std::string& out, const std::vector<const row*>& done) {
  std::ostringstream csv;
  csv << "time_ka,E_dem_Pa,E_analytic_Pa,nu_dem,nu_analytic,sigma_c_dem_Pa,sigma_c_analytic_Pa,"
         "sigma_t_dem_Pa,"
         "sigma_t_analytic_Pa\n";
  csv.precision(10);
  for (const row* p : done) {
    const row& r = *p;
    csv << r.t_ka << ',' << nan_if(r.ucs.elastic_ok, r.ucs.elastic.E) << ',' << r.analytic.E << ','
        << nan_if(r.ucs.elastic_ok, r.ucs.elastic.nu) << ',' << r.analytic.nu << ','
        << r.ucs.peak.stress << ',' << r.analytic.sigma_c << ',' << r.dt.peak.stress << ','
        << r.analytic.sigma_t << '\n';
  }
  std::ostringstream det;
  det << "time_ka,kn_N_per_m,ks_over_kn,Rt_N,Rc_N,E_dem_Pa,E_gauge_dem_Pa,nu_dem,sigma_c_dem_"
         "Pa,sigma_t_dem_Pa,"
         "E_tension_dem_Pa,ucs_quasi_static,tension_quasi_static,ucs_force_imbalance,ucs_"
         "broken_tension,"
         "ucs_broken_shear_rolling,ucs_bonds_at_start,ucs_s,tension_s\n";
  det.precision(17);  // every bit: calibrate --from-study reads it
  for (const row* p : done) {
    const row& r = *p;
    det << r.t_ka << ',' << r.micro.kn << ',' << r.micro.ks_over_kn() << ',' << r.micro.rt << ','
        << r.micro.rc << ',' << r.ucs.elastic.E << ',' << r.ucs.elastic.E_gauge << ','
        << r.ucs.elastic.nu << ',' << r.ucs.peak.stress << ',' << r.dt.peak.stress << ','
        << r.dt.elastic.E << ',' << r.ucs.quasi_static << ',' << r.dt.quasi_static << ','
        << r.ucs.force_imbalance << ',' << r.ucs.broken_tension << ','
        << r.ucs.broken_shear + r.ucs.broken_rolling << ',' << r.ucs.bonds_at_start << ','
        << r.ucs_s << ',' << r.dt_s << '\n';
  }
  sweep::write_file_atomic(fs::path(out) / "series.csv", csv.str());
  sweep::write_file_atomic(fs::path(out) / "series_details.csv", det.str());
}

}  // namespace

int main(int argc, char** argv) {
  sweep::context ctx(argc, argv);
  std::string rock_name = "basalt";
  std::string coefficients = "paper";
  std::size_t particles = 2000;
  std::uint64_t seed = 1;
  std::string out = "weathering_series_out";
  std::string load_sample;
  std::vector<double> times{0, 0.1, 0.2, 0.5, 1, 2, 5, 10, 12};
  double E0_GPa = 0;
  lab::compression_params cp;
  lab::tension_params tp;
  int jobs = 1;
  bool overwrite = false;
  bool resume = false;
  long long stop_after_runs = 0;
  CLI::App app{"weathering_series: DEM series of a weathered rock against Eqs. (1)-(4) (lithodem " +
               std::string(lithodem::version_string) + ")"};
  app.add_option("--rock", rock_name, "basalt (Table 2) or rhyolite (Table 1)")
      ->check(CLI::IsMember({"basalt", "rhyolite"}))
      ->capture_default_str();
  app.add_option("--coefficients", coefficients,
                 "macro-micro coefficient set: paper or a FILE (key = value text or JSON)")
      ->capture_default_str();
  app.add_option("-n,--particles", particles, "discs of the sample (the paper: 10000)")
      ->check(CLI::Range(std::size_t{50}, std::size_t{2000000}))
      ->capture_default_str();
  app.add_option("--seed", seed, "seed of the sample generation")
      ->check(program::count_in(0, std::numeric_limits<long long>::max()))
      ->capture_default_str();
  app.add_option("--out", out, "output folder (a new one, or see --overwrite)")
      ->capture_default_str();
  app.add_flag("--overwrite", overwrite, "replace the results of an earlier run in --out");
  sweep::add_resume_options(app, resume, stop_after_runs, "sweep");
  app.add_option("--times", times, "weathering times (ka), comma separated")
      ->delimiter(',')
      ->check(program::non_empty())
      ->capture_default_str();
  app.add_option("--E0", E0_GPa,
                 "unweathered modulus (GPa); default: the rock's (rhyolite: documented estimate)")
      ->check(CLI::PositiveNumber);
  app.add_option("--load-sample", load_sample, "use this saved sample instead of preparing one")
      ->check(CLI::ExistingFile);
  app.add_option("--strain-rate-ucs", cp.strain_rate,
                 "axial strain rate of the compression tests (1/s)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--strain-rate-tension", tp.strain_rate,
                 "axial strain rate of the tension tests (1/s)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("-j,--jobs", jobs,
                 "tests run side by side (on each MPI rank), one thread each (results do not "
                 "depend on it)")
      ->check(program::thread_count())
      ->capture_default_str();
  program::add_version(app, "weathering_series");

  // One run of the sweep (also on the other MPI ranks, which know only the command line, the
  // sample and the run's spec).
  const sweep::run_function run =
      [&](const nlohmann::json& spec, const fs::path& sample, const fs::path& scratch) {
    const bool compression = spec.at("test") == "ucs";
    const std::string tag = time_tag(spec.at("t_ka").get<double>());
    const std::string test = compression ? "ucs_" : "tension_";
    auto [o, r] = run_spec(spec, sample, scratch, cp, tp, "curves/" + test + tag + ".csv");
    if (compression && spec.at("fig15").get<bool>()) {
      nlohmann::json c;
      for (const auto& rec : o.records) {
        c["strain"].push_back(sweep::number(rec.axial_strain));
        c["stress"].push_back(sweep::number(rec.axial_stress));
        c["tension"].push_back(rec.broken_tension);
        c["shear_rolling"].push_back(rec.broken_shear + rec.broken_rolling);
      }
      r.result["curve"] = c;
    }
    const std::string who = spec.at("fig16").get<std::string>();
    if (!who.empty()) {
      lab::write_failure_figure_svg(*o.sim, scratch / "fig16.svg", o.first_event);
      r.files.emplace_back("fig16/" + who + test + tag + ".svg",
                           sweep::read_file(scratch / "fig16.svg"));
    }
    return r;
  };

  const int status = program::run_main("weathering_series", app, argc, argv, [&]() -> int {
    ctx.check_launch();
    if (ctx.worker()) return ctx.serve(run);
    const auto t_start = std::chrono::steady_clock::now();
    sweep::refuse_resume_and_overwrite(resume, overwrite, "sweep");
    if (coefficients != "paper") program::check_input_file("--coefficients", coefficients);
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
    const weathering::unweathered_rock rock = rock_by_name(rock_name, units::from_GPa(E0_GPa));
    const weathering::macro_micro_coefficients coeffs = [&] {
      try {
        return load_coefficient_set(coefficients);
      } catch (const lithodem::error& e) {  // read before the first DEM step: a usage error
        throw program::usage_error("--coefficients = '" + coefficients + "': " + e.what());
      }
    }();
    const weathering::weathering_chain chain(weathering::paper::macro_laws(),
                                             weathering::macro_micro_relations(coeffs), rock);
    if (times.empty())
      throw program::usage_error("--times: an empty list; give at least one time (ka)");
    for (double t : times) {  // every time in range before any run
      try {
        chain.check(units::from_ka(t));
      } catch (const lithodem::error& e) {
        throw program::usage_error(std::string("--times: ") + e.what());
      }
    }
    sweep::refuse_unclaimed_sweep(out, resume, overwrite);
    program::prepare_output_folder("--out", out, overwrite, resume,
                                   {"series.csv", "series.json", "series_details.csv",
                                    "analytic.csv", "fig14.svg", "fig15.svg", "curves", "fig16",
                                    "sample.ckpt*", sweep::manifest_name, sweep::registry_name});
    if (!resume) program::write_config(app, out);  // a resumed sweep keeps the run's own
    fs::create_directories(fs::path(out) / "curves");
    fs::create_directories(fs::path(out) / "fig16");
    // The options that define the runs: a resume must give the same.
    sweep::options physics;
    physics.add("--rock", rock_name);
    physics.add("--coefficients", coefficients);
    physics.add("coefficient set (named in --coefficients)", coeffs.name);
    physics.add("--particles", static_cast<std::uint64_t>(particles));
    physics.add("--seed", seed);
    physics.add("--times", times);
    physics.add("--E0", E0_GPa);
    physics.add("--load-sample", load_sample);
    physics.add("--strain-rate-ucs", cp.strain_rate);
    physics.add("--strain-rate-tension", tp.strain_rate);
    ctx.open(out, "weathering_series", physics, resume);
    ctx.stop_after(static_cast<std::size_t>(stop_after_runs));

    std::cout << "weathering series: " << rock_name << ", coefficient set '" << coeffs.name << "', "
              << times.size() << " times, E0 = " << units::to_GPa(rock.E0)
              << " GPa, sigma_c0 = " << units::to_MPa(rock.sigma_c0)
              << " MPa, sigma_t0 = " << units::to_MPa(rock.sigma_t0) << " MPa\n";
    fs::path sample = load_sample;
    double prep_s = 0;
    if (sample.empty() && resume && fs::exists(fs::path(out) / "sample.ckpt")) {
      sample = fs::path(out) / "sample.ckpt";
      std::cout << "the sample prepared before: " << sample.string() << '\n';
    } else if (sample.empty()) {
      sample = fs::path(out) / "sample.ckpt";
      std::cout << "preparing the sample with the micro-parameters at t = " << times.front()
                << " ka (reused for every time: the bonds are installed stress-free)\n";
      prep_s =
          prepare_sample(particles, seed, chain.micro(units::from_ka(times.front())), sample, true);
    }
    ctx.share_sample(sample);

    const std::set<double> fig15_times{0, 2, 5, 10, 12};
    const std::size_t n = times.size();
    std::vector<row> rows(n);
    for (std::size_t k = 0; k < n; ++k) {
      row& r = rows[k];
      r.t_ka = times[k];
      const double t = units::from_ka(r.t_ka);
      r.micro = chain.micro(t);
      r.analytic = chain.macro(t);
      std::printf("[%zu/%zu] t = %g ka: kn = %.4g N/m, ks/kn = %.4f, Rt = %.4g N, Rc = %.4g N\n",
                  k + 1, n, r.t_ka, r.micro.kn, r.micro.ks_over_kn(), r.micro.rt, r.micro.rc);
    }
    std::fflush(stdout);
    // Run 2k: compression at times[k]; 2k + 1: direct tension. Each run writes its curve and,
    // for the first and the last time, its post-failure picture (Fig. 16); its result keeps the
    // summary and, for the times of Fig. 15, the curve's points.
    std::vector<nlohmann::json> specs;
    for (std::size_t k = 0; k < n; ++k)
      for (const char* test : {"ucs", "tension"}) {
        nlohmann::json sp;
        sp["k"] = k;
        sp["t_ka"] = rows[k].t_ka;
        sp["test"] = test;
        sp["micro"] = micro_to_json(rows[k].micro);
        sp["fig15"] = fig15_times.count(rows[k].t_ka) > 0;
        sp["fig16"] = k == 0 ? "first_" : k + 1 == n ? "last_" : "";
        specs.push_back(sp);
      }
    std::vector<std::optional<nlohmann::json>> results;
    auto fill_rows = [&](const std::vector<std::optional<nlohmann::json>>& res) {
      std::vector<const row*> done;
      for (std::size_t k = 0; k < n; ++k) {
        if (!res[2 * k] || !res[2 * k + 1]) continue;
        row& r = rows[k];
        r.ucs = summary_from_json(res[2 * k]->at("summary"));
        r.ucs_s = sweep::to_double(res[2 * k]->at("seconds"));
        r.dt = summary_from_json(res[2 * k + 1]->at("summary"));
        r.dt_s = sweep::to_double(res[2 * k + 1]->at("seconds"));
        done.push_back(&r);
      }
      return done;
    };
    auto on_commit = [&](std::size_t i, const std::vector<std::optional<nlohmann::json>>& res) {
      const nlohmann::json& j = *res[i];
      const summary_view v{summary_from_json(j.at("summary")), sweep::to_double(j.at("seconds"))};
      const double t_ka = rows[i / 2].t_ka;
      if (i % 2 == 0)
        std::printf("  t = %g ka, UCS: E = %.4g GPa, nu = %.4f, sigma_c = %.4g MPa (%.1f s)\n",
                    t_ka, units::to_GPa(v.s.elastic.E), v.s.elastic.nu,
                    units::to_MPa(v.s.peak.stress), v.seconds);
      else
        std::printf("  t = %g ka, direct tension: sigma_t = %.4g MPa (%.1f s)\n", t_ka,
                    units::to_MPa(v.s.peak.stress), v.seconds);
      std::fflush(stdout);
      write_tables(out, fill_rows(res));
    };
    results = ctx.execute(specs, jobs, run, on_commit);
    const std::vector<const row*> finished = fill_rows(results);
    write_tables(out, finished);
    if (ctx.interrupted()) {
      nlohmann::ordered_json j;
      j["complete"] = false;
      j["incomplete_reason"] = ctx.stop_message();
      j["rock"] = rock_name;
      j["coefficients"] = coeffs.name;
      j["times_ka"] = times;
      j["finished_runs"] = ctx.finished_runs();
      j["runs"] = specs.size();
      j["finished_times_ka"] = nlohmann::json::array();
      for (const row* r : finished) j["finished_times_ka"].push_back(r->t_ka);
      sweep::write_file_atomic(fs::path(out) / "series.json", j.dump(2) + "\n");
      throw program::interrupted(ctx.stop_message());
    }
    std::vector<plot_series> f15_stress, f15_rate;
    std::size_t sample_discs = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const row& r = rows[k];
      const nlohmann::json& u = *results[2 * k];
      sample_discs = u.at("particles").get<std::size_t>();
      if (u.contains("curve")) {
        const nlohmann::json& c = u.at("curve");
        plot_series s, ft, fs_;
        const double b0 = std::max<double>(1.0, static_cast<double>(r.ucs.bonds_at_start));
        for (std::size_t q = 0; q < c.at("strain").size(); ++q) {
          const double strain = sweep::to_double(c.at("strain")[q]);
          s.x.push_back(100 * strain);
          s.y.push_back(units::to_MPa(sweep::to_double(c.at("stress")[q])));
          ft.x.push_back(100 * strain);
          ft.y.push_back(100 * static_cast<double>(c.at("tension")[q].get<std::uint64_t>()) / b0);
          fs_.x.push_back(100 * strain);
          fs_.y.push_back(100 * static_cast<double>(c.at("shear_rolling")[q].get<std::uint64_t>()) /
                          b0);
        }
        const char* col = palette(f15_stress.size());
        s.color = ft.color = fs_.color = col;
        s.label = ft.label =
            std::to_string(r.t_ka).substr(0, std::to_string(r.t_ka).find('.') + 2) + " ka";
        ft.label += " tension";
        fs_.label += " shear-rolling";
        fs_.dashed = true;
        f15_stress.push_back(s);
        f15_rate.push_back(ft);
        f15_rate.push_back(fs_);
      }
    }

    sweep::write_file_atomic(fs::path(out) / "analytic.csv", analytic_csv(chain, times));

    std::printf("\n%7s | %9s %9s %7s | %7s %7s %7s | %9s %9s %7s | %9s %9s %7s\n", "t (ka)",
                "E DEM", "E Eq.3", "err", "nu DEM", "Eq.4", "err", "sc DEM", "sc Eq.1", "err",
                "st DEM", "st Eq.2", "err");
    std::printf("%7s | %9s %9s %7s | %7s %7s %7s | %9s %9s %7s | %9s %9s %7s\n", "", "(GPa)",
                "(GPa)", "", "", "", "", "(MPa)", "(MPa)", "", "(MPa)", "(MPa)", "");
    double max_e[4] = {0, 0, 0, 0};
    for (const auto& r : rows) {
      const double e[4] = {rel(r.ucs.elastic.E, r.analytic.E), rel(r.ucs.elastic.nu, r.analytic.nu),
                           rel(r.ucs.peak.stress, r.analytic.sigma_c),
                           rel(r.dt.peak.stress, r.analytic.sigma_t)};
      for (int i = 0; i < 4; ++i) max_e[i] = std::max(max_e[i], std::abs(e[i]));
      std::printf("%7g | %9.4g %9.4g %+6.1f%% | %7.4f %7.4f %+6.1f%% | %9.4g %9.4g %+6.1f%% | "
                  "%9.4g %9.4g %+6.1f%%%s\n",
                  r.t_ka, units::to_GPa(r.ucs.elastic.E), units::to_GPa(r.analytic.E), 100 * e[0],
                  r.ucs.elastic.nu, r.analytic.nu, 100 * e[1], units::to_MPa(r.ucs.peak.stress),
                  units::to_MPa(r.analytic.sigma_c), 100 * e[2], units::to_MPa(r.dt.peak.stress),
                  units::to_MPa(r.analytic.sigma_t), 100 * e[3],
                  r.ucs.quasi_static && r.dt.quasi_static ? "" : "  (not quasi-static)");
    }
    {
      // Summary for scripts and tests: the largest errors, and how much each property falls
      // from the first to the last time, in the DEM and in Eqs. (1)-(4).
      nlohmann::ordered_json j;
      j["complete"] = true;
      j["rock"] = rock_name;
      j["coefficients"] = coeffs.name;
      j["particles"] = sample_discs;
      j["times_ka"] = times;
      j["max_abs_relative_error"] = {{"E", max_e[0]},
                                     {"nu", max_e[1]},
                                     {"sigma_c", max_e[2]},
                                     {"sigma_t", max_e[3]}};
      const row& a = rows.front();
      const row& b = rows.back();
      auto fall = [](double first, double last) { return 1 - last / first; };
      j["fall_first_to_last"] = {{"E_dem", fall(a.ucs.elastic.E, b.ucs.elastic.E)},
                                 {"E_analytic", fall(a.analytic.E, b.analytic.E)},
                                 {"sigma_c_dem", fall(a.ucs.peak.stress, b.ucs.peak.stress)},
                                 {"sigma_c_analytic", fall(a.analytic.sigma_c, b.analytic.sigma_c)},
                                 {"sigma_t_dem", fall(a.dt.peak.stress, b.dt.peak.stress)},
                                 {"sigma_t_analytic", fall(a.analytic.sigma_t, b.analytic.sigma_t)},
                                 {"nu_rise_dem", b.ucs.elastic.nu - a.ucs.elastic.nu},
                                 {"nu_rise_analytic", b.analytic.nu - a.analytic.nu}};
      j["fall_dem_over_analytic"] = {{"E", fall(a.ucs.elastic.E, b.ucs.elastic.E) /
                                               fall(a.analytic.E, b.analytic.E)},
                                     {"sigma_c", fall(a.ucs.peak.stress, b.ucs.peak.stress) /
                                                     fall(a.analytic.sigma_c, b.analytic.sigma_c)},
                                     {"sigma_t", fall(a.dt.peak.stress, b.dt.peak.stress) /
                                                     fall(a.analytic.sigma_t, b.analytic.sigma_t)}};
      j["timing_s"] = {{"preparation", prep_s}, {"total", seconds_since(t_start)}};
      sweep::write_file_atomic(fs::path(out) / "series.json", j.dump(2) + "\n");
    }
    std::printf("largest |error|: E %.1f %%, nu %.1f %%, sigma_c %.1f %%, sigma_t %.1f %%  (paper, "
                "Fig. 14: 9, 7, 2, 7 %%)\n",
                100 * max_e[0], 100 * max_e[1], 100 * max_e[2], 100 * max_e[3]);

    // Fig. 14: the four panels.
    {
      std::vector<double> ta, Ea, na, ca, sa;
      std::ifstream an(fs::path(out) / "analytic.csv");
      std::string line;
      std::getline(an, line);
      while (std::getline(an, line)) {
        std::istringstream ls(line);
        double v[5];
        char comma;
        ls >> v[0] >> comma >> v[1] >> comma >> v[2] >> comma >> v[3] >> comma >> v[4];
        ta.push_back(v[0]);
        Ea.push_back(units::to_GPa(v[1]));
        na.push_back(v[2]);
        ca.push_back(units::to_MPa(v[3]));
        sa.push_back(units::to_MPa(v[4]));
      }
      auto dem = [&](auto get) {
        plot_series s;
        for (const auto& r : rows) {
          s.x.push_back(r.t_ka);
          s.y.push_back(get(r));
        }
        s.label = "DEM (" + std::to_string(sample_discs) + " discs)";
        s.line = false;
        s.markers = true;
        s.color = "#d62728";
        return s;
      };
      auto curve = [&](const std::vector<double>& y, const std::string& label) {
        plot_series s;
        s.x = ta;
        s.y = y;
        s.label = label;
        return s;
      };
      std::vector<plot_panel> p(4);
      p[0] = {"(a) elastic modulus",
              "weathering time t (ka)",
              "E (GPa)",
              {curve(Ea, "Eq. (3)"),
               dem([](const row& r) { return units::to_GPa(r.ucs.elastic.E); })}};
      p[1] = {"(b) Poisson's ratio",
              "weathering time t (ka)",
              "nu",
              {curve(na, "Eq. (4)"), dem([](const row& r) { return r.ucs.elastic.nu; })}};
      p[2] = {"(c) uniaxial compressive strength",
              "weathering time t (ka)",
              "sigma_c (MPa)",
              {curve(ca, "Eq. (1)"),
               dem([](const row& r) { return units::to_MPa(r.ucs.peak.stress); })}};
      p[3] = {"(d) tensile strength",
              "weathering time t (ka)",
              "sigma_t (MPa)",
              {curve(sa, "Eq. (2)"),
               dem([](const row& r) { return units::to_MPa(r.dt.peak.stress); })}};
      write_plot_svg(fs::path(out) / "fig14.svg", p);
    }
    if (!f15_stress.empty()) {
      std::vector<plot_panel> p(2);
      p[0] = {"(a) uniaxial compression", "axial strain (%)", "axial stress (MPa)", f15_stress};
      p[1] = {"(b) bond failure rate (solid: tension, dashed: shear-rolling)", "axial strain (%)",
              "failed bonds (% of bonds)", f15_rate};
      write_plot_svg(fs::path(out) / "fig15.svg", p);
    }
    std::printf("time: sample %.1f s, series %.1f s in all\n", prep_s, seconds_since(t_start));
    std::printf("outputs in %s: series.csv series_details.csv analytic.csv fig14.svg fig15.svg "
                "curves/ fig16/\n",
                out.c_str());
    return 0;
  });
  ctx.finish(status);
  return status;
}
