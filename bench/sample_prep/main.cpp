// sample_prep: how long the paper's bonded rock sample takes to prepare, where the steps go,
// and the quality of what comes out (docs/performance.md, "Sample preparation"). It runs
// lab::prepare_rock_sample (multilayer under-compaction, pressure matching, the two
// consolidation stages, bonding) with the micro-parameters of the fresh basalt, prints every
// progress line of the preparation with the wall time at which it came, and ends with one
// line of key=value pairs:
//
//     wall_s cpu_s steps top_kPa bottom_kPa lateral_kPa porosity layer_cov cell_cov
//     bonds_per_disc touching_per_disc mechanical_ratio
//
// (layer and cell CoV of the void ratio over 5 strips and 3 x 6 cells, the measure of
// docs/samples.md; bonds per disc = 2 x bonds / discs, touching pairs the same way; steps:
// those of the consolidation stages, the progress lines give the others). The options
// --gravity, --platen-step and --match-fraction set the generation and pressure matching
// (the slow path of docs/samples.md, "Preparation time": --gravity 9.81 --platen-step 0.005
// --match-fraction 1 --match-tolerance 0.1 --match-ratio 1e-3).
//
//     sample_prep --particles 10000 --seed 1 --threads 2
#include <lithodem/contact/jiang_bond.hpp>
#include <lithodem/core/simulation.hpp>
#include <lithodem/detect/cell_grid.hpp>
#include <lithodem/integrate/damping.hpp>
#include <lithodem/integrate/velocity_verlet.hpp>
#include <lithodem/io/checkpoint.hpp>
#include <lithodem/lab/jiang_parameters.hpp>
#include <lithodem/lab/rock_sample.hpp>
#include <lithodem/sample/homogeneity.hpp>
#include "program.hpp"
#include "program_checks.hpp"

#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <limits>
#include <optional>
#include <string>

namespace {

using namespace lithodem;
using scene = simulation<dim2, detect::cell_grid, contact::jiang_bond<>, integrate::velocity_verlet,
                         damping::local>;
using clock_type = std::chrono::steady_clock;

double seconds_since(clock_type::time_point t0) {
  return std::chrono::duration<double>(clock_type::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  std::size_t particles = 10000;
  std::uint64_t seed = 1;
  int threads = 1;
  std::string save;
  // Unset: the library's defaults; a value given is checked by the parameters' validate().
  std::optional<double> gravity, platen_step, match_fraction, match_tol, match_ratio;
  CLI::App app{"sample_prep: wall time, steps and quality of the paper's bonded rock sample"};
  app.add_option("--particles", particles, "discs of the sample (the paper: 10000)")
      ->check(program::count_in(50, 10000000))
      ->capture_default_str();
  app.add_option("--seed", seed, "seed of the sample generation")
      ->check(program::count_in(0, std::numeric_limits<long long>::max()))
      ->capture_default_str();
  app.add_option("--threads", threads, "threads of every stage of the preparation")
      ->check(program::thread_count())
      ->capture_default_str();
  app.add_option("--save", save, "save the prepared sample (checkpoint) to FILE");
  app.add_option("--gravity", gravity, "gravity of the deposition (m/s^2; default: the library's)");
  app.add_option("--platen-step", platen_step, "platen advance per step / smallest radius");
  app.add_option("--match-fraction", match_fraction, "pressure matching stress / stage 1 stress");
  app.add_option("--match-tolerance", match_tol, "pressure matching tolerance (relative)");
  app.add_option("--match-ratio", match_ratio, "mechanical ratio that ends the pressure matching");
  program::add_version(app, "sample_prep");

  return program::run_main("sample_prep", app, argc, argv, [&]() -> int {
    if (!save.empty()) program::check_output_file("--save", save);
    const auto micro = lab::paper_basalt_micro(0.0);
    scene sim(lab::jiang_bond_params_from(micro), damping::local{0.7});
    lab::rock_sample_params rp;
    rp.generation = lab::paper_sample(particles, seed);
    rp.generation.density = micro.density;
    rp.generation.threads = threads;
    rp.generation.gravity = gravity.value_or(rp.generation.gravity);
    rp.generation.platen_step = platen_step.value_or(rp.generation.platen_step);
    rp.consolidation.match_fraction = match_fraction.value_or(rp.consolidation.match_fraction);
    rp.consolidation.match_tolerance = match_tol.value_or(rp.consolidation.match_tolerance);
    rp.consolidation.match_mechanical_ratio =
        match_ratio.value_or(rp.consolidation.match_mechanical_ratio);
    sim.set_threads(threads);
    const auto t0 = clock_type::now();
    const std::clock_t c0 = std::clock();
    const auto c = lab::prepare_rock_sample(sim, rp, [&](const std::string& line) {
      std::printf("[%8.2f s] %s\n", seconds_since(t0), line.c_str());
      std::fflush(stdout);
    });
    const double wall = seconds_since(t0);
    const double cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    const auto h = sample::measure_homogeneity(
        sample::packing_of(sim, lab::sample_region(sim, c.walls), rp.generation.density), 5, 3, 6);
    const double n = static_cast<double>(sim.particles().size());
    std::printf("particles=%zu seed=%llu threads=%d wall_s=%.2f cpu_s=%.2f steps=%llu "
                "top_kPa=%.2f bottom_kPa=%.2f lateral_kPa=%.2f porosity=%.4f layer_cov=%.4f "
                "cell_cov=%.4f bonds_per_disc=%.4f touching_per_disc=%.4f mechanical_ratio=%.3g\n",
                sim.particles().size(), static_cast<unsigned long long>(seed), threads, wall, cpu,
                static_cast<unsigned long long>(c.steps), c.top_stress / 1e3, c.bottom_stress / 1e3,
                c.lateral_stress / 1e3, h.porosity, h.layers.cov(), h.cells.cov(),
                2.0 * static_cast<double>(c.bonds) / n,
                2.0 * static_cast<double>(sim.touching_contacts()) / n, c.mechanical_ratio);
    if (!save.empty()) io::save_checkpoint(sim, save);
    return 0;
  });
}
