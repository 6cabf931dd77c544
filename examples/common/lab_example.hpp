// Shared parts of the laboratory-test examples (examples/ucs, examples/direct_tension): the
// command-line options of the law, the sample and the loading, preparing or loading the
// bonded sample, resuming a saved test, the run loop with its progress line, VTK snapshots
// and checkpoints, the outputs (CSV curve, bond-break log, JSON summary, SVG pictures) and
// the checks of the programs' files before the first step.
#ifndef LITHODEM_EXAMPLES_LAB_EXAMPLE_HPP
#define LITHODEM_EXAMPLES_LAB_EXAMPLE_HPP

#include "coefficient_json.hpp"
#include "lithodem_include.hpp"
#include "program.hpp"
#include "program_checks.hpp"
#include "resume_check.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace lab_example {

using namespace lithodem;
namespace fs = std::filesystem;

/// The scene of both examples: the Jiang bond with the chosen envelope policies.
template <class Law>
using scene = simulation<dim2, detect::cell_grid, Law, integrate::velocity_verlet, damping::local>;

/// A macro-micro coefficient set lithodem ships (examples/calibrate/lithodem_coefficients*.txt)
/// with the sample it was fitted on, as its header states.
struct shipped_set {
  const char* file;
  const char* rock;
  std::size_t particles;
  std::uint64_t seed;
  const char* loading;
  double rate_compression;  ///< strain rate of the fit's compression tests (1/s; 0: not stated)
  double rate_tension;      ///< strain rate of the fit's tension tests (1/s; 0: not stated)
};

/// The shipped sets, by rock and sample size.
inline const std::vector<shipped_set>& shipped_sets() {
  static const std::vector<shipped_set> s = {
      {"lithodem_coefficients.txt", "basalt", 2000, 1, "the programs' default strain rates", 0, 0},
      {"lithodem_coefficients_10000.txt", "basalt", 10000, 1, "1 /s", 1, 1},
      {"lithodem_coefficients_10000_rhyolite.txt", "rhyolite", 10000, 1,
       "1 /s in compression, 0.25 /s in tension", 1, 0.25}};
  return s;
}

/// Where the shipped sets are looked for, in order: $LITHODEM_COEFFICIENT_DIR, the installed
/// <prefix>/share/lithodem/coefficients beside <prefix>/bin/<program>, the source tree the
/// program was built from (LITHODEM_COEFFICIENT_SOURCE_DIR, set by examples/CMakeLists.txt).
inline std::vector<fs::path> coefficient_dirs() {
  std::vector<fs::path> d;
  if (const char* e = std::getenv("LITHODEM_COEFFICIENT_DIR"); e != nullptr && *e != '\0')
    d.emplace_back(e);
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) d.push_back(exe.parent_path().parent_path() / "share" / "lithodem" / "coefficients");
#ifdef LITHODEM_COEFFICIENT_SOURCE_DIR
  d.emplace_back(LITHODEM_COEFFICIENT_SOURCE_DIR);
#endif
  return d;
}

/// The path of shipped set \p file. \throws io_error naming every folder searched.
inline fs::path find_shipped_set(const std::string& file) {
  std::string searched;
  for (const fs::path& dir : coefficient_dirs()) {
    std::error_code ec;
    if (fs::is_regular_file(dir / file, ec)) return dir / file;
    searched += (searched.empty() ? "" : ", ") + dir.string();
  }
  throw io_error("lithodem: the coefficient set " + file + " that lithodem ships is in none of " +
                 searched +
                 " (set LITHODEM_COEFFICIENT_DIR to the folder that holds it, or give "
                 "--coefficients paper or FILE)");
}

/// The shipped set for \p rock fitted at the sample size nearest \p particles (in ratio).
/// \throws std::logic_error when lithodem ships none for the rock.
inline const shipped_set& nearest_shipped_set(const std::string& rock, std::size_t particles) {
  const shipped_set* best = nullptr;
  const auto distance = [&](const shipped_set& s) {
    return std::abs(std::log(double(particles) / double(s.particles)));
  };
  for (const shipped_set& s : shipped_sets())
    if (rock == s.rock && (!best || distance(s) < distance(*best))) best = &s;
  if (!best) throw std::logic_error("lab_example: no shipped coefficient set for " + rock);
  return *best;
}

using examples::read_coefficient_file;

/// The coefficient set a run uses and where it came from.
struct coefficient_choice {
  weathering::macro_micro_coefficients set;
  std::string source;                ///< "paper", or the file read
  std::size_t fitted_particles = 0;  ///< 0: not known (paper, a user's file)
  std::uint64_t fitted_seed = 0;     ///< meaningful when fitted_particles > 0
  std::string fitted_loading;        ///< the loading of the fit, when known
  double fitted_rate = 0;            ///< strain rate of the fit for this test (1/s; 0: not known)
  bool nearest_size = false;         ///< a shipped set fitted at another sample size
  weathering::time_range supported;  ///< what the weathering chain supports with this set
};

/// Options shared by both programs.
struct options {
  // Sample.
  std::size_t particles = 2000;
  std::uint64_t seed = 1;
  std::string save_sample, load_sample;
  // Law: the rock at a weathering time through its weathering chain (Eqs. 1-14, Table 3) with
  // a macro-micro coefficient set, then overrides.
  std::string rock = "basalt";
  std::string coefficients = "lithodem";
  std::optional<coefficient_choice> choice;  // set by choose_coefficients()
  double weathering_ka = 0.0;
  std::string envelope = "logarithmic";
  std::string interaction = "elliptical";
  std::optional<double> kn, ks, rt, rc, mu_p, beta_p, mu_b, beta_b, density;
  double bond_stiffness_ratio = 1.0;
  double bond_width_ratio = 1.5;
  double bond_gap_ratio = lab::rock_sample_params{}.bond_gap_ratio;
  // Run.
  double alpha = 0.7;
  double density_scaling = 1.0;
  int threads = 1;
  std::string out;
  std::size_t snapshots = 10;
  std::uint64_t checkpoint_every = 0;
  std::string checkpoint_file;
  std::string resume;
  bool quiet = false;
  // The parsed command line (set by add_options()): what a resume compares with the saved run.
  const CLI::App* app = nullptr;
  bool overwrite = false;
};

/// Adds the shared options to \p app.
inline void add_options(CLI::App& app, options& o) {
  o.app = &app;
  app.add_option("-n,--particles", o.particles,
                 "number of discs of a new sample (the paper: 10000)")
      ->check(CLI::Range(std::size_t{50}, std::size_t{2000000}))
      ->capture_default_str();
  app.add_option("--seed", o.seed, "random seed of the sample generation")
      ->check(program::count_in(0, std::numeric_limits<long long>::max()))
      ->capture_default_str();
  app.add_option("--out", o.out, "output folder (a new one, or see --overwrite)")
      ->capture_default_str();
  app.add_flag("--overwrite", o.overwrite, "replace the results of an earlier run in --out");
  app.add_option("--save-sample", o.save_sample, "save the prepared sample (checkpoint) to FILE");
  app.add_option("--load-sample", o.load_sample,
                 "load a sample saved with --save-sample instead of preparing one")
      ->check(CLI::ExistingFile);
  app.add_option("--rock", o.rock,
                 "the rock: basalt (Table 2, BW0) or rhyolite (Table 1); its weathering chain "
                 "gives the micro-parameters (Eqs. 11-14)")
      ->check(CLI::IsMember({"basalt", "rhyolite"}))
      ->capture_default_str();
  app.add_option("--coefficients", o.coefficients,
                 "macro-micro coefficient set (Eqs. 5-10): lithodem (the set lithodem calibrated "
                 "for the rock, at the nearest sample size), paper, or a FILE (key = value text "
                 "or JSON)")
      ->capture_default_str();
  app.add_option("--weathering-time", o.weathering_ka,
                 "weathering time (ka) of the rock; must lie in the range its chain supports "
                 "(basalt with the lithodem set: 0 to 12 ka)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--envelope", o.envelope, "Jiang bond envelope shape")
      ->check(CLI::IsMember({"logarithmic", "parabolic"}))
      ->capture_default_str();
  app.add_option("--interaction", o.interaction, "shear-rolling interaction of the envelope")
      ->check(CLI::IsMember({"elliptical", "separate"}))
      ->capture_default_str();
  app.add_option("--kn", o.kn,
                 "particle normal stiffness k_n (N/m per m thickness); default: Eq. (13)")
      ->check(CLI::PositiveNumber);
  app.add_option("--ks", o.ks, "particle tangential stiffness k_s (N/m); default: Eqs. (12)-(13)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--rt", o.rt, "bond tensile strength R_t (N); default: Eq. (11)")
      ->check(CLI::PositiveNumber);
  app.add_option("--rc", o.rc, "bond compressive strength R_c (N); default: Eq. (14)")
      ->check(CLI::PositiveNumber);
  app.add_option("--mu-p", o.mu_p, "inter-particle friction mu_p (Table 3: 1)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--beta-p", o.beta_p, "inter-particle rolling coefficient beta_p (Table 3: 1.5)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--mu-b", o.mu_b, "inter-bond friction mu_b (Table 3: 0.5)")
      ->check(CLI::PositiveNumber);
  app.add_option("--beta-b", o.beta_b, "inter-bond rolling coefficient beta_b (Table 3: 0.5)")
      ->check(CLI::PositiveNumber);
  app.add_option("--density", o.density, "particle density (kg/m^3, Table 3: 2700)")
      ->check(CLI::PositiveNumber);
  app.add_option("--bond-stiffness-ratio", o.bond_stiffness_ratio,
                 "bond spring / particle spring stiffness")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--bond-width-ratio", o.bond_width_ratio, "bond width / common radius")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--bond-gap", o.bond_gap_ratio,
                 "bonds at pairs whose gap is at most this fraction of the mean radius")
      ->check(CLI::Range(0.0, 0.5))
      ->capture_default_str();
  app.add_option("--damping", o.alpha, "local damping coefficient alpha (Potyondy & Cundall: 0.7)")
      ->check(CLI::Range(0.0, 0.99))
      ->capture_default_str();
  app.add_option("--density-scaling", o.density_scaling,
                 "inertial mass factor (1: physical masses)")
      ->check(CLI::Range(1.0, 1.0e6))
      ->capture_default_str();
  app.add_option("--threads", o.threads, "threads of the force loop")
      ->check(program::thread_count())
      ->capture_default_str();
  app.add_option("--snapshots", o.snapshots,
                 "VTK snapshots spread over the test up to its stop: N to 2N are kept besides the "
                 "first and last states (0: none; docs/lab-tests.md)")
      ->check(program::count_in(0, 100000))
      ->capture_default_str();
  app.add_option("--checkpoint-every", o.checkpoint_every,
                 "save the running test every N steps (0: never)")
      ->check(program::count_in(0, std::numeric_limits<long long>::max()))
      ->capture_default_str();
  app.add_option("--checkpoint-file", o.checkpoint_file,
                 "checkpoint of the running test (default: OUT/test.ckpt)");
  app.add_option("--resume", o.resume,
                 "continue the test saved in this checkpoint (same law options)")
      ->check(CLI::ExistingFile);
  app.add_flag("--quiet", o.quiet, "no progress line");
}

/// Adds the loading options both tests take (\p p: lab::compression_params or
/// lab::tension_params): strain rate, the stop rule and the record spacing, in the order the
/// programs list them. \p min_max_strain and \p min_record_strain are the lower ends of the
/// accepted --max-strain and --record-strain.
template <class Params>
void add_loading_options(CLI::App& app, Params& p, double min_max_strain,
                         double min_record_strain) {
  app.add_option("--strain-rate", p.strain_rate, "axial strain rate (1/s)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--max-strain", p.stop.max_strain, "stop at this axial strain in any case")
      ->check(CLI::Range(min_max_strain, 0.5))
      ->capture_default_str();
  app.add_option("--post-peak", p.stop.post_peak_fraction,
                 "stop once the stress fell below this fraction of the peak")
      ->check(CLI::Range(0.01, 0.99))
      ->capture_default_str();
  app.add_option("--record-strain", p.record_strain, "axial strain between records")
      ->check(CLI::Range(min_record_strain, 1e-2))
      ->capture_default_str();
}

/// Adds the window of the E and nu fit (\p p as in add_loading_options()).
template <class Params>
void add_fit_options(CLI::App& app, Params& p) {
  app.add_option("--fit-low", p.fit.low, "lower end of the E and nu fit (fraction of the peak)")
      ->check(CLI::Range(0.0, 0.99))
      ->capture_default_str();
  app.add_option("--fit-high", p.fit.high, "upper end of the E and nu fit (fraction of the peak)")
      ->check(CLI::Range(0.01, 1.0))
      ->capture_default_str();
}

/// The unweathered rock of --rock.
inline weathering::unweathered_rock rock_of(const options& o) {
  return o.rock == "rhyolite" ? weathering::rhyolite_unweathered()
                              : weathering::basalt_unweathered();
}

/// The weathering chain of the options: the paper's macro laws (1)-(4), the chosen
/// coefficient set, the rock.
inline weathering::weathering_chain chain_of(const options& o) {
  if (!o.choice) throw std::logic_error("lab_example: choose_coefficients() was not called");
  return weathering::weathering_chain(weathering::paper::macro_laws(),
                                      weathering::macro_micro_relations(o.choice->set), rock_of(o));
}

/// The sample size the coefficient set should fit: the saved sample's (its JSON beside it)
/// with --load-sample, else --particles.
inline std::size_t sample_size_of(const options& o) {
  if (!o.load_sample.empty() && fs::exists(o.load_sample + ".json")) {
    std::ifstream in(o.load_sample + ".json");
    const nlohmann::json side = nlohmann::json::parse(in, nullptr, false);
    if (side.is_object() && side.contains("particles") && side["particles"].is_number_unsigned())
      return side["particles"].get<std::size_t>();
  }
  return o.particles;
}

/// Resolves --coefficients for --rock into o.choice and checks --weathering-time against the
/// range the chain supports with it. The default (lithodem) takes the shipped set of the rock
/// fitted at the sample size nearest this run's (in ratio), with a warning on stderr when the
/// size differs, and when \p strain_rate (1/s) is not the one the set was fitted at for this
/// test (\p tension: direct tension, else compression). Prints the set on stdout.
/// \throws program::usage_error for a time outside the chain's range or an unreadable FILE.
inline void choose_coefficients(options& o, double strain_rate, bool tension) {
  coefficient_choice c;
  const std::size_t n = sample_size_of(o);
  if (o.coefficients == "paper") {
    c.set = weathering::paper::coefficients();
    c.source = "paper";
  } else if (o.coefficients == "lithodem") {
    const shipped_set* best = &nearest_shipped_set(o.rock, n);
    const fs::path path = find_shipped_set(best->file);
    c.set = read_coefficient_file(path.string());
    c.source = path.string();
    c.fitted_particles = best->particles;
    c.fitted_seed = best->seed;
    c.fitted_loading = best->loading;
    c.fitted_rate = tension ? best->rate_tension : best->rate_compression;
    c.nearest_size = best->particles != n;
  } else {
    program::check_input_file("--coefficients", o.coefficients);
    try {
      c.set = read_coefficient_file(o.coefficients);
    } catch (const lithodem::error& e) {
      throw program::usage_error(std::string("--coefficients: ") + e.what());
    }
    c.source = o.coefficients;
  }
  o.choice = c;
  const weathering::weathering_chain chain = chain_of(o);
  o.choice->supported = chain.supported_range();
  try {
    chain.check(units::from_ka(o.weathering_ka));
  } catch (const lithodem::error& e) {
    throw program::usage_error("--weathering-time = " + io::format_number(o.weathering_ka) +
                               " ka is outside the weathering chain of the " + o.rock +
                               " with the coefficient set '" + c.set.name + "' (" +
                               chain.supported_range().to_string_ka() + "): " + e.what());
  }
  std::cout << "coefficient set: " << c.set.name << " (" << c.source << ")";
  if (c.fitted_particles > 0)
    std::cout << ", fitted on " << c.fitted_particles << " discs, seed " << c.fitted_seed
              << ", loaded at " << c.fitted_loading;
  std::cout << "; " << o.rock << " at " << o.weathering_ka << " ka (the chain supports "
            << chain.supported_range().to_string_ka() << ")\n";
  if (c.nearest_size)
    std::cerr << "warning: lithodem has no coefficient set for the " << o.rock << " fitted at " << n
              << " discs; using the nearest, " << c.set.name << " (fitted at " << c.fitted_particles
              << " discs): the DEM's response depends on the sample size, so expect larger "
                 "errors than the validated ones (or calibrate a set for this size with "
                 "examples/calibrate and give it with --coefficients FILE)\n";
  if (c.fitted_rate > 0 && std::abs(strain_rate - c.fitted_rate) > 1e-9 * c.fitted_rate)
    std::cerr << "warning: " << c.set.name << " was fitted with the "
              << (tension ? "direct tension" : "compression") << " tests loaded at "
              << c.fitted_rate << " /s; this run loads at " << strain_rate
              << " /s, where the response differs (give --strain-rate " << c.fitted_rate
              << " for the conditions of the fit)\n";
  if (!c.nearest_size && c.fitted_particles > 0 && o.load_sample.empty() && o.seed == c.fitted_seed)
    std::cout << "note: this sample (seed " << o.seed
              << ") is the one the set was fitted on: the run reproduces the fit, it is no "
                 "prediction (give another --seed for one)\n";
}

/// The coefficient set as JSON (summary.json, the saved sample's JSON).
inline nlohmann::json coefficients_json(const options& o) {
  if (!o.choice) return nullptr;
  const coefficient_choice& c = *o.choice;
  nlohmann::json j = {{"option", o.coefficients},
                      {"name", c.set.name},
                      {"source", c.source},
                      {"nearest_size", c.nearest_size},
                      {"supported_ka",
                       {units::to_ka(c.supported.lo), units::to_ka(c.supported.hi)}}};
  if (c.fitted_rate > 0) j["fitted_strain_rate_per_s"] = c.fitted_rate;
  if (c.fitted_particles > 0) {
    j["fitted_particles"] = c.fitted_particles;
    j["fitted_seed"] = c.fitted_seed;
    j["fitted_loading"] = c.fitted_loading;
  }
  return j;
}

/// The micro-parameters: the rock's weathering chain at the weathering time, then the overrides.
inline weathering::jiang_micro_parameters micro_of(const options& o) {
  weathering::jiang_micro_parameters m = chain_of(o).micro(units::from_ka(o.weathering_ka));
  if (o.kn) m.kn = *o.kn;
  if (o.ks) m.ks = *o.ks;
  if (o.rt) m.rt = *o.rt;
  if (o.rc) m.rc = *o.rc;
  if (o.mu_p) m.mu_p = *o.mu_p;
  if (o.beta_p) m.beta_p = *o.beta_p;
  if (o.mu_b) m.mu_b = *o.mu_b;
  if (o.beta_b) m.beta_b = *o.beta_b;
  if (o.density) m.density = *o.density;
  return m;
}

/// The law parameters of the options.
inline contact::jiang_bond_params law_of(const options& o) {
  contact::jiang_bond_params p = lab::jiang_bond_params_from(micro_of(o), o.bond_stiffness_ratio);
  p.bond_width_ratio = o.bond_width_ratio;
  return p;
}

/// The law parameters as JSON (SI, units in the keys).
inline nlohmann::json law_json(const options& o) {
  const contact::jiang_bond_params p = law_of(o);
  return {{"law", "jiang_bond"},
          {"envelope", o.envelope},
          {"interaction", o.interaction},
          {"rock", o.rock},
          {"coefficients", coefficients_json(o)},
          {"weathering_time_ka", o.weathering_ka},
          {"kn_N_per_m", p.kn},
          {"ks_N_per_m", p.ks},
          {"Rt_N", p.tensile_strength},
          {"Rc_N", p.compressive_strength},
          {"mu_p", p.friction},
          {"beta_p", p.rolling_coefficient},
          {"mu_b", p.bond_friction},
          {"beta_b", p.bond_rolling_coefficient},
          {"bond_stiffness_ratio", p.bond_normal_stiffness_ratio},
          {"bond_width_ratio", p.bond_width_ratio},
          {"density_kg_per_m3", micro_of(o).density},
          {"local_damping", o.alpha}};
}

/// Calls f.template operator()<Law>() with the Jiang bond of the chosen envelope policies.
template <class F>
int with_law(const options& o, F&& f) {
  using namespace contact;
  if (o.envelope == "logarithmic") {
    if (o.interaction == "elliptical")
      return f.template operator()<jiang_bond<envelope::logarithmic, interaction::elliptical>>();
    return f.template operator()<jiang_bond<envelope::logarithmic, interaction::separate>>();
  }
  if (o.interaction == "elliptical")
    return f.template operator()<jiang_bond<envelope::parabolic, interaction::elliptical>>();
  return f.template operator()<jiang_bond<envelope::parabolic, interaction::separate>>();
}

/// Seconds since \p t0.
inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// Prepares the bonded sample (or loads it) into the empty scene \p sim. Returns the time
/// spent (s).
template <class Sim>
double prepare_or_load(Sim& sim, const options& o) {
  const auto t0 = std::chrono::steady_clock::now();
  auto say = [&](const std::string& s) {
    if (!o.quiet) std::cerr << "  " << s << '\n' << std::flush;  // progress: stderr
  };
  if (!o.load_sample.empty()) {
    io::load_checkpoint(sim, o.load_sample);
    std::cout << "sample loaded from " << o.load_sample << ": " << sim.particles().size()
              << " particles, " << sim.bond_count() << " bonds\n";
    const fs::path side = o.load_sample + ".json";
    if (fs::exists(side)) {
      std::ifstream in(side);
      const nlohmann::json saved = nlohmann::json::parse(in);
      const nlohmann::json now = law_json(o);
      for (const char* key : {"kn_N_per_m", "ks_N_per_m", "bond_stiffness_ratio",
                              "bond_width_ratio", "density_kg_per_m3"}) {
        if (saved["law"].contains(key) && saved["law"][key] != now[key])
          std::cout << "warning: the sample was prepared with " << key << " = " << saved["law"][key]
                    << ", this run uses " << now[key]
                    << ": the stress locked in at consolidation differs from a sample prepared "
                       "with it\n";
      }
    }
    return seconds_since(t0);
  }
  const weathering::jiang_micro_parameters m = micro_of(o);
  lab::rock_sample_params rp;
  rp.generation = lab::paper_sample(o.particles, o.seed);
  rp.generation.density = m.density;
  rp.bond_gap_ratio = o.bond_gap_ratio;
  const auto& gen = rp.generation;
  std::cout << "preparing a sample of " << o.particles << " discs (" << units::to_mm(gen.width)
            << " mm x " << units::to_mm(gen.height)
            << " mm): multilayer under-compaction, consolidation under "
            << sample::consolidation_params{}.vertical_stress / units::kPa << " kPa, bonding\n"
            << std::flush;
  const sample::consolidation_result c = lab::prepare_rock_sample(sim, rp, say);
  std::cout << "sample ready: " << sim.particles().size() << " particles, " << c.bonds << " bonds, "
            << seconds_since(t0) << " s\n";
  if (!o.save_sample.empty()) {
    io::save_checkpoint(sim, o.save_sample);
    nlohmann::json side = {{"particles", o.particles},
                           {"seed", o.seed},
                           {"law", law_json(o)},
                           {"bonds", c.bonds},
                           {"bond_gap_ratio", o.bond_gap_ratio},
                           {"width_m", c.width},
                           {"height_m", c.height}};
    std::ofstream(o.save_sample + ".json") << side.dump(2) << '\n';
    std::cout << "sample saved to " << o.save_sample << '\n';
  }
  return seconds_since(t0);
}

/// Options that define the physics, the loading or the specimen of a test: a resume must give
/// the values of the saved run. Names absent from a program are skipped.
inline const std::vector<std::string>& defining_option_names() {
  static const std::vector<std::string> n = {"--weathering-time",
                                             "--rock",
                                             "--coefficients",
                                             "--envelope",
                                             "--interaction",
                                             "--kn",
                                             "--ks",
                                             "--rt",
                                             "--rc",
                                             "--mu-p",
                                             "--beta-p",
                                             "--mu-b",
                                             "--beta-b",
                                             "--density",
                                             "--bond-stiffness-ratio",
                                             "--bond-width-ratio",
                                             "--damping",
                                             "--density-scaling",
                                             "--strain-rate",
                                             "--max-strain",
                                             "--post-peak",
                                             "--record-strain",
                                             "--fit-low",
                                             "--fit-high",
                                             "--seating-stress",
                                             "--neck-width",
                                             "--neck-length",
                                             "--taper-length",
                                             "--grip-length"};
  return n;
}

/// Options that made the sample: the sample of a resumed test is the saved one, so these are
/// compared only when the resume gives them.
inline const std::vector<std::string>& sample_option_names() {
  static const std::vector<std::string> n = {"--particles", "--seed", "--load-sample",
                                             "--bond-gap"};
  return n;
}

/// Options that change only how a test runs or what it writes: a resume may change them.
inline const std::vector<std::string>& running_option_names() {
  static const std::vector<std::string> n = {
      "--threads", "--snapshots", "--checkpoint-every", "--checkpoint-file", "--quiet", "--out"};
  return n;
}

/// The command line of a test as saved with its checkpoint: every defining, sample and
/// running option with its value, and whether it was given.
inline std::string options_note(const options& o) {
  nlohmann::json j;
  if (!o.app) return j.dump();
  for (const auto* group :
       {&defining_option_names(), &sample_option_names(), &running_option_names()}) {
    for (const std::string& n : *group) {
      const CLI::Option* opt = o.app->get_option_no_throw(n);
      if (!opt) continue;
      j["options"][n] = {{"value", program::given_or_default(*o.app, n)},
                         {"given", opt->count() > 0}};
    }
  }
  return j.dump();
}

/// Checks the options of a resume against those saved with the checkpoint (\p note):
/// \throws program::resume_refused naming the first defining option that differs and both
/// values. Prints one line on stderr naming the running options this run takes that differ
/// from the saved run's.
inline void check_resume(const options& o, const std::string& note) {
  if (!o.app) return;
  const std::string lab = o.resume + ".lab";
  nlohmann::json saved;
  try {
    saved = nlohmann::json::parse(note);
  } catch (const nlohmann::json::exception&) {
    throw program::resume_refused("'" + lab +
                                  "' holds no readable options of the saved run, so "
                                  "this resume cannot be checked against them");
  }
  if (!saved.contains("options") || !saved["options"].is_object())
    throw program::resume_refused("'" + lab +
                                  "' holds no options of the saved run (saved by "
                                  "another program?), so this resume cannot be checked");
  const nlohmann::json& so = saved["options"];
  auto shown = [](const std::string& v) { return v.empty() ? std::string("not given") : v; };
  auto check = [&](const std::string& n, bool only_if_given) {
    const CLI::Option* opt = o.app->get_option_no_throw(n);
    if (!opt || (only_if_given && opt->count() == 0)) return;
    const std::string now = program::given_or_default(*o.app, n);
    const std::string was = so.contains(n) ? so[n].value("value", std::string{}) : std::string{};
    if (!program::same_value(now, was))
      throw program::resume_refused(
          n + " is " + shown(now) + " in this run but " + shown(was) + " in the saved run '" +
          o.resume + "': a resume continues the saved physics and loading (" +
          (was.empty() ? "leave " + n + " out" : "give " + n + " " + was) +
          ", or start a new run)");
  };
  for (const std::string& n : defining_option_names()) check(n, false);
  for (const std::string& n : sample_option_names()) check(n, true);
  std::string changed;
  for (const std::string& n : running_option_names()) {
    if (!o.app->get_option_no_throw(n)) continue;
    const std::string now = program::given_or_default(*o.app, n);
    const std::string was = so.contains(n) ? so[n].value("value", std::string{}) : std::string{};
    if (!program::same_value(now, was))
      changed +=
          (changed.empty() ? "" : ", ") + n + " " + shown(now) + " (saved run: " + shown(was) + ")";
  }
  if (!changed.empty()) std::cerr << "resume: this run takes " << changed << '\n';
}

/// The test of a program: resumed from o.resume, or \p set_up() on the sample prepared (or
/// loaded) into \p sim, scaled by o.density_scaling. \p prep_s gets the time the sample
/// took (s; unchanged when resumed).
template <class Test, class Sim, class SetUp>
Test resume_or_set_up(Sim& sim, const options& o, double& prep_s, SetUp&& set_up) {
  if (!o.resume.empty()) {
    auto t = [&] {
      try {
        return Test::resume(sim, o.resume);
      } catch (const lithodem::error& e) {
        throw program::resume_refused(e.what());
      }
    }();
    check_resume(o, t.note());
    std::cout << "resumed from " << o.resume << " at step " << sim.step_count() << '\n';
    return t;
  }
  prep_s = prepare_or_load(sim, o);
  if (o.density_scaling != 1.0) sim.set_density_scaling(o.density_scaling);
  return set_up();
}

/// The checkpoint of the running test: --checkpoint-file, or OUT/test.ckpt.
inline fs::path checkpoint_path(const options& o) {
  return o.checkpoint_file.empty() ? fs::path(o.out) / "test.ckpt" : fs::path(o.checkpoint_file);
}

/// Streams the results of a running test into OUT as they are recorded: curve.csv gets each
/// record and bond_breaks.csv each breakage, flushed at once, so a killed run loses at most
/// what came after the last record. Both files are first written from what the test holds
/// (on a resume: the saved records and breaks, whatever a killed run left after its
/// checkpoint); the rows are those of lab::write_records_csv() and
/// io::write_bond_events_csv(), byte for byte.
template <class Sim, class Test>
class result_stream {
 public:
  result_stream(const Sim& sim, const Test& test, const fs::path& out)
      : m_sim(sim), m_test(test), m_curve(out / "curve.csv", lab::record_csv_columns()),
        m_breaks_path((out / "bond_breaks.csv").string()),
        m_breaks(m_breaks_path, std::ios::trunc) {
    if (!m_breaks)
      throw io_error("lithodem: cannot open '" + m_breaks_path +
                     "' for writing the bond-event log");
    m_breaks << io::bond_events_csv_header(Sim::dim) << '\n';
    m_breaks.flush();
    update();
  }

  /// Writes the records and breaks that came since the last call.
  void update() {
    const auto& r = m_test.records();
    if (r.size() > m_rows) {
      for (std::size_t k = m_rows; k < r.size(); ++k)
        lab::write_record_row(m_curve, r[k], m_test.bonds_at_start());
      m_curve.flush();
      m_rows = r.size();
    }
    const auto& ev = m_sim.events().events();
    if (ev.size() > m_events) {
      for (std::size_t k = m_events; k < ev.size(); ++k) io::write_bond_event_row(m_breaks, ev[k]);
      m_breaks.flush();
      if (!m_breaks)
        throw io_error("lithodem: writing the bond-event log to '" + m_breaks_path + "' failed");
      m_events = ev.size();
    }
  }

 private:
  const Sim& m_sim;
  const Test& m_test;
  io::csv_writer m_curve;
  std::string m_breaks_path;
  std::ofstream m_breaks;
  std::size_t m_rows = 0;
  std::size_t m_events = 0;
};

/// When the VTK snapshots of a running test are taken: spread evenly in axial strain over the
/// test's actual course, whose end (the post-peak stop) is not known in advance. The strain
/// axis is cut into bins of width w = record_strain x 2^level; a snapshot is due at the first
/// record of each new bin. When the strain passes 2 N bins (N = --snapshots), the bin width
/// doubles and the snapshots that no longer open a bin are erased, so a test that ends at
/// strain e keeps between N and 2 N snapshots (fewer only when it has fewer records), at
/// spacings of e / 2N to e / N, besides the first state and the last. The state is a
/// function of the records alone: a resumed test rebuilds it by replaying the saved curve.
class snapshot_schedule {
 public:
  /// \p target: N (0: none); \p spacing: the record spacing in axial strain (> 0).
  snapshot_schedule(std::size_t target, double spacing) : m_target(target), m_width(spacing) {}

  /// Offers the record of axial strain \p strain taken at step \p step. Returns whether a
  /// snapshot is due now; appends to \p erase the steps of snapshots taken earlier that the
  /// schedule no longer keeps.
  bool offer(double strain, std::uint64_t step, std::vector<std::uint64_t>& erase) {
    if (m_target == 0) return false;
    const double e = std::abs(strain);
    while (bin(e) > 2 * m_target) {
      m_width *= 2;
      std::uint64_t last = 0;
      std::vector<kept> keep;
      for (const kept& k : m_kept) {
        if (bin(k.strain) > last) {
          last = bin(k.strain);
          keep.push_back(k);
        } else {
          erase.push_back(k.step);
        }
      }
      m_kept = std::move(keep);
    }
    if (bin(e) <= (m_kept.empty() ? 0 : bin(m_kept.back().strain))) return false;
    m_kept.push_back({step, e});
    return true;
  }
  /// Snapshots kept (besides the first state and the last).
  std::size_t kept_count() const noexcept { return m_kept.size(); }

 private:
  struct kept {
    std::uint64_t step;
    double strain;
  };
  std::uint64_t bin(double e) const { return static_cast<std::uint64_t>(std::floor(e / m_width)); }
  std::size_t m_target;
  double m_width;
  std::vector<kept> m_kept;
};

/// Runs a lab test to its end with a progress line, VTK snapshots (the first state of a new
/// test, those of snapshot_schedule, the last state), checkpoints and the results streamed
/// by \p stream. Checks for an interrupt (program::interrupt_requested())
/// before every step; on one, saves the test to checkpoint_path() and returns false (the test
/// stopped after a complete step). Returns true when the test finished.
template <class Sim, class Test>
bool run_test(Sim& sim, Test& test, const options& o, io::vtk_series* vtk, double max_strain,
              result_stream<Sim, Test>* stream) {
  const double dt = static_cast<double>(sim.time_step());
  const auto expected = static_cast<std::uint64_t>(max_strain / (test.setup().strain_rate * dt));
  io::progress_options po;
  po.label = "loading (steps to the maximum strain)";
  // Progress goes to stderr, so that stdout holds the results alone (program | tee works).
  io::progress_meter meter(std::cerr, sim.step_count() + expected, po, sim.step_count());
  const std::uint64_t chunk = 200;
  snapshot_schedule schedule(vtk ? o.snapshots : 0, test.state().params.record_strain);
  std::vector<std::uint64_t> erase;
  // A resumed test replays its saved records: the schedule then keeps what the interrupted
  // run had written (its files, listed in the collections up to the checkpoint).
  for (const auto& r : test.records()) schedule.offer(r.axial_strain, r.step, erase);
  erase.clear();
  std::size_t offered = test.records().size();
  std::uint64_t last_vtk = std::numeric_limits<std::uint64_t>::max();
  auto snapshot = [&] {
    vtk->write(sim);
    last_vtk = sim.step_count();
  };
  std::uint64_t since_ckpt = 0;
  std::uint64_t hook = program::interrupt_hook_step();
  const fs::path ckpt = checkpoint_path(o);
  if (vtk && o.resume.empty()) snapshot();
  bool stopped_early = false;
  while (!test.finished()) {
    // One step at a time: an interrupt is seen after the step that is running.
    for (std::uint64_t k = 0; k < chunk && !test.finished(); ++k) {
      if (hook > 0 && sim.step_count() >= hook) {
        hook = 0;
        std::raise(SIGINT);
      }
      if (program::interrupt_requested()) break;
      test.advance(1);
      ++since_ckpt;
      if (stream) stream->update();
      // Records come at most one a step: a due snapshot is the state of its record.
      for (; offered < test.records().size(); ++offered) {
        const auto& r = test.records()[offered];
        const bool due = schedule.offer(r.axial_strain, r.step, erase);
        for (const std::uint64_t s : erase) vtk->erase(s);
        erase.clear();
        if (due) snapshot();
      }
    }
    if (!o.quiet) meter.update(sim.step_count(), sim.time());
    if (program::interrupt_requested() && !test.finished()) {
      stopped_early = true;
      break;
    }
    // Only a running test is saved: the last checkpoint is then one a resumed run continues
    // from, not the finished state.
    if (o.checkpoint_every > 0 && since_ckpt >= o.checkpoint_every && !test.finished()) {
      since_ckpt = 0;
      test.save(ckpt, options_note(o));
    }
  }
  if (stopped_early) {
    if (!o.quiet) std::cerr << '\n';
    test.save(ckpt, options_note(o));
    return false;
  }
  if (!o.quiet) meter.finish(sim.step_count(), sim.time());
  if (vtk && last_vtk != sim.step_count()) snapshot();
  return true;
}

/// The quasi-static indicators and verdict of \p test (lab/quasi_static.hpp), the end forces
/// compared above the fit window's lower end.
template <class Test>
lab::quasi_static_report quasi_static_of(const Test& test) {
  return lab::judge_quasi_static(test.records(), test.setup(),
                                 lab::quasi_static_criteria_for(Test::test_name),
                                 test.state().params.fit.low);
}

/// The "quasi_static" block of summary.json: the indicators, the verdict ("ok", every check of
/// lab::quasi_static_criteria), the checks that failed, the limits and the rate estimated to
/// meet them (lab::quasi_static_rate_from()).
template <class Test>
nlohmann::json quasi_static_json(const lab::quasi_static_report& q, const lab::test_summary& s,
                                 const lab::test_setup& st) {
  const lab::quasi_static_criteria c = lab::quasi_static_criteria_for(Test::test_name);
  return {{"force_imbalance", q.max_force_imbalance},
          {"mean_force_imbalance", q.mean_force_imbalance},
          {"force_imbalance_at_peak", q.force_imbalance_at_peak},
          {"inertial_number", q.inertial_number},
          {"secant_modulus_Pa", q.secant_modulus},
          {"wave_speed_m_per_s", q.wave_speed},
          {"transit_time_s", q.transit_time},
          {"time_to_peak_s", q.time_to_peak},
          {"transits_to_peak", q.transits_to_peak},
          {"wave_crossing_strain", q.transit_strain},
          {"wave_crossing_over_strain_at_peak",
           q.transits_to_peak > 0 ? 1.0 / q.transits_to_peak : 0.0},
          {"force_and_inertia_ok", s.quasi_static},
          {"suggested_strain_rate_per_s", lab::quasi_static_rate_from(q, st, c)},
          {"failed", q.failed},
          {"limits",
           {{"max_force_imbalance", c.max_force_imbalance},
            {"mean_force_imbalance", c.mean_force_imbalance},
            {"inertial_number", c.inertial_number},
            {"min_transits_to_peak", c.min_transits_to_peak}}},
          {"ok", q.quasi_static}};
}

/// The summary as JSON (SI; units in the keys).
template <class Sim, class Test>
nlohmann::json summary_json(const Sim& sim, const Test& test, const options& o,
                            const lab::test_summary& s, double prep_s, double setup_s,
                            double test_s) {
  const auto& st = test.setup();
  const double b0 = s.bonds_at_start > 0 ? static_cast<double>(s.bonds_at_start) : 1.0;
  nlohmann::json j;
  j["complete"] = test.finished();
  j["E_Pa"] = s.elastic_ok ? nlohmann::json(s.elastic.E) : nlohmann::json(nullptr);
  j["nu"] = s.elastic_ok ? nlohmann::json(s.elastic.nu) : nlohmann::json(nullptr);
  j["E_gauge_Pa"] = s.elastic_ok ? nlohmann::json(s.elastic.E_gauge) : nlohmann::json(nullptr);
  j["nu_gauge"] = s.elastic_ok ? nlohmann::json(s.elastic.nu_gauge) : nlohmann::json(nullptr);
  j["peak_stress_Pa"] = s.peak.stress;
  j["strain_at_peak"] = s.peak.strain;
  j["stop_reason"] = lab::to_string(s.stopped);
  j["broken_bonds"] = {{"tension", s.broken_tension},
                       {"compression", s.broken_compression},
                       {"shear", s.broken_shear},
                       {"rolling", s.broken_rolling},
                       {"shear_rolling", s.broken_shear + s.broken_rolling},
                       {"total", s.broken_tension + s.broken_compression + s.broken_shear +
                                     s.broken_rolling}};
  j["bonds_at_start"] = s.bonds_at_start;
  j["failure_rate_tension"] = static_cast<double>(s.broken_tension) / b0;
  j["failure_rate_shear_rolling"] = static_cast<double>(s.broken_shear + s.broken_rolling) / b0;
  j["elastic_fit"] = {{"low_fraction_of_peak", test.state().params.fit.low},
                      {"high_fraction_of_peak", test.state().params.fit.high},
                      {"stress_low_Pa", s.elastic.stress_low},
                      {"stress_high_Pa", s.elastic.stress_high},
                      {"points", s.elastic.points},
                      {"r_squared", s.elastic.r_squared}};
  j["quasi_static"] = quasi_static_json<Test>(quasi_static_of(test), s, st);
  j["setup"] = {{"particles", sim.particles().size()},
                {"width_m", st.width},
                {"length_m", st.length},
                {"strain_rate_per_s", st.strain_rate},
                {"end_velocity_m_per_s", st.end_velocity},
                {"time_step_s", st.time_step},
                {"density_scaling", st.mass_scale},
                {"mean_diameter_m", st.mean_diameter},
                {"at_rest_before_loading", st.at_rest},
                {"rest_steps", st.rest_steps},
                {"loading_steps", st.loading_steps},
                {"records", test.records().size()}};
  j["law"] = law_json(o);
  j["timing"] = {{"preparation_s", prep_s},
                 {"setup_s", setup_s},
                 {"test_s", test_s},
                 {"threads", o.threads}};
  return j;
}

/// Writes curve.csv, bond_breaks.csv and summary.json (\p j) into \p out, finished or not.
/// \throws io_error when summary.json cannot be written (the CSV writers throw their own).
template <class Sim, class Test>
void write_results(const Sim& sim, const Test& test, const lab::test_summary& s,
                   const fs::path& out, const nlohmann::json& j) {
  lab::write_records_csv(out / "curve.csv", test.records(), s.bonds_at_start);
  io::write_bond_events_csv((out / "bond_breaks.csv").string(), sim.events());
  std::ofstream f(out / "summary.json");
  f << j.dump(2) << '\n';
  f.flush();
  if (!f) throw io_error("lithodem: writing '" + (out / "summary.json").string() + "' failed");
}

/// Writes the outputs of a finished test into o.out and prints the results.
template <class Sim, class Test>
void write_outputs(const Sim& sim, const Test& test, const options& o,
                   const std::string& stress_name, double prep_s, double setup_s, double test_s) {
  const fs::path out(o.out);
  const lab::test_summary s = test.summary();
  write_results(sim, test, s, out, summary_json(sim, test, o, s, prep_s, setup_s, test_s));
  lab::write_failure_figure_svg(sim, out / "failure.svg", test.first_loading_event());
  lab::write_sample_svg(sim, out / "sample.svg", test.first_loading_event());
  lab::write_bond_network_svg(sim, out / "bond_network.svg");
  lab::write_failed_bonds_svg(sim, out / "failed_bonds.svg", test.first_loading_event());

  std::printf("\n");
  if (s.elastic_ok) {
    std::printf("E   = %.4g GPa   (slope of stress against axial strain between %.0f %% and %.0f "
                "%% of the peak, %zu records)\n",
                units::to_GPa(s.elastic.E), 100 * test.state().params.fit.low,
                100 * test.state().params.fit.high, s.elastic.points);
    std::printf("nu  = %.4f       (-d lateral strain / d axial strain, same records)\n",
                s.elastic.nu);
    std::printf("      gauge strain: E = %.4g GPa, nu = %.4f\n", units::to_GPa(s.elastic.E_gauge),
                s.elastic.nu_gauge);
  } else {
    std::printf("E, nu: too few records between %.0f %% and %.0f %% of the peak\n",
                100 * test.state().params.fit.low, 100 * test.state().params.fit.high);
  }
  std::printf("%s = %.4g MPa at axial strain %.5f (stopped: %s)\n", stress_name.c_str(),
              units::to_MPa(s.peak.stress), s.peak.strain, lab::to_string(s.stopped));
  std::printf("broken bonds: %llu tension, %llu shear, %llu rolling, %llu compression of %llu\n",
              static_cast<unsigned long long>(s.broken_tension),
              static_cast<unsigned long long>(s.broken_shear),
              static_cast<unsigned long long>(s.broken_rolling),
              static_cast<unsigned long long>(s.broken_compression),
              static_cast<unsigned long long>(s.bonds_at_start));
  const lab::quasi_static_report q = quasi_static_of(test);
  std::printf("quasi-static: end-force imbalance %.2f %% (mean %.2f %%, at peak %.2f %%), inertial "
              "number %.2e, peak after %.0f wave transits (c = %.0f m/s over %.1f mm): %s%s%s\n",
              100 * q.max_force_imbalance, 100 * q.mean_force_imbalance,
              100 * q.force_imbalance_at_peak, q.inertial_number, q.transits_to_peak, q.wave_speed,
              1e3 * test.setup().length, q.quasi_static ? "ok" : "NOT quasi-static (",
              q.failed.c_str(), q.quasi_static ? "" : ")");
  if (!q.quasi_static) {
    const double suggested =
        lab::quasi_static_rate_from(q, test.setup(),
                                    lab::quasi_static_criteria_for(Test::test_name));
    if (suggested > 0)
      std::printf("  rerun with --strain-rate %.3g or lower (estimated from these indicators, "
                  "docs/lab-tests.md)\n",
                  suggested);
  }
  if (q.transits_to_peak > 0) {
    std::printf("wave crossing: a stress wave crosses the sample in %.2e of strain, %.1f %% of the "
                "strain at peak\n",
                q.transit_strain, 100 / q.transits_to_peak);
  }
  std::printf("time: sample %.1f s, set-up %.1f s (%llu steps to rest), loading %.1f s (%llu "
              "steps)\n",
              prep_s, setup_s, static_cast<unsigned long long>(test.setup().rest_steps), test_s,
              static_cast<unsigned long long>(test.setup().loading_steps));
  std::printf("outputs in %s: curve.csv summary.json bond_breaks.csv failure.svg sample.svg "
              "bond_network.svg "
              "failed_bonds.svg vtk/*.pvd config.toml\n",
              o.out.c_str());
  std::printf("plot: %s tools/plot_stress_strain.py %s\n", program::plot_python().c_str(),
              o.out.c_str());
}

/// Writes what an interrupted test has recorded into o.out: curve.csv, bond_breaks.csv and
/// summary.json with "complete": false and \p why as "incomplete_reason".
template <class Sim, class Test>
void write_partial_outputs(const Sim& sim, const Test& test, const options& o,
                           const std::string& why, double prep_s, double setup_s, double test_s) {
  const lab::test_summary s = test.summary();
  nlohmann::json j = summary_json(sim, test, o, s, prep_s, setup_s, test_s);
  j["incomplete_reason"] = why;
  j["checkpoint"] = checkpoint_path(o).string();
  write_results(sim, test, s, fs::path(o.out), j);
}

/// Runs the set-up \p test to its end (run_test()) and writes its outputs (write_outputs()):
/// VTK snapshots with \p vo (OUT/vtk, continued after a resume), checkpoints, the files and
/// the printed results, with \p stress_name for the strength. \p t0 is when the program
/// began, \p prep_s the part of the time since then that the sample took (s).
template <class Sim, class Test>
void run_and_report(Sim& sim, Test& test, const options& o, io::vtk_series_options vo,
                    const std::string& stress_name, std::chrono::steady_clock::time_point t0,
                    double prep_s) {
  vo.resume = !o.resume.empty();
  io::vtk_series vtk(fs::path(o.out) / "vtk", vo);
  if (vo.resume) vtk.drop_after(sim.time());
  const double setup_s = seconds_since(t0) - prep_s;
  const auto t1 = std::chrono::steady_clock::now();
  // Normally installed by program::run_main; idempotent.
  program::install_interrupt_handlers();
  bool finished = false;
  {
    result_stream<Sim, Test> stream(sim, test, fs::path(o.out));
    finished = run_test(sim, test, o, o.snapshots > 0 ? &vtk : nullptr,
                        test.state().params.stop.max_strain, &stream);
  }
  const double test_s = seconds_since(t1);
  if (!finished) {
    const std::string why = "interrupted by " + program::signal_name(program::interrupt_signal()) +
                            " at step " + std::to_string(sim.step_count());
    write_partial_outputs(sim, test, o, why, prep_s, setup_s, test_s);
    const std::string ckpt = checkpoint_path(o).string();
    throw program::interrupted(why + ": the test is saved in " + ckpt +
                               " and the results so far in " + o.out +
                               " (summary.json: \"complete\": false); continue it with --resume " +
                               ckpt + " and the same options");
  }
  write_outputs(sim, test, o, stress_name, prep_s, setup_s, test_s);
}

/// Checks the files of a lab program before its first DEM step (program_checks.hpp): the
/// inputs (--load-sample and the JSON file saved beside it, --resume) can be read, the outputs
/// (--save-sample, --checkpoint-file) can be written, and --out is a writable folder that holds
/// no results of an earlier run (the files of write_outputs(), vtk/, test.ckpt, config.toml and
/// \p extra) unless --overwrite or --resume. A new run then writes OUT/config.toml
/// (program::write_config()). The law is built first, so that a run it refuses removes nothing.
/// \throws program::usage_error naming the option; the law's error for impossible parameters.
inline void check_files(const options& o, std::initializer_list<std::string_view> extra = {}) {
  if (!o.load_sample.empty()) {
    program::check_input_file("--load-sample", o.load_sample);
    if (fs::exists(o.load_sample + ".json"))
      program::check_json_file("--load-sample", o.load_sample + ".json");
  }
  if (!o.resume.empty()) program::check_input_file("--resume", o.resume);
  if (!o.save_sample.empty()) program::check_output_file("--save-sample", o.save_sample);
  if (!o.checkpoint_file.empty())
    program::check_output_file("--checkpoint-file", o.checkpoint_file);
  // The law refuses impossible parameters (Rt >= Rc, ...) when it is built: build it once here,
  // so that --overwrite removes nothing of an earlier run for a run that is then refused.
  with_law(o, [&]<class Law>() {
    [[maybe_unused]] const typename scene<Law>::law_type law(law_of(o));
    return 0;
  });
  program::prepare_output_folder("--out", o.out, o.overwrite, !o.resume.empty(),
                                 {"curve.csv", "summary.json", "bond_breaks.csv", "failure.svg",
                                  "sample.svg", "bond_network.svg", "failed_bonds.svg", "vtk",
                                  "test.ckpt", "test.ckpt.lab", program::config_file_name});
  for (const std::string_view e : extra)
    program::prepare_output_folder("--out", o.out, o.overwrite, !o.resume.empty(), {e});
  // A resumed run keeps the configuration of the run it continues.
  if (o.resume.empty() && o.app != nullptr) program::write_config(*o.app, o.out);
}

}  // namespace lab_example

#endif
