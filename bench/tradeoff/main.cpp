// bench/tradeoff: the speed-accuracy trade of lithodem's settings on one fixed bonded sample.
//
// One sample of the weathering paper (Jiang-bonded basalt at t = 0, multilayer
// under-compaction, 529 kPa consolidation, bonds) is prepared once and frozen: particle
// positions, rotations, masses and inertias, the four walls and the bonded pairs. Every run
// copies that frozen state into a fresh scene of its own type (scalar, integrator), installs
// the same bonds stress-free at the copied positions and runs a uniaxial compression test
// (lab::uniaxial_compression). Each run varies one setting of a converged reference run;
// the error of E, nu and the peak strength sigma_c is measured against the reference, with
// the wall time of the test. A program, never a timed test (docs/speed-accuracy.md).
//
// The study is a sweep (examples/common/sweep.hpp): each finished run is committed at once
// (OUT/sweep_runs.jsonl, and OUT/tradeoff.csv rewritten with every finished run), a SIGINT or
// SIGTERM abandons the run in progress at its next stop check, keeps the finished ones, marks
// OUT/tradeoff.json incomplete and exits with status 3, and --resume continues the study
// (docs/reliability.md, "Benches"). Writes OUT/tradeoff.csv (one row per run),
// OUT/tradeoff.json and prints a Markdown table.
#include <lithodem/lithodem.hpp>
#include "program.hpp"
#include "program_checks.hpp"
#include "sweep.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <string>
#include <unordered_map>
#include <vector>

using namespace lithodem;
namespace fs = std::filesystem;

namespace {

// The sample, frozen after preparation, in double precision.
struct frozen_sample {
  std::vector<dim2::vec> positions;
  std::vector<double> rotations, radii, masses, inertias;
  std::vector<std::pair<particle_id, particle_id>> bonds;  // slot indices of the frozen arrays
  std::vector<boundary::wall<dim2>> walls;                 // bottom, top, left, right
  double prep_seconds = 0;
};

// The settings one run varies.
struct settings {
  double safety = 0.5;       // time step / critical estimate
  double strain_rate = 5.0;  // 1/s
  double density_scaling = 1.0;
  double damping = 0.7;     // local damping alpha
  double skin_ratio = 0.3;  // Verlet skin / smallest radius
  std::string integrator = "velocity_verlet";
  std::string scalar = "double";
};

struct outcome {
  std::string group, label;
  settings s;
  std::size_t particles = 0;
  double E = 0, nu = 0, peak = 0;
  bool ok = false;
  std::string failure;  // the exception text when a run failed (e.g. an unstable step)
  double seconds = 0;
  std::uint64_t steps = 0;
};

using jiang = contact::jiang_bond<>;

// Steps of the loading between two checks for a stop request: a run in progress is abandoned
// within this many steps of a SIGINT (milliseconds at 500 discs).
constexpr std::uint64_t steps_between_stop_checks = 200;

template <class Space, class Integrator>
using scene_of = simulation<Space, detect::cell_grid, jiang, Integrator, damping::local>;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

frozen_sample prepare(std::size_t particles, std::uint64_t seed,
                      const contact::jiang_bond_params& law) {
  using scene = scene_of<dim2, integrate::velocity_verlet>;
  const auto t0 = std::chrono::steady_clock::now();
  scene sim(law, damping::local{0.7});
  lab::rock_sample_params rp;
  rp.generation = lab::paper_sample(particles, seed);
  rp.generation.density = lab::paper_basalt_micro(0.0).density;
  lab::prepare_rock_sample(sim, rp);
  frozen_sample f;
  const auto& p = sim.particles();
  std::unordered_map<particle_id, std::size_t> slot;
  for (std::size_t s = 0; s < p.size(); ++s) {
    slot[p.ids()[s]] = s;
    f.positions.push_back(p.positions()[s]);
    f.rotations.push_back(p.rotations()[s]);
    f.radii.push_back(p.radii()[s]);
    f.masses.push_back(p.masses()[s]);
    f.inertias.push_back(p.inertias()[s]);
  }
  for (const auto& k : sim.bonds().keys()) f.bonds.emplace_back(slot.at(k.lo), slot.at(k.hi));
  for (std::size_t k = 0; k < sim.walls().size(); ++k) f.walls.push_back(sim.wall(k));
  f.prep_seconds = seconds_since(t0);
  return f;
}

// Copies the frozen sample into an empty scene and bonds the same pairs, stress-free.
template <class Sim>
void thaw(Sim& sim, const frozen_sample& f) {
  using scalar = typename Sim::scalar;
  using vec = typename Sim::vec;
  std::vector<particle_id> id(f.positions.size());
  for (std::size_t s = 0; s < f.positions.size(); ++s) {
    id[s] = sim.add_particle_with_mass(f.positions[s].template cast<scalar>(),
                                       static_cast<scalar>(f.radii[s]),
                                       static_cast<scalar>(f.masses[s]),
                                       static_cast<scalar>(f.inertias[s]));
    sim.particles().rotations()[s] = static_cast<scalar>(f.rotations[s]);
  }
  for (const auto& w : f.walls) {
    boundary::wall<typename Sim::space_type> c;
    c.point = w.point.template cast<scalar>();
    c.normal = w.normal.template cast<scalar>();
    c.velocity = vec::Zero();
    c.control = w.control;
    c.target_stress = static_cast<scalar>(w.target_stress);
    c.relaxation = static_cast<scalar>(w.relaxation);
    c.max_speed = static_cast<scalar>(w.max_speed);
    c.area = static_cast<scalar>(w.area);
    sim.add_wall(c);
  }
  for (const auto& [a, b] : f.bonds) sim.install_bond(id[a], id[b]);
}

template <class Space, class Integrator>
outcome run_one(const frozen_sample& f, const contact::jiang_bond_params& law, const settings& s) {
  using scene = scene_of<Space, Integrator>;
  outcome o;
  o.s = s;
  o.particles = f.positions.size();
  try {
    scene sim(law, damping::local{static_cast<typename scene::scalar>(s.damping)});
    thaw(sim, f);
    if (s.density_scaling != 1.0)
      sim.set_density_scaling(static_cast<typename scene::scalar>(s.density_scaling));
    sim.set_skin(static_cast<typename scene::scalar>(s.skin_ratio) * sim.particles().min_radius());
    lab::compression_params cp;
    cp.strain_rate = s.strain_rate;
    cp.time_step_safety = s.safety;
    const auto t0 = std::chrono::steady_clock::now();
    const std::uint64_t step0 = sim.step_count();
    lab::uniaxial_compression<scene> test(sim, lab::sample_walls(sim), cp);
    while (!test.advance(steps_between_stop_checks)) sweep::check_stop();
    o.seconds = seconds_since(t0);
    o.steps = sim.step_count() - step0;
    const lab::test_summary sum = test.summary();
    o.ok = sum.elastic_ok;
    o.E = sum.elastic.E;
    o.nu = sum.elastic.nu;
    o.peak = sum.peak.stress;
    if (!sum.elastic_ok) o.failure = "too few records in the elastic fit window";
  } catch (const std::exception& e) {
    o.ok = false;
    o.failure = e.what();
  }
  return o;
}

template <class Space>
outcome dispatch_integrator(const frozen_sample& f, const contact::jiang_bond_params& law,
                            const settings& s) {
  if (s.integrator == "velocity_verlet")
    return run_one<Space, integrate::velocity_verlet>(f, law, s);
  if (s.integrator == "symplectic_euler")
    return run_one<Space, integrate::symplectic_euler>(f, law, s);
  if (s.integrator == "odeint_rk4") return run_one<Space, integrate::odeint_rk4>(f, law, s);
  if (s.integrator == "odeint_euler") return run_one<Space, integrate::odeint_euler>(f, law, s);
  throw invalid_parameter("tradeoff.integrator", 0.0,
                          "velocity_verlet, symplectic_euler, odeint_rk4 or odeint_euler (got " +
                              s.integrator + ")");
}

outcome run(const frozen_sample& f, const contact::jiang_bond_params& law, const settings& s) {
  if (s.scalar == "float") return dispatch_integrator<space<2, float>>(f, law, s);
  return dispatch_integrator<dim2>(f, law, s);
}

// A run of the study as a sweep spec: what it is (group, label), the sample (0: the fixed
// sample of --particles; else the count of its own sample) and its settings.
nlohmann::json spec_of(const std::string& group, const std::string& label, std::size_t sample,
                       const settings& s) {
  nlohmann::json j;
  j["group"] = group;
  j["label"] = label;
  j["sample"] = sample;
  j["safety"] = s.safety;
  j["strain_rate"] = s.strain_rate;
  j["density_scaling"] = s.density_scaling;
  j["damping"] = s.damping;
  j["skin_ratio"] = s.skin_ratio;
  j["integrator"] = s.integrator;
  j["scalar"] = s.scalar;
  return j;
}

settings settings_of(const nlohmann::json& j) {
  settings s;
  s.safety = j.at("safety").get<double>();
  s.strain_rate = j.at("strain_rate").get<double>();
  s.density_scaling = j.at("density_scaling").get<double>();
  s.damping = j.at("damping").get<double>();
  s.skin_ratio = j.at("skin_ratio").get<double>();
  s.integrator = j.at("integrator").get<std::string>();
  s.scalar = j.at("scalar").get<std::string>();
  return s;
}

nlohmann::json result_of(const outcome& o) {
  nlohmann::json j;
  j["particles"] = o.particles;
  j["ok"] = o.ok;
  j["E"] = sweep::number(o.E);
  j["nu"] = sweep::number(o.nu);
  j["peak"] = sweep::number(o.peak);
  j["failure"] = o.failure;
  j["seconds"] = sweep::number(o.seconds);
  j["steps"] = o.steps;
  return j;
}

outcome outcome_of(const nlohmann::json& spec, const nlohmann::json& r) {
  outcome o;
  o.group = spec.at("group").get<std::string>();
  o.label = spec.at("label").get<std::string>();
  o.s = settings_of(spec);
  o.particles = r.at("particles").get<std::size_t>();
  o.ok = r.at("ok").get<bool>();
  o.E = sweep::to_double(r.at("E"));
  o.nu = sweep::to_double(r.at("nu"));
  o.peak = sweep::to_double(r.at("peak"));
  o.failure = r.at("failure").get<std::string>();
  o.seconds = sweep::to_double(r.at("seconds"));
  o.steps = r.at("steps").get<std::uint64_t>();
  return o;
}

// The CSV of the finished runs \p all, errors against \p reference; also the Markdown table
// when \p table is given.
std::string csv_of(const std::vector<outcome>& all, const outcome& reference, std::string* table) {
  std::string csv =
      "group,setting,particles,ok,E_Pa,nu,sigma_c_Pa,err_E,err_nu,err_sigma_c,err_max,wall_s,"
      "steps,failure\n";
  if (table)
    *table = "\n| setting | value | E (GPa) | nu | sigma_c (MPa) | err E | err nu | err sigma_c "
             "| wall (s) | steps |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& o : all) {
    const double eE = o.ok ? std::abs(o.E / reference.E - 1) : NAN;
    const double en = o.ok ? std::abs(o.nu / reference.nu - 1) : NAN;
    const double es = o.ok ? std::abs(o.peak / reference.peak - 1) : NAN;
    const double em = o.ok ? std::max({eE, en, es}) : NAN;
    std::string why = o.failure;
    std::replace(why.begin(), why.end(), ',', ';');
    std::replace(why.begin(), why.end(), '\n', ' ');
    char line[512];
    std::snprintf(line, sizeof line,
                  "%s,%s,%zu,%d,%.6e,%.6f,%.6e,%.4e,%.4e,%.4e,%.4e,%.3f,%llu,%s\n", o.group.c_str(),
                  o.label.c_str(), o.particles, o.ok ? 1 : 0, o.E, o.nu, o.peak, eE, en, es, em,
                  o.seconds, static_cast<unsigned long long>(o.steps), why.c_str());
    csv += line;
    if (!table) continue;
    if (o.ok)
      std::snprintf(line, sizeof line,
                    "| %s | %s | %.2f | %.4f | %.2f | %.2f %% | %.2f %% | %.2f %% | %.1f | %llu "
                    "|\n",
                    o.group.c_str(), o.label.c_str(), o.E / 1e9, o.nu, o.peak / 1e6, 100 * eE,
                    100 * en, 100 * es, o.seconds, static_cast<unsigned long long>(o.steps));
    else
      std::snprintf(line, sizeof line, "| %s | %s | failed: %s |||||||\n", o.group.c_str(),
                    o.label.c_str(), why.substr(0, 120).c_str());
    *table += line;
  }
  return csv;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"lithodem speed-accuracy trade: one setting at a time against a converged reference "
               "(uniaxial compression of one frozen bonded sample)"};
  sweep::context ctx(argc, argv);
  std::size_t particles = 500;
  std::uint64_t seed = 1;
  std::string out = "tradeoff_out";
  std::vector<std::size_t> counts{250, 1000};
  double ref_safety = 0.2, ref_rate = 0.5;
  bool quick = false;
  bool overwrite = false;
  bool resume = false;
  long long stop_after_runs = 0;
  app.add_option("-n,--particles", particles, "discs of the fixed sample")
      ->check(program::count_in(20, 10000000))
      ->capture_default_str();
  app.add_option("--seed", seed, "seed of the sample")
      ->check(program::count_in(0, std::numeric_limits<long long>::max()))
      ->capture_default_str();
  app.add_option("--out", out, "output folder (a new one, or see --overwrite)")
      ->capture_default_str();
  app.add_flag("--overwrite", overwrite, "replace the results of an earlier run in --out");
  sweep::add_resume_options(app, resume, stop_after_runs, "study");
  app.add_option("--counts", counts,
                 "other particle counts (each its own sample, same settings as the default run)")
      ->check(program::count_in(20, 10000000))
      ->capture_default_str();
  app.add_option("--reference-safety", ref_safety, "time-step safety of the reference run")
      ->capture_default_str();
  app.add_option("--reference-rate", ref_rate, "strain rate of the reference run (1/s)")
      ->capture_default_str();
  app.add_flag("--quick", quick, "a few runs only (smoke test)");
  program::add_version(app, "tradeoff");

  const int status = program::run_main("tradeoff", app, argc, argv, [&]() -> int {
    ctx.check_launch();
    if (ctx.worker()) return 0;  // built without MPI: never
    sweep::refuse_resume_and_overwrite(resume, overwrite, "study");
    sweep::refuse_unclaimed_sweep(out, resume, overwrite);
    program::prepare_output_folder("--out", out, overwrite, resume,
                                   {"tradeoff.csv", "tradeoff.json", sweep::manifest_name,
                                    sweep::registry_name});
    fs::create_directories(out);
    // The options that define the runs: a resume must give the same.
    sweep::options physics;
    physics.add("--particles", static_cast<std::uint64_t>(particles));
    physics.add("--seed", seed);
    {
      std::vector<double> c(counts.begin(), counts.end());
      physics.add("--counts", c);
    }
    physics.add("--reference-safety", ref_safety);
    physics.add("--reference-rate", ref_rate);
    physics.add("--quick", quick);
    ctx.open(out, "tradeoff", physics, resume);
    ctx.stop_after(static_cast<std::size_t>(stop_after_runs));

    const contact::jiang_bond_params law =
        lab::jiang_bond_params_from(lab::paper_basalt_micro(0.0));
    std::printf("preparing the fixed sample: %zu discs, seed %llu\n", particles,
                static_cast<unsigned long long>(seed));
    const frozen_sample f = prepare(particles, seed, law);
    std::printf("sample: %zu particles, %zu bonds, %.1f s\n", f.positions.size(), f.bonds.size(),
                f.prep_seconds);
    // From here on SIGINT/SIGTERM abandon the run in progress and keep the finished ones.
    ctx.share_sample({});

    settings ref;
    ref.safety = ref_safety;
    ref.strain_rate = ref_rate;
    const settings dflt;  // what the examples use
    std::vector<nlohmann::json> specs;
    auto vary = [&](const std::string& group, auto setter, const auto& values, auto fmt) {
      for (const auto& v : values) {
        settings s = dflt;
        setter(s, v);
        specs.push_back(spec_of(group, fmt(v), 0, s));
      }
    };
    auto num = [](double v) {
      char b[32];
      std::snprintf(b, sizeof b, "%g", v);
      return std::string(b);
    };
    auto str = [](const std::string& v) { return v; };
    if (quick) {
      vary(
          "time-step safety", [](settings& s, double v) { s.safety = v; }, std::vector<double>{0.5},
          num);
      vary(
          "scalar", [](settings& s, const std::string& v) { s.scalar = v; },
          std::vector<std::string>{"float"}, str);
    } else {
      vary(
          "time-step safety", [](settings& s, double v) { s.safety = v; },
          std::vector<double>{0.1, 0.3, 0.5, 0.7, 0.9}, num);
      vary(
          "integrator", [](settings& s, const std::string& v) { s.integrator = v; },
          std::vector<std::string>{"velocity_verlet", "symplectic_euler", "odeint_euler",
                                   "odeint_rk4"},
          str);
      vary(
          "scalar", [](settings& s, const std::string& v) { s.scalar = v; },
          std::vector<std::string>{"double", "float"}, str);
      vary(
          "strain rate (1/s)", [](settings& s, double v) { s.strain_rate = v; },
          std::vector<double>{1, 2, 5, 10, 20, 50}, num);
      vary(
          "density scaling", [](settings& s, double v) { s.density_scaling = v; },
          std::vector<double>{1, 10, 100, 1000}, num);
      vary(
          "local damping", [](settings& s, double v) { s.damping = v; },
          std::vector<double>{0.0, 0.1, 0.3, 0.5, 0.7, 0.9}, num);
      vary(
          "Verlet skin / r_min", [](settings& s, double v) { s.skin_ratio = v; },
          std::vector<double>{0.05, 0.1, 0.3, 0.6, 1.0}, num);
      for (std::size_t n : counts) specs.push_back(spec_of("particles", "", n, dflt));
    }

    std::size_t started_runs = 0;  // by this process (jobs = 1: one thread at a time)
    // One run: the fixed sample, or (a "particles" run) a sample of its own.
    const sweep::run_function run_spec =
        [&](const nlohmann::json& spec, const fs::path&, const fs::path&) {
      // The hook abandons every run past its count before it starts, so that a run that ends
      // at once (a failure at set-up) cannot slip in while the hook's stop is being raised.
      if (stop_after_runs > 0 && ++started_runs > static_cast<std::size_t>(stop_after_runs))
        throw sweep::abandoned{};
      const std::size_t n = spec.at("sample").get<std::size_t>();
      sweep::run_output r;
      if (n == 0) {
        r.result = result_of(run(f, law, settings_of(spec)));
      } else {
        const frozen_sample g = prepare(n, seed, law);
        sweep::check_stop();
        r.result = result_of(run(g, law, settings_of(spec)));
      }
      return r;
    };
    const int jobs = 1;  // one run at a time: the wall times are the measurement

    std::printf("reference run: safety %g, strain rate %g /s, velocity Verlet, double, damping %g, "
                "skin %g r_min\n",
                ref.safety, ref.strain_rate, ref.damping, ref.skin_ratio);
    std::fflush(stdout);
    const std::vector<nlohmann::json> ref_specs{spec_of("reference", "reference", 0, ref)};
    auto stopped = [&](const std::vector<outcome>& finished, const outcome* reference) {
      if (reference) {
        std::string table;
        sweep::write_file_atomic(fs::path(out) / "tradeoff.csv",
                                 csv_of(finished, *reference, &table));
        std::printf("%s", table.c_str());
      }
      nlohmann::ordered_json j;
      j["complete"] = false;
      j["incomplete_reason"] = ctx.stop_message();
      j["finished_runs"] = ctx.finished_runs();
      j["runs"] = specs.size() + 1;
      sweep::write_file_atomic(fs::path(out) / "tradeoff.json", j.dump(2) + "\n");
      throw program::interrupted(ctx.stop_message());
    };
    const auto ref_result = ctx.execute(ref_specs, jobs, run_spec);
    if (ctx.interrupted() || !ref_result[0]) stopped({}, nullptr);
    outcome reference = outcome_of(ref_specs[0], *ref_result[0]);
    if (!reference.ok) {
      std::fprintf(stderr, "tradeoff: the reference run failed: %s\n", reference.failure.c_str());
      return 1;
    }
    std::printf("reference: E %.4g GPa, nu %.4f, sigma_c %.4g MPa, %.1f s, %llu steps\n",
                reference.E / 1e9, reference.nu, reference.peak / 1e6, reference.seconds,
                static_cast<unsigned long long>(reference.steps));
    sweep::write_file_atomic(fs::path(out) / "tradeoff.csv",
                             csv_of({reference}, reference, nullptr));

    // The finished runs in study order, reference first; "particles" runs are labelled with
    // the size of their sample.
    auto finished_of = [&](const std::vector<std::optional<nlohmann::json>>& res) {
      std::vector<outcome> all{reference};
      for (std::size_t i = 0; i < res.size(); ++i) {
        if (!res[i]) continue;
        outcome o = outcome_of(specs[i], *res[i]);
        if (o.group == "particles") o.label = std::to_string(o.particles);
        all.push_back(o);
      }
      return all;
    };
    const auto on_commit =
        [&](std::size_t i, const std::vector<std::optional<nlohmann::json>>& res) {
      const outcome o = outcome_of(specs[i], *res[i]);
      const std::string label = o.group == "particles" ? std::to_string(o.particles) : o.label;
      std::printf("  %-22s %-16s %s\n", o.group.c_str(), label.c_str(),
                  o.ok ? (num(o.seconds) + " s").c_str() : ("failed: " + o.failure).c_str());
      std::fflush(stdout);
      sweep::write_file_atomic(fs::path(out) / "tradeoff.csv",
                               csv_of(finished_of(res), reference, nullptr));
    };
    const auto results = ctx.execute(specs, jobs, run_spec, on_commit);
    const std::vector<outcome> all = finished_of(results);
    if (ctx.interrupted()) stopped(all, &reference);

    std::string table;
    sweep::write_file_atomic(fs::path(out) / "tradeoff.csv", csv_of(all, reference, &table));
    std::printf("%s", table.c_str());
    nlohmann::ordered_json j;
    j["complete"] = true;
    j["finished_runs"] = ctx.finished_runs();
    j["runs"] = specs.size() + 1;
    sweep::write_file_atomic(fs::path(out) / "tradeoff.json", j.dump(2) + "\n");
    std::printf("\nwrote %s\n", (fs::path(out) / "tradeoff.csv").string().c_str());
    return 0;
  });
  ctx.finish(status);
  return status;
}
