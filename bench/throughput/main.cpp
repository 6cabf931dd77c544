// throughput: lithodem's throughput benchmark (docs/performance.md).
//
// A dense 2D box of polydisperse discs (diameters uniform in 0.5-2 mm, 2700 kg/m^3; linear
// normal spring, tangential spring ks = kn/2 and Coulomb friction 0.5, no damping) rests under
// gravity on a floor between two side walls 0.12 m apart. The program times a fixed number of
// steps of that dense phase (a steady_clock around the step loop only; start-up is reported
// separately) and ends its output with the line
//
//     particle_steps_per_second=<number> contacts_per_particle=<number>
//
// contacts_per_particle is the number of touching contacts (particle-particle pairs plus
// particle-wall contacts) divided by the number of particles, averaged over the timed steps:
// the force evaluations each particle costs per step. The coordination number (each pair
// counted for both of its particles) is printed on the line before.
//
// Without --packing the program generates the box: random discs in loose layers that settle
// under gravity with local damping until dense; --write-packing FILE saves the settled packing
// (io/packing_file.hpp format) so that later runs, and other codes, start from the same state.
//
//     throughput --write-packing dense_10k.txt --steps 0          generate and save only
//     throughput --packing dense_10k.txt --steps 2000 --repeat 5  time 5 runs, report the median
//     throughput --packing dense_10k.txt --steps 2000 --threads 2
#include <lithodem/boundary/wall.hpp>
#include <lithodem/contact/linear.hpp>
#include <lithodem/core/simulation.hpp>
#include <lithodem/detect/cell_grid.hpp>
#include <lithodem/integrate/damping.hpp>
#include <lithodem/integrate/velocity_verlet.hpp>
#include <lithodem/io/number_format.hpp>
#include <lithodem/io/packing_file.hpp>
#include <lithodem/io/progress.hpp>
#include <lithodem/sample/random.hpp>
#include <lithodem/version.hpp>
#include "program.hpp"
#include "program_checks.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <limits>
#include <numbers>
#include <numeric>
#include <random>
#include <string>
#include <system_error>
#include <vector>

namespace {

using namespace lithodem;
using scene = simulation<dim2, detect::cell_grid, contact::linear, integrate::velocity_verlet,
                         damping::local>;
using vec = dim2::vec;
using wall = boundary::wall<dim2>;
using clock_type = std::chrono::steady_clock;

struct settings {
  std::string packing;        // read this packing instead of generating one
  std::string write_packing;  // save the packing the dense phase starts from
  std::uint64_t steps = 2000;
  std::uint64_t warmup = 100;
  int repeat = 1;
  int threads = 1;
  io::packing_mass mass = io::packing_mass::disc;
  double kn = 1.0e6;
  double ks_ratio = 0.5;
  double friction = 0.5;
  double dt_factor = 0.2;
  double skin = 0;  // 0: the engine's default (0.3 x smallest radius)
  std::uint64_t seed = 1;
  std::size_t particles = 10000;
  double width = 0.12;
  double d_min_mm = 0.5;
  double d_max_mm = 2.0;
  double density = 2700;
  double gravity = 9.81;
  double fall_damping = 0.1;
  double settle_damping = 0.7;
  double settle_ke_ratio = 1e-6;
  std::uint64_t trace_every = 0;  // 0: no trace lines
  bool quiet = false;
  bool scalar_loop = false;  // --scalar-loop: the scalar contact loop instead of the SSE2 kernel
};

double seconds_since(clock_type::time_point t0) {
  return std::chrono::duration<double>(clock_type::now() - t0).count();
}

contact::linear_params law_params(const settings& cfg) {
  contact::linear_params p;
  p.kn = cfg.kn;
  p.ks = cfg.ks_ratio * cfg.kn;
  p.friction = cfg.friction;
  p.normal_damping = 0;
  p.tangential_damping = 0;
  return p;
}

// The box: a floor at y = 0 and side walls at x = 0 and x = width; open at the top (the
// detection domain follows the particles).
void add_box(scene& sim, double width) {
  sim.add_wall(wall::plane(vec(0, 0), vec(0, 1)));
  sim.add_wall(wall::plane(vec(0, 0), vec(1, 0)));
  sim.add_wall(wall::plane(vec(width, 0), vec(-1, 0)));
}

double min_mass(const scene& sim) {
  const auto& m = sim.particles().masses();
  return *std::min_element(m.begin(), m.end());
}

double kinetic_energy(const scene& sim) {
  const auto& p = sim.particles();
  double e = 0;
  for (std::size_t s = 0; s < p.size(); ++s)
    e += 0.5 * p.velocities()[s].squaredNorm() / p.inverse_inertial_masses()[s] +
         0.5 * p.omegas()[s] * p.omegas()[s] / p.inverse_inertial_inertias()[s];
  return e;
}

// Largest overlap of a touching particle pair over the smaller radius.
double max_overlap_ratio(const scene& sim) {
  double worst = 0;
  const auto& cs = sim.contacts();
  for (std::size_t c = 0; c < cs.size(); ++c) {
    const auto g = sim.geometry(cs.slots_i()[c], cs.slots_j()[c]);
    if (g.overlap > 0) worst = std::max(worst, g.overlap / g.radius_min);
  }
  return worst;
}

// Solid fraction of the band of the bed between 20 % and 80 % of its height: area of the discs
// whose centres lie in the band over the band's area (the discs cut by the band's edges balance
// out on average). The bed height is the 99th percentile of the disc tops.
double solid_fraction(const std::vector<io::packing_record>& recs, double width) {
  std::vector<double> tops;
  tops.reserve(recs.size());
  for (const auto& r : recs) tops.push_back(r.y + r.radius);
  const auto k = static_cast<std::ptrdiff_t>(0.99 * static_cast<double>(tops.size() - 1));
  std::nth_element(tops.begin(), tops.begin() + k, tops.end());
  const double h = tops[static_cast<std::size_t>(k)];
  const double y0 = 0.2 * h, y1 = 0.8 * h;
  double area = 0;
  for (const auto& r : recs)
    if (r.y >= y0 && r.y < y1) area += std::numbers::pi * r.radius * r.radius;
  return area / (width * (y1 - y0));
}

// Random discs in loose layers (rows filled from the left, each disc at a random height in a
// band 2 r_max high), settled under gravity: light local damping while they fall, strong local
// damping while the bed relaxes, until the kinetic energy stays below settle_ke_ratio x its
// peak. Returns the settled packing (positions, radii, residual velocities).
std::vector<io::packing_record> generate(const settings& cfg) {
  const auto t_start = clock_type::now();
  const double r_min = 0.5e-3 * cfg.d_min_mm, r_max = 0.5e-3 * cfg.d_max_mm;
  if (!(r_min > 0 && r_min <= r_max))
    throw invalid_parameter("--dmin (mm)", cfg.d_min_mm, "(0, --dmax]");
  if (!(cfg.width > 8 * r_max))
    throw invalid_parameter("--width (m)", cfg.width, "> 4 x the largest diameter");
  std::mt19937_64 rng(cfg.seed);
  // sample::uniform_01, not a std distribution: the same packing from a seed with every
  // standard library.
  const double band = 2.02 * r_max;
  const double gap = 0.02 * r_min;
  std::vector<io::packing_record> recs(cfg.particles);
  double cursor = 0, base = 0;
  for (std::size_t k = 0; k < cfg.particles; ++k) {
    const double r = r_min + (r_max - r_min) * sample::uniform_01(rng);
    if (cursor + 2 * gap + 2 * r > cfg.width) {
      cursor = 0;
      base += band;
    }
    auto& rec = recs[k];
    rec.id = k;
    rec.radius = r;
    rec.x = cursor + gap + r;
    rec.y = base + r + (band - 2 * r) * sample::uniform_01(rng);
    cursor = rec.x + r;
  }
  const double top = base + band;

  scene sim(law_params(cfg), damping::local{cfg.fall_damping});
  io::add_packing(sim, recs, cfg.density, cfg.mass);
  add_box(sim, cfg.width);
  sim.set_gravity(vec(0, -cfg.gravity));
  sim.set_threads(cfg.threads);
  // Twice the step of the dense phase while the contacts are few, but never above half the
  // critical-step estimate as the bed stiffens (re-estimated at every sample).
  double dt = std::min(2 * cfg.dt_factor * std::sqrt(min_mass(sim) / cfg.kn),
                       0.5 * sim.critical_time_step());
  sim.set_time_step(dt);
  const double fall_time = std::sqrt(2 * top / (cfg.gravity * (1 - cfg.fall_damping)));
  const auto step_limit = static_cast<std::uint64_t>(std::ceil(8 * fall_time / dt));
  const std::uint64_t sample_every = 250;
  if (!cfg.quiet)
    std::printf("generate: %zu discs in %.1f mm loose layers, falling %.3f s (dt %.3g s), then "
                "relaxing "
                "with local damping %.2f\n",
                cfg.particles, 1e3 * top, fall_time, dt, cfg.settle_damping);
  io::progress_meter progress(std::cerr, step_limit, {.interval_s = 2.0, .label = "settle"});
  double ke_peak = 0;
  int quiet_samples = 0;
  bool relaxing = false, settled = false;
  while (sim.step_count() < step_limit && !settled) {
    sim.run(sample_every);
    if (!relaxing && sim.time() > fall_time) {
      sim.set_damping(damping::local{cfg.settle_damping});
      relaxing = true;
    }
    const double ke = kinetic_energy(sim);
    ke_peak = std::max(ke_peak, ke);
    quiet_samples = relaxing && ke < cfg.settle_ke_ratio * ke_peak ? quiet_samples + 1 : 0;
    settled = quiet_samples >= 3;
    const double safe = 0.5 * sim.critical_time_step();
    if (safe < dt) {
      dt = safe;
      sim.set_time_step(dt);
    }
    if (!cfg.quiet) progress.update(sim.step_count(), sim.time());
  }
  if (!cfg.quiet) progress.finish(sim.step_count(), sim.time());
  if (!settled)
    std::fprintf(stderr,
                 "throughput: warning: the kinetic energy is still %.3g x its peak after %llu "
                 "settling steps\n",
                 kinetic_energy(sim) / ke_peak, static_cast<unsigned long long>(sim.step_count()));
  auto out = io::packing_of(sim);
  std::printf("generate: %s after %llu steps (%.3f s simulated, %.1f s wall clock); kinetic energy "
              "%.2e x peak; "
              "largest overlap %.3f %% of the smaller radius; solid fraction %.4f (middle 60 %% of "
              "the bed)\n",
              settled ? "settled" : "step limit reached",
              static_cast<unsigned long long>(sim.step_count()), sim.time(), seconds_since(t_start),
              kinetic_energy(sim) / ke_peak, 100 * max_overlap_ratio(sim),
              solid_fraction(out, cfg.width));
  return out;
}

// Touching contacts counted from the positions alone, with a sweep along x (independent of the
// engine's detection and contact store), using the engine's criteria: a pair touches when
// |x_j - x_i|^2 < (r_i + r_j)^2, a wall when r - (x - p).n > 0.
struct contact_count {
  std::size_t pairs = 0;
  std::size_t wall = 0;
};
contact_count count_contacts(const scene& sim) {
  const auto& p = sim.particles();
  const auto& x = p.positions();
  const auto& r = p.radii();
  const std::size_t n = p.size();
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(),
            [&](std::uint32_t a, std::uint32_t b) { return x[a][0] < x[b][0]; });
  const double r_max = p.max_radius();
  contact_count c;
  for (std::size_t u = 0; u < n; ++u) {
    const std::uint32_t a = order[u];
    for (std::size_t v = u + 1; v < n; ++v) {
      const std::uint32_t b = order[v];
      if (x[b][0] - x[a][0] > r[a] + r_max) break;
      const double rs = r[a] + r[b];
      if ((x[b] - x[a]).squaredNorm() < rs * rs) ++c.pairs;
    }
  }
  for (const auto& w : sim.walls())
    for (std::size_t s = 0; s < n; ++s)
      if (r[s] - (x[s] - w.point).dot(w.normal) > 0) ++c.wall;
  return c;
}

// FNV-1a over the bytes of the final state (positions, rotations, velocities, angular
// velocities, and key and tangential spring of every touching contact): equal checksums mean
// bit-identical runs. Candidates that do not touch hold no history, so the checksum does not
// depend on the skin.
std::uint64_t state_checksum(const scene& sim) {
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&](const void* data, std::size_t bytes) {
    const auto* c = static_cast<const unsigned char*>(data);
    for (std::size_t k = 0; k < bytes; ++k) h = (h ^ c[k]) * 1099511628211ull;
  };
  const auto& p = sim.particles();
  mix(p.positions().data(), p.size() * sizeof(vec));
  mix(p.rotations().data(), p.size() * sizeof(double));
  mix(p.velocities().data(), p.size() * sizeof(vec));
  mix(p.omegas().data(), p.size() * sizeof(double));
  const auto& cs = sim.contacts();
  for (std::size_t c = 0; c < cs.size(); ++c) {
    if (!(sim.geometry(cs.slots_i()[c], cs.slots_j()[c]).overlap > 0)) continue;
    mix(&cs.keys()[c], sizeof(pair_key));
    mix(&cs.states()[c].shear, sizeof(double));
  }
  const auto& ws = sim.wall_contacts();
  for (std::size_t c = 0; c < ws.size(); ++c) {
    const auto& w = sim.walls()[ws.keys()[c].lo];
    const auto s = ws.slots_i()[c];
    if (!(p.radii()[s] - (p.positions()[s] - w.point).dot(w.normal) > 0)) continue;
    mix(&ws.keys()[c], sizeof(pair_key));
    mix(&ws.states()[c].shear, sizeof(double));
  }
  return h;
}

struct timed_run {
  double seconds = 0;
  double cpu_seconds = 0;
  double contacts_per_particle = 0;
  double pairs_per_particle = 0;
  double wall_per_particle = 0;
  double setup_seconds = 0;
  double warmup_seconds = 0;
  std::uint64_t rebuilds = 0;
  double ke_start = 0, ke_end = 0;
  double dt = 0, critical = 0;
  double mechanical_ratio = 0;
  std::size_t candidates = 0, wall_candidates = 0;
  contact_count engine_last, counted_last;
  double max_overlap = 0;
  std::uint64_t checksum = 0;
};

timed_run run_dense(const settings& cfg, const std::vector<io::packing_record>& recs,
                    bool trace_run) {
  timed_run out;
  const auto t_setup = clock_type::now();
  scene sim(law_params(cfg), damping::local{0.0});
  io::add_packing(sim, recs, cfg.density, cfg.mass);
  add_box(sim, cfg.width);
  sim.set_gravity(vec(0, -cfg.gravity));
  sim.set_threads(cfg.threads);
  sim.set_vectorised(!cfg.scalar_loop);
  if (cfg.skin > 0) sim.set_skin(cfg.skin);
  out.dt = cfg.dt_factor * std::sqrt(min_mass(sim) / cfg.kn);
  out.critical = sim.critical_time_step();  // also the first detection rebuild
  sim.set_time_step(out.dt);                // throws if above the critical-step estimate
  // PFC's mechanical ratio (mean resultant / mean contact force) of the packing as read. A
  // packing file holds no tangential spring history, so a frictional packing read from one
  // starts with unbalanced forces (0.39 for the generated one) and readjusts in the timed
  // phase, as it would in any code that reads the file. The call also makes the initial force
  // evaluation that the first step would make.
  out.mechanical_ratio = sim.mechanical_ratio();
  out.setup_seconds = seconds_since(t_setup);

  const auto t_warm = clock_type::now();
  sim.run(cfg.warmup);  // the first step evaluates the initial forces
  out.warmup_seconds = seconds_since(t_warm);
  out.ke_start = kinetic_energy(sim);
  const std::uint64_t rebuilds0 = sim.rebuild_count();

  std::uint64_t pair_sum = 0, wall_sum = 0;
  // With --trace-every K (first run only) every K-th step prints its kinetic energy and
  // contacts per particle: an O(N) sum every K steps, for comparing trajectories with another
  // code (bench/peers), not for timing.
  const std::uint64_t trace = trace_run ? cfg.trace_every : 0;
  const double n_particles = static_cast<double>(sim.particles().size());
  auto tally = [&](const scene& s) {
    pair_sum += s.touching_contacts();
    std::size_t wc = 0;
    for (const auto& w : s.walls()) wc += w.contacts;
    wall_sum += wc;
    if (trace > 0 && s.step_count() % trace == 0)
      std::printf("trace step=%llu kinetic_energy=%.6e contacts_per_particle=%.4f\n",
                  static_cast<unsigned long long>(s.step_count()), kinetic_energy(s),
                  static_cast<double>(s.touching_contacts() + wc) / n_particles);
  };
  if (trace > 0) {
    std::size_t wc = 0;
    for (const auto& w : sim.walls()) wc += w.contacts;
    std::printf("trace step=%llu kinetic_energy=%.6e contacts_per_particle=%.4f\n",
                static_cast<unsigned long long>(sim.step_count()), kinetic_energy(sim),
                static_cast<double>(sim.touching_contacts() + wc) / n_particles);
  }
  const auto t0 = clock_type::now();
  const std::clock_t c0 = std::clock();
  sim.run(cfg.steps, tally);
  out.seconds = seconds_since(t0);
  out.cpu_seconds = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;

  out.rebuilds = sim.rebuild_count() - rebuilds0;
  out.ke_end = kinetic_energy(sim);
  const double ns = static_cast<double>(cfg.steps) * static_cast<double>(sim.particles().size());
  out.pairs_per_particle = static_cast<double>(pair_sum) / ns;
  out.wall_per_particle = static_cast<double>(wall_sum) / ns;
  out.contacts_per_particle = out.pairs_per_particle + out.wall_per_particle;
  out.candidates = sim.contacts().size();
  out.wall_candidates = sim.wall_contacts().size();
  out.engine_last.pairs = sim.touching_contacts();
  for (const auto& w : sim.walls()) out.engine_last.wall += w.contacts;
  out.counted_last = count_contacts(sim);
  out.max_overlap = max_overlap_ratio(sim);
  out.checksum = state_checksum(sim);
  return out;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

int main(int argc, char** argv) {
  settings cfg;
  CLI::App app{
      "throughput: particle-steps per second of a dense 2D box of polydisperse discs (lithodem " +
      std::string(lithodem::version_string) + ")"};
  app.add_option("--packing", cfg.packing,
                 "read the packing from this file (id x y r [vx vy omega]) instead of generating "
                 "it")
      ->check(CLI::ExistingFile);
  app.add_option("--write-packing", cfg.write_packing,
                 "write the packing the dense phase starts from to this file");
  app.add_option("--steps", cfg.steps,
                 "timed steps of the dense phase (0: only generate / write the packing)")
      ->check(program::count_in(0, std::numeric_limits<long long>::max()))
      ->capture_default_str();
  app.add_option("--warmup", cfg.warmup,
                 "untimed steps before the timed ones (the first one evaluates the initial forces)")
      ->check(program::count_in(0, std::numeric_limits<long long>::max()))
      ->capture_default_str();
  app.add_option("--repeat", cfg.repeat,
                 "timed runs, each from the same packing; the final line reports the median")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  app.add_option("--threads", cfg.threads, "threads of the force loop (OpenMP)")
      ->check(program::thread_count())
      ->capture_default_str();
  std::string convention = "disc";
  app.add_option("--mass-convention", convention,
                 "disc: m = rho pi r^2 (1 m thick); sphere: m = 4/3 pi r^3 rho, I = 2/5 m r^2 "
                 "(LAMMPS 2D)")
      ->check(CLI::IsMember({"disc", "sphere"}))
      ->capture_default_str();
  app.add_option("--kn", cfg.kn, "normal stiffness (N/m); ks = kn/2")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--dt-factor", cfg.dt_factor, "time step = factor x sqrt(m_min / kn)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--skin", cfg.skin,
                 "Verlet skin (m); 0: the engine's default, 0.3 x smallest radius")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--seed", cfg.seed, "random seed of the generated packing")
      ->check(program::count_in(0, std::numeric_limits<long long>::max()))
      ->capture_default_str();
  app.add_option("--particles", cfg.particles, "discs of the generated packing")
      ->check(CLI::Range(std::size_t{2}, std::size_t{10000000}))
      ->capture_default_str();
  app.add_option("--dmin", cfg.d_min_mm, "smallest diameter of the generated packing (mm)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--dmax", cfg.d_max_mm, "largest diameter of the generated packing (mm)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--width", cfg.width,
                 "box width (m): walls at x = 0 and x = width, floor at y = 0")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--density", cfg.density, "density (kg/m^3)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--settle-ke-ratio", cfg.settle_ke_ratio,
                 "generation: settled when kinetic energy / its peak stays below this")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--trace-every", cfg.trace_every,
                 "print the kinetic energy and contacts per particle every K steps of the first "
                 "timed run (0: never)")
      ->check(program::count_in(0, std::numeric_limits<long long>::max()))
      ->capture_default_str();
  app.add_flag("--quiet", cfg.quiet, "no progress lines while generating");
  app.add_flag("--scalar-loop", cfg.scalar_loop,
               "timed phase: the scalar contact loop instead of the two-pair SSE2 kernel (the same "
               "bits; a baseline "
               "for the kernel in the same build)");
  program::add_version(app, "throughput");

  return program::run_main("throughput", app, argc, argv, [&]() -> int {
    cfg.mass = convention == "sphere" ? io::packing_mass::lammps_sphere : io::packing_mass::disc;
    if (!cfg.packing.empty()) program::check_input_file("--packing", cfg.packing);
    if (!cfg.write_packing.empty())
      program::check_output_file("--write-packing", cfg.write_packing);

    try {
      const auto t_prep = clock_type::now();
      std::vector<io::packing_record> recs;
      if (!cfg.packing.empty()) {
        recs = io::read_packing(cfg.packing);
        if (recs.size() < 2) throw io_error(cfg.packing + " holds fewer than 2 discs");
        std::printf("packing: %zu discs read from %s in %.3f s\n", recs.size(), cfg.packing.c_str(),
                    seconds_since(t_prep));
      } else {
        recs = generate(cfg);
      }
      for (const auto& r : recs) {
        if (!(r.x > 0 && r.x < cfg.width && r.y > 0))
          throw io_error("disc " + std::to_string(r.id) + " at (" + io::format_number(r.x) + ", " +
                         io::format_number(r.y) + ") lies outside the box [0, " +
                         io::format_number(cfg.width) +
                         "] x [0, inf) m: pass the box width with --width");
      }
      if (!cfg.write_packing.empty()) {
        // Through a temporary name, renamed: a kill during the write leaves no cut packing
        // (the reader cannot tell a cut one from a smaller packing).
        const std::string tmp = cfg.write_packing + ".tmp";
        io::write_packing(
            tmp, recs,
            {.velocities = true,
             .comment =
                 "throughput benchmark packing: box width " + io::format_number(cfg.width) +
                 " m (walls x = 0, x = width, floor y = 0), density " +
                 io::format_number(cfg.density) + " kg/m^3, mass convention " +
                 (cfg.mass == io::packing_mass::disc ? "disc" : "sphere") + ", kn " +
                 io::format_number(cfg.kn) + " N/m, ks/kn " + io::format_number(cfg.ks_ratio) +
                 ", friction " + io::format_number(cfg.friction) + ", gravity " +
                 io::format_number(cfg.gravity) + " m/s^2" +
                 (cfg.packing.empty() ? ", seed " + std::to_string(cfg.seed) : std::string())});
        std::error_code ec;
        std::filesystem::rename(tmp, cfg.write_packing, ec);
        if (ec)
          throw io_error("cannot move '" + tmp + "' to '" + cfg.write_packing +
                         "': " + ec.message());
        std::printf("packing: written to %s\n", cfg.write_packing.c_str());
      }
      const double prep_seconds = seconds_since(t_prep);
      if (cfg.steps == 0) return 0;

      double r_lo = recs[0].radius, r_hi = recs[0].radius;
      for (const auto& r : recs) {
        r_lo = std::min(r_lo, r.radius);
        r_hi = std::max(r_hi, r.radius);
      }
      std::printf("scene: %zu discs, diameters %.3f-%.3f mm, %.0f kg/m^3 (%s masses), box %.4g m "
                  "wide, gravity %.4g m/s^2, "
                  "kn %.4g N/m, ks %.4g N/m, friction %.3g, no damping, threads %d, contact loop "
                  "%s\n",
                  recs.size(), 2e3 * r_lo, 2e3 * r_hi, cfg.density,
                  cfg.mass == io::packing_mass::disc ? "disc" : "sphere", cfg.width, cfg.gravity,
                  cfg.kn, cfg.ks_ratio * cfg.kn, cfg.friction, cfg.threads,
                  cfg.scalar_loop || !scene::has_pair_kernel ? "scalar" : "SSE2 two-pair kernel");

      std::vector<double> rates, cpu_rates, cpps;
      timed_run first;
      bool identical = true;
      for (int k = 0; k < cfg.repeat; ++k) {
        const timed_run t = run_dense(cfg, recs, k == 0);
        if (k == 0) {
          first = t;
          std::printf("start-up: packing %.3f s, scene set-up, first rebuild and forces %.3f s, "
                      "%llu warm-up steps "
                      "%.3f s (dt %.4g s = %.3g sqrt(m_min/kn), %.3f x the critical-step estimate "
                      "%.4g s); "
                      "mechanical ratio of the packing %.3g\n",
                      prep_seconds, t.setup_seconds, static_cast<unsigned long long>(cfg.warmup),
                      t.warmup_seconds, t.dt, cfg.dt_factor, t.dt / t.critical, t.critical,
                      t.mechanical_ratio);
        }
        identical = identical && t.checksum == first.checksum;
        const double n = static_cast<double>(recs.size());
        const double rate = n * static_cast<double>(cfg.steps) / t.seconds;
        rates.push_back(rate);
        cpu_rates.push_back(n * static_cast<double>(cfg.steps) / t.cpu_seconds);
        cpps.push_back(t.contacts_per_particle);
        std::printf("run %d: %llu steps in %.4f s = %.4g particle-steps/s (%.1f ns per "
                    "particle-step; process CPU time "
                    "%.4f s), %llu rebuilds, kinetic energy %.3e -> %.3e J, state checksum "
                    "%016llx\n",
                    k + 1, static_cast<unsigned long long>(cfg.steps), t.seconds, rate, 1e9 / rate,
                    t.cpu_seconds, static_cast<unsigned long long>(t.rebuilds), t.ke_start,
                    t.ke_end, static_cast<unsigned long long>(t.checksum));
        std::fflush(stdout);  // each run's line as it finishes, also into a file
      }
      const timed_run& t = first;
      std::printf("contacts: per particle %.4f = %.4f particle-particle + %.4f particle-wall (mean "
                  "over the timed steps); "
                  "coordination number %.4f; candidate pairs %.4f per particle (skin); largest "
                  "overlap %.3f %% of the "
                  "smaller radius\n",
                  t.contacts_per_particle, t.pairs_per_particle, t.wall_per_particle,
                  2 * t.pairs_per_particle + t.wall_per_particle,
                  static_cast<double>(t.candidates + t.wall_candidates) /
                      static_cast<double>(recs.size()),
                  100 * t.max_overlap);
      const bool counts_agree =
          t.engine_last.pairs == t.counted_last.pairs && t.engine_last.wall == t.counted_last.wall;
      std::printf("check: final state, engine %zu pairs + %zu wall contacts, independent sweep %zu "
                  "+ %zu: %s; "
                  "repeated runs %s\n",
                  t.engine_last.pairs, t.engine_last.wall, t.counted_last.pairs,
                  t.counted_last.wall, counts_agree ? "agree" : "DISAGREE",
                  identical ? "bit-identical" : "DIFFER");
      if (cfg.repeat > 1) {
        const auto [lo, hi] = std::minmax_element(rates.begin(), rates.end());
        std::printf("median of %d runs: %.4g particle-steps/s (min %.4g, max %.4g); per second of "
                    "process CPU time "
                    "%.4g\n",
                    cfg.repeat, median(rates), *lo, *hi, median(cpu_rates));
      }
      std::printf("particle_steps_per_second=%.6g contacts_per_particle=%.4f\n", median(rates),
                  median(cpps));
      // A failed self-check is a failed run (status 1), not a usage error.
      return counts_agree && identical ? 0 : 1;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "throughput: %s\n", e.what());
      return 1;
    }
  });
}
