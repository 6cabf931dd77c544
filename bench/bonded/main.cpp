// bonded: throughput of the bonded scene (docs/performance.md, "The bonded scene"): the
// paper's Jiang-bonded basalt sample (lab::paper_sample, lab::prepare_rock_sample: multilayer
// under-compaction, consolidation under 529 kPa, bonding; micro-parameters of the basalt at
// t = 0, lab::paper_basalt_micro) in uniaxial compression (lab::uniaxial_compression with its
// defaults: strain rate 5 /s, local damping 0.7). The sample is prepared once and kept as a
// checkpoint (--sample FILE: loaded when it exists, else prepared and saved); every timed run
// loads it, seats it (the test's constructor) and then times --steps steps of the loading
// (test.advance), the pre-peak elastic branch for the default step count. Start-up (loading,
// seating) is reported separately. The program ends its output with the line
//
//     particle_steps_per_second=<number> contacts_per_particle=<number> bonds_per_particle=<number>
//
// (medians over --repeat runs; contacts per particle = touching pairs, bonded or not, plus
// touching platen contacts, over particles, averaged over the timed steps). Each run line
// also gives a checksum of the final state: a change to the engine that should not change
// the results must leave it as it is.
//
//     bonded --particles 2000 --sample sample_2k.ckpt --steps 2000 --repeat 5
#include <lithodem/contact/jiang_bond.hpp>
#include <lithodem/core/simulation.hpp>
#include <lithodem/detect/cell_grid.hpp>
#include <lithodem/integrate/damping.hpp>
#include <lithodem/integrate/velocity_verlet.hpp>
#include <lithodem/io/checkpoint.hpp>
#include <lithodem/lab/jiang_parameters.hpp>
#include <lithodem/lab/rock_sample.hpp>
#include <lithodem/lab/uniaxial_compression.hpp>
#include "program.hpp"
#include "program_checks.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

namespace {

using namespace lithodem;
using scene = simulation<dim2, detect::cell_grid, contact::jiang_bond<>, integrate::velocity_verlet,
                         damping::local>;
using clock_type = std::chrono::steady_clock;

double seconds_since(clock_type::time_point t0) {
  return std::chrono::duration<double>(clock_type::now() - t0).count();
}

// FNV-1a over the positions, rotations, velocities and spins: equal checksums mean
// bit-identical runs (used to check that a change to the engine leaves the results alone).
std::uint64_t state_checksum(const scene& sim) {
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&](const void* data, std::size_t bytes) {
    const auto* c = static_cast<const unsigned char*>(data);
    for (std::size_t k = 0; k < bytes; ++k) h = (h ^ c[k]) * 1099511628211ull;
  };
  const auto& p = sim.particles();
  mix(p.positions().data(), p.size() * sizeof(dim2::vec));
  mix(p.rotations().data(), p.size() * sizeof(double));
  mix(p.velocities().data(), p.size() * sizeof(dim2::vec));
  mix(p.omegas().data(), p.size() * sizeof(double));
  return h;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

}  // namespace

int main(int argc, char** argv) {
  std::size_t particles = 2000;
  std::uint64_t seed = 1, steps = 2000;
  int repeat = 3, threads = 1;
  double alpha = 0.7;
  bool scalar_loop = false;
  std::string sample_file;
  CLI::App app{"bonded: particle-steps per second of the paper's Jiang-bonded sample in uniaxial "
               "compression"};
  app.add_option("--particles", particles, "discs of the sample (the paper: 10000)")
      ->check(program::count_in(2, 10000000))
      ->capture_default_str();
  app.add_option("--seed", seed, "seed of the sample generation")
      ->check(program::count_in(0, std::numeric_limits<long long>::max()))
      ->capture_default_str();
  app.add_option("--sample", sample_file,
                 "checkpoint of the prepared sample: loaded if it exists, else written (required)");
  app.add_option("--steps", steps, "timed loading steps")
      ->check(program::count_in(1, std::numeric_limits<long long>::max()))
      ->capture_default_str();
  app.add_option("--repeat", repeat, "timed runs (median reported)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--threads", threads, "force-loop threads")
      ->check(program::thread_count())
      ->capture_default_str();
  app.add_flag("--scalar-loop", scalar_loop,
               "the scalar bond and contact loops instead of the two-pair SSE2 kernels (the same "
               "bits; a "
               "baseline for the kernels in the same build)");
  app.add_option("--damping", alpha, "local damping alpha of the test")
      ->check(CLI::Range(0.0, 0.99))
      ->capture_default_str();
  program::add_version(app, "bonded");

  return program::run_main("bonded", app, argc, argv, [&]() -> int {
    // The timed runs load the sample from --sample: without it a preparation would be wasted.
    if (sample_file.empty())
      throw program::usage_error("--sample FILE is required: the prepared sample is written there "
                                 "if FILE does not exist, and the timed runs load it");
    if (std::filesystem::exists(sample_file)) program::check_input_file("--sample", sample_file);
    else program::check_output_file("--sample", sample_file);
    const auto law = lab::jiang_bond_params_from(lab::paper_basalt_micro(0.0));
    const auto micro = lab::paper_basalt_micro(0.0);
    if (sample_file.empty() || !std::filesystem::exists(sample_file)) {
      const auto t0 = clock_type::now();
      scene sim(law, damping::local{0.7});
      lab::rock_sample_params rp;
      rp.generation = lab::paper_sample(particles, seed);
      rp.generation.density = micro.density;
      const auto c = lab::prepare_rock_sample(sim, rp);
      std::printf("prepared: %zu particles, %zu bonds in %.1f s\n", sim.particles().size(), c.bonds,
                  seconds_since(t0));
      io::save_checkpoint(sim, sample_file);
    }

    std::vector<double> wall_rates, cpu_rates, cpp, bpp;
    std::size_t n = 0;
    for (int k = 0; k < repeat; ++k) {
      const auto t_start = clock_type::now();
      scene sim(law, damping::local{alpha});
      io::load_checkpoint(sim, sample_file);
      sim.set_threads(threads);
      sim.set_vectorised(!scalar_loop);
      lab::uniaxial_compression<scene> test(sim, lab::sample_walls(sim), lab::compression_params{});
      const double startup = seconds_since(t_start);
      n = sim.particles().size();
      // Contacts: sampled every 10 steps (an O(1) read each).
      double touching = 0;
      std::uint64_t samples = 0, done = 0;
      const auto t0 = clock_type::now();
      const std::clock_t c0 = std::clock();
      while (done < steps && !test.finished()) {
        const std::uint64_t chunk = std::min<std::uint64_t>(10, steps - done);
        const std::uint64_t s0 = sim.step_count();
        test.advance(chunk);
        done += sim.step_count() - s0;
        std::size_t wc = 0;
        for (const auto& w : sim.walls()) wc += w.contacts;
        touching += static_cast<double>(sim.touching_contacts() + wc);
        ++samples;
      }
      const double cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
      const double wall = seconds_since(t0);
      const double nn = static_cast<double>(n);
      wall_rates.push_back(nn * static_cast<double>(done) / wall);
      cpu_rates.push_back(nn * static_cast<double>(done) / cpu);
      cpp.push_back(touching / static_cast<double>(samples) / nn);
      bpp.push_back(static_cast<double>(sim.bond_count()) / nn);
      std::printf("run %d: start-up (load, seat: %llu rest steps) %.2f s; %llu loading steps in "
                  "%.3f s = %.4g particle-steps/s "
                  "(%.4g per CPU second), axial strain %.3g, dt %.3g s, contacts/particle %.4f, "
                  "bonds/particle %.4f, "
                  "%zu bonds broken, state checksum %016llx%s\n",
                  k + 1, static_cast<unsigned long long>(test.setup().rest_steps), startup,
                  static_cast<unsigned long long>(done), wall, wall_rates.back(), cpu_rates.back(),
                  test.axial_strain(), static_cast<double>(sim.time_step()), cpp.back(), bpp.back(),
                  test.bonds_at_start() - sim.bond_count(),
                  static_cast<unsigned long long>(state_checksum(sim)),
                  test.finished() ? " (test finished early)" : "");
      std::fflush(stdout);  // each run's line as it finishes, also into a file
    }
    std::printf("%zu particles, %d run(s), median: %.4g particle-steps/s wall clock, %.4g per CPU "
                "second\n",
                n, repeat, median(wall_rates), median(cpu_rates));
    std::printf("particle_steps_per_second=%.6g contacts_per_particle=%.4f "
                "bonds_per_particle=%.4f\n",
                median(wall_rates), median(cpp), median(bpp));
    return 0;
  });
}
