// settle_packing: lithodem's main example. Polydisperse discs rain into a box of walls and
// settle under gravity (linear contacts with Coulomb friction and Jiang rolling resistance,
// local damping). The run prints a progress line, writes VTK snapshots with .pvd series and a
// CSV time series, saves the settled packing in the benchmark's packing-file format and a
// checkpoint, and prints a summary measured from the final state.
//
//     settle_packing --particles 2000 --seed 1 --out settle_out
//     paraview settle_out/particles.pvd     (Glyph: Sphere, scale array radius, factor 2)
//
// Every number of the summary is measured from the simulation, none is assumed.
//
// SIGINT or SIGTERM stops the run after the current step: the scene and the program's state
// are saved to OUT/resume.ckpt (with OUT/resume.ckpt.state), packing.txt and summary.json are
// written marked incomplete, and the program exits with status 3; `--resume OUT/resume.ckpt
// --out OUT` with the same options continues, bit-identically (docs/reliability.md).
#include "lithodem_include.hpp"  // lithodem (io/ included), or its single header
#include "program.hpp"
#include "program_checks.hpp"
#include "resume_check.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace {

using namespace lithodem;
using scene = simulation<dim2, detect::cell_grid, contact::linear_rolling,
                         integrate::velocity_verlet, damping::local>;
using vec = dim2::vec;
using wall = boundary::wall<dim2>;

struct settings {
  std::size_t particles = 2000;
  std::uint64_t seed = 1;
  std::string out = "settle_packing_out";
  std::uint64_t steps = 0;      // 0: until settled (or the automatic step limit)
  std::uint64_t vtk_every = 0;  // 0: about 30 snapshots
  std::uint64_t csv_every = 200;
  double r_min_mm = 0.5;
  double r_max_mm = 2.0;
  double density = 2700;
  double kn = 1.0e6;
  double friction = 0.5;
  double rolling = 0.3;
  double alpha = 0.3;
  double safety = 0.5;
  double settled_ke_ratio = 1e-6;
  int threads = 1;
  bool overwrite = false;
  bool quiet = false;
  std::string resume;
};

// What the run loop keeps besides the scene: saved with the checkpoint of an interrupted run
// (resume_check.hpp), so that a resumed run takes the same decisions as an uninterrupted one.
struct settle_state {
  std::uint64_t step_limit = 0;     // the run ends at this step
  std::uint64_t quiet_samples = 0;  // consecutive CSV samples below --settled-ke-ratio
  std::uint64_t dt_reductions = 0;  // time-step reductions as the bed stiffened
  std::uint64_t csv_rows = 0;       // rows of time_series.csv
  double ke_peak = 0;               // largest kinetic energy sampled (J per m thickness)
  double ke_ratio = 1;              // last sampled kinetic energy / ke_peak

  template <class V>
  void visit(V& v) {
    v.value("step_limit", step_limit);
    v.value("quiet_samples", quiet_samples);
    v.value("dt_reductions", dt_reductions);
    v.value("csv_rows", csv_rows);
    v.value("ke_peak", ke_peak);
    v.value("ke_ratio", ke_ratio);
  }

  // A state the loop can continue from at step \p step. Throws resume_refused naming the field.
  void check(std::uint64_t step, const std::string& file) const {
    auto bad = [&](const std::string& what) {
      throw program::resume_refused("the state '" + file + "' is damaged: " + what);
    };
    if (step_limit == 0 || step_limit < step)
      bad("step_limit = " + std::to_string(step_limit) + ", valid range is [" +
          std::to_string(std::max<std::uint64_t>(1, step)) + ", ...] (the checkpoint is at step " +
          std::to_string(step) + ")");
    if (!(std::isfinite(ke_peak) && ke_peak >= 0))
      bad("ke_peak = " + io::format_number(ke_peak) + ", valid range is [0, inf)");
    if (!(std::isfinite(ke_ratio) && ke_ratio >= 0))
      bad("ke_ratio = " + io::format_number(ke_ratio) + ", valid range is [0, inf)");
    if (quiet_samples > step || csv_rows > step + 2 || dt_reductions > step + 1)
      bad("counts beyond the checkpoint's step " + std::to_string(step) + " (quiet_samples " +
          std::to_string(quiet_samples) + ", csv_rows " + std::to_string(csv_rows) +
          ", dt_reductions " + std::to_string(dt_reductions) + ")");
  }
};

// Options that define the run's result (a resume must repeat them) and options that only
// change how it runs or what it writes.
const program::resume_rules& resume_rules() {
  static const program::resume_rules r{{"--particles", "--seed", "--steps", "--csv-every", "--rmin",
                                        "--rmax", "--density", "--kn", "--friction", "--rolling",
                                        "--damping", "--settled-ke-ratio"},
                                       {"--threads", "--vtk-every", "--quiet", "--out"}};
  return r;
}

// Area of the disc (cx, cy, r) inside the rectangle [x0, x1] x [y0, y1]: chord lengths
// integrated over the angle y = cy + r sin(theta), where the integrand is smooth except for
// kinks at the rectangle's sides (Simpson, 512 panels: relative error < 1e-7 per disc).
double disc_in_rectangle(double cx, double cy, double r, double x0, double x1, double y0,
                         double y1) {
  if (cx - r >= x0 && cx + r <= x1 && cy - r >= y0 && cy + r <= y1) return std::numbers::pi * r * r;
  if (cx + r <= x0 || cx - r >= x1 || cy + r <= y0 || cy - r >= y1) return 0.0;
  const double t0 = std::asin(std::clamp((y0 - cy) / r, -1.0, 1.0));
  const double t1 = std::asin(std::clamp((y1 - cy) / r, -1.0, 1.0));
  auto f = [&](double t) {
    const double half = r * std::cos(t);
    const double len = std::min(x1, cx + half) - std::max(x0, cx - half);
    return std::max(0.0, len) * r * std::cos(t);
  };
  constexpr int n = 512;
  const double h = (t1 - t0) / n;
  double s = f(t0) + f(t1);
  for (int k = 1; k < n; ++k) s += f(t0 + k * h) * (k % 2 ? 4.0 : 2.0);
  return s * h / 3.0;
}

struct coordination {
  double z = 0;              // 2 C / N
  double z_mechanical = 0;   // Thornton: (2 C - N1) / (N - N0 - N1), rattlers excluded
  std::size_t contacts = 0;  // touching particle pairs C
  std::size_t rattlers = 0;  // particles with fewer than 2 particle contacts
};

coordination measure_coordination(const scene& sim) {
  const auto& p = sim.particles();
  std::vector<std::uint32_t> count(p.size(), 0);
  coordination c;
  const auto& cs = sim.contacts();
  for (std::size_t k = 0; k < cs.size(); ++k) {
    const auto i = cs.slots_i()[k], j = cs.slots_j()[k];
    if (sim.geometry(i, j).overlap > 0) {
      ++count[i];
      ++count[j];
      ++c.contacts;
    }
  }
  std::size_t n0 = 0, n1 = 0;
  for (auto n : count) {
    n0 += n == 0;
    n1 += n == 1;
  }
  const double n = static_cast<double>(p.size());
  c.z = n > 0 ? 2.0 * static_cast<double>(c.contacts) / n : 0.0;
  const double active = n - static_cast<double>(n0 + n1);
  c.z_mechanical =
      active > 0 ? (2.0 * static_cast<double>(c.contacts) - static_cast<double>(n1)) / active : 0.0;
  c.rattlers = n0 + n1;
  return c;
}

// Height of the free surface: the median over columns of width 4 r_max of the highest disc
// top in the column (robust against a few discs perched on top).
double surface_height(const scene& sim, double width, double r_max) {
  const auto& p = sim.particles();
  const std::size_t columns =
      std::max<std::size_t>(1, static_cast<std::size_t>(width / (4 * r_max)));
  std::vector<double> top(columns, 0.0);
  for (std::size_t s = 0; s < p.size(); ++s) {
    const double x = p.positions()[s][0];
    const auto c = std::min(columns - 1, static_cast<std::size_t>(std::max(0.0, x) / width *
                                                                  static_cast<double>(columns)));
    top[c] = std::max(top[c], p.positions()[s][1] + p.radii()[s]);
  }
  std::nth_element(top.begin(), top.begin() + static_cast<std::ptrdiff_t>(columns / 2), top.end());
  return top[columns / 2];
}

// The summary, measured from the final (or interrupted) state.
struct settle_summary {
  double surface = 0;  // bed height (m)
  double window = 0;   // area of the packing-fraction window (m^2), 0 when too shallow
  double window_w = 0, window_h = 0;
  double packing_fraction = 0;
  coordination z;
  double max_overlap = 0;  // largest overlap / smaller radius
  double floor_force = 0;  // N per m thickness
};

settle_summary measure_summary(const scene& sim, double width, double r_max) {
  settle_summary m;
  m.surface = surface_height(sim, width, r_max);
  const double wx0 = 4 * r_max, wx1 = width - 4 * r_max, wy0 = 4 * r_max,
               wy1 = m.surface - 4 * r_max;
  double solid = 0;
  if (wx1 > wx0 && wy1 > wy0) {
    const auto& p = sim.particles();
    for (std::size_t s = 0; s < p.size(); ++s)
      solid += disc_in_rectangle(p.positions()[s][0], p.positions()[s][1], p.radii()[s], wx0, wx1,
                                 wy0, wy1);
  }
  m.window_w = std::max(0.0, wx1 - wx0);
  m.window_h = std::max(0.0, wy1 - wy0);
  m.window = m.window_w * m.window_h;
  m.packing_fraction = m.window > 0 ? solid / m.window : 0.0;
  m.z = measure_coordination(sim);
  for (std::size_t c = 0; c < sim.contacts().size(); ++c) {
    const auto gm = sim.geometry(sim.contacts().slots_i()[c], sim.contacts().slots_j()[c]);
    m.max_overlap = std::max(m.max_overlap, gm.overlap / gm.radius_min);
  }
  m.floor_force = -sim.wall(0).force.dot(sim.wall(0).normal);
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  settings cfg;
  CLI::App app{
      "settle_packing: polydisperse discs settle under gravity in a box of walls (lithodem " +
      std::string(lithodem::version_string) + ")"};
  app.add_option("-n,--particles", cfg.particles, "number of discs")
      ->check(CLI::Range(std::size_t{1}, std::size_t{10000000}))
      ->capture_default_str();
  app.add_option("-s,--seed", cfg.seed, "random seed of the radii and positions")
      ->check(program::count_in(0, std::numeric_limits<long long>::max()))
      ->capture_default_str();
  app.add_option("-o,--out,--output", cfg.out,
                 "output folder (VTK, CSV, packing file, checkpoint); a new one, or see "
                 "--overwrite")
      ->capture_default_str();
  app.add_flag("--overwrite", cfg.overwrite, "replace the results of an earlier run in --out");
  app.add_option("--steps", cfg.steps,
                 "number of steps; 0: until settled (see --settled-ke-ratio), at most 6 fall times")
      ->check(program::count_in(0, std::numeric_limits<long long>::max()))
      ->capture_default_str();
  app.add_option("--vtk-every", cfg.vtk_every, "steps between VTK snapshots; 0: about 30 per run")
      ->check(program::count_in(0, std::numeric_limits<long long>::max()))
      ->capture_default_str();
  app.add_option("--csv-every", cfg.csv_every, "steps between CSV rows")
      ->check(program::count_in(1, std::numeric_limits<long long>::max()))
      ->capture_default_str();
  app.add_option("--rmin", cfg.r_min_mm, "smallest radius (mm)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--rmax", cfg.r_max_mm, "largest radius (mm)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--density", cfg.density, "solid density (kg/m^3)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--kn", cfg.kn, "normal contact stiffness (N/m per m thickness); ks = kn/2")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--friction", cfg.friction, "contact friction coefficient")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--rolling", cfg.rolling, "rolling coefficient beta (contact width B = beta r)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--damping", cfg.alpha, "local damping coefficient alpha")
      ->check(CLI::Range(0.0, 0.99))
      ->capture_default_str();
  app.add_option("--settled-ke-ratio", cfg.settled_ke_ratio,
                 "with --steps 0, stop when kinetic energy / its peak stays below this for 3 CSV "
                 "samples")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--threads", cfg.threads, "threads of the force loop")
      ->check(program::thread_count())
      ->capture_default_str();
  app.add_flag("--quiet", cfg.quiet, "no progress line");
  app.add_option("--resume", cfg.resume,
                 "continue the run saved in this checkpoint (OUT/resume.ckpt of an interrupted "
                 "run) with the same options, in the same --out")
      ->check(CLI::ExistingFile);
  program::add_version(app, "settle_packing");

  return program::run_main("settle_packing", app, argc, argv, [&]() -> program::exit_status {
    const double r_min = units::from_mm(cfg.r_min_mm), r_max = units::from_mm(cfg.r_max_mm);
    if (!(cfg.r_min_mm <= cfg.r_max_mm))
      throw program::usage_error("--rmin = " + io::format_number(cfg.r_min_mm) +
                                 " mm: valid range is (0, --rmax] = (0, " +
                                 io::format_number(cfg.r_max_mm) + "] mm");
    const std::filesystem::path out(cfg.out);
    const bool resuming = !cfg.resume.empty();
    // A missing or damaged CKPT.state is a refused resume (status 4), found when it is loaded.
    if (resuming) program::check_input_file("--resume", cfg.resume);
    // An earlier run's results in --out: refused now, or, with --overwrite, removed only once
    // every other check has passed (a refused run removes nothing).
    const auto prepare_out = [&](bool overwrite) {
      program::prepare_output_folder("--out", out, overwrite, resuming,
                                     {"particles*", "contacts*", "walls*", "time_series.csv",
                                      "packing.txt", "settled.ckpt*", "summary.json",
                                      "resume.ckpt*"});
    };
    if (cfg.overwrite) program::check_writable_folder("--out", out);
    else prepare_out(false);
    if (resuming && !std::filesystem::exists(out / "time_series.csv"))
      throw program::resume_refused("--out = '" + out.string() +
                                    "' holds no time_series.csv: a resumed run continues the "
                                    "results of the interrupted run in its --out; give that "
                                    "folder");

    // ---------------------------------------------------------------- scene
    contact::linear_rolling_params law;
    law.kn = cfg.kn;
    law.ks = 0.5 * cfg.kn;
    law.friction = cfg.friction;
    law.rolling_coefficient = cfg.rolling;
    law.normal_damping = 0.1;  // a little contact damping takes the rattle out of the impacts
    scene sim(law, damping::local{cfg.alpha});
    sim.set_threads(cfg.threads);

    // Discs on a jittered grid of cells 2.2 r_max wide, in a box about 1.5 times wider
    // than the grid is high: no initial overlap, and a bed a few dozen discs deep. A resumed
    // run builds the same scene, then replaces its dynamic state by the checkpoint's.
    const double cell = 2.2 * r_max;
    const auto nx =
        static_cast<std::size_t>(std::ceil(std::sqrt(1.5 * static_cast<double>(cfg.particles))));
    const std::size_t ny = (cfg.particles + nx - 1) / nx;
    const double width = static_cast<double>(nx) * cell;
    const double height = static_cast<double>(ny) * cell + 2 * cell;
    std::mt19937_64 rng(cfg.seed);
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    double mass = 0;
    for (std::size_t k = 0; k < cfg.particles; ++k) {
      const double r = r_min + (r_max - r_min) * uniform(rng);
      const double room = 0.5 * cell - r;  // the disc stays inside its cell
      const double uy = uniform(rng);      // y before x: one draw per statement, any compiler
      const double ux = uniform(rng);
      const vec x((static_cast<double>(k % nx) + 0.5) * cell + room * (2 * ux - 1),
                  (static_cast<double>(k / nx) + 0.5) * cell + room * (2 * uy - 1));
      const auto id = sim.add_particle(x, r, cfg.density);
      mass += sim.particles().masses()[sim.particles().slot_of(id)];
    }
    wall floor = wall::plane({0, 0}, {0, 1});
    floor.area = width * units::unit_thickness;
    sim.add_wall(floor);
    wall left = wall::plane({0, 0}, {1, 0}), right = wall::plane({width, 0}, {-1, 0});
    left.area = right.area = height * units::unit_thickness;
    sim.add_wall(left);
    sim.add_wall(right);
    sim.add_wall(wall::plane({0, height}, {0, -1}));  // lid: keeps every disc in the domain
    const double margin = 2 * r_max;
    sim.set_domain(box<dim2>{vec(-margin, -margin), vec(width + margin, height + margin)});
    const double g = 9.81;
    sim.set_gravity({0, -g});
    double dt = sim.set_time_step_from_critical(cfg.safety);

    // Time for the top row to reach the floor under gravity reduced by local damping.
    const double fall_time = std::sqrt(2 * height / (g * (1 - cfg.alpha)));
    settle_state st;
    const std::filesystem::path ckpt = out / "resume.ckpt";
    if (resuming) {
      const std::string note = program::load_checkpoint_pair(sim, cfg.resume, st, "settle_packing");
      program::check_resume_options(app, note, cfg.resume, resume_rules());
      st.check(sim.step_count(), program::state_path(cfg.resume).string());
      if (sim.particles().size() != cfg.particles || sim.walls().size() != 4)
        throw program::resume_refused(
            "the checkpoint '" + cfg.resume + "' holds " + std::to_string(sim.particles().size()) +
            " discs and " + std::to_string(sim.walls().size()) + " walls, this run builds " +
            std::to_string(cfg.particles) + " discs and 4 walls");
      dt = static_cast<double>(sim.time_step());
      io::truncate_csv_after(out / "time_series.csv", "step",
                             static_cast<double>(sim.step_count()));
    } else {
      // The automatic plan is refused when it cannot finish in reasonable time: a stiffness
      // far above the discs' scale (--kn 1e30) makes dt tiny and the plan astronomical.
      constexpr double max_planned_steps = 1e9;
      const double planned = std::ceil(6 * fall_time / dt);
      if (cfg.steps == 0 && !(planned <= max_planned_steps)) {
        std::ostringstream os;
        os << "the automatic step limit would be " << planned << " steps (6 fall times of "
           << fall_time << " s at the critical-step estimate's dt = " << dt << " s), more than "
           << max_planned_steps << ": lower --kn or raise --density, or give --steps";
        throw program::usage_error(os.str());
      }
      st.step_limit = cfg.steps > 0 ? cfg.steps : static_cast<std::uint64_t>(planned);
    }
    if (cfg.overwrite) prepare_out(true);
    program::write_config(app, out);
    const std::uint64_t step_limit = st.step_limit;
    const std::uint64_t vtk_every =
        cfg.vtk_every > 0 ? cfg.vtk_every : std::max<std::uint64_t>(1, step_limit / 30);
    const double weight = mass * g;

    if (resuming)
      std::cout << "settle_packing: resumed from " << cfg.resume << " at step " << sim.step_count()
                << ", t = " << sim.time() << " s\n";
    std::cout << "settle_packing: " << cfg.particles << " discs, radii " << cfg.r_min_mm << "-"
              << cfg.r_max_mm << " mm, box " << units::to_mm(width) << " x " << units::to_mm(height)
              << " mm, dt " << dt << " s, " << (cfg.steps > 0 ? "steps " : "step limit ")
              << step_limit << ", output " << out.string() << "\n";

    // ---------------------------------------------------------------- output
    // Rows and snapshots go to disk as they are taken (a killed run keeps them); a resumed
    // run continues both after the rows and snapshots of its checkpoint's step.
    io::vtk_series vtk(out, {.resume = resuming});
    if (resuming) vtk.drop_after(sim.time());
    io::csv_writer csv(out / "time_series.csv",
                       {"time_s", "step", "kinetic_energy_J", "elastic_energy_J",
                        "kinetic_energy_ratio", "floor_stress_Pa", "floor_force_per_weight",
                        "coordination_number", "touching_contacts", "wall_contacts", "time_step_s",
                        "rebuilds"},
                       {.append = resuming, .flush_every = 1});
    auto sample = [&] {
      const auto e = sim.energy();
      const double ke = e.kinetic_translation + e.kinetic_rotation;
      st.ke_peak = std::max(st.ke_peak, ke);
      st.ke_ratio = st.ke_peak > 0 ? ke / st.ke_peak : 1.0;
      const auto z = measure_coordination(sim);
      std::uint32_t wall_contacts = 0;
      for (const auto& w : sim.walls()) wall_contacts += w.contacts;
      csv.row({sim.time(), sim.step_count(), ke, e.elastic_contact, st.ke_ratio,
               sim.wall(0).stress(), -sim.wall(0).force.dot(sim.wall(0).normal) / weight, z.z,
               z.contacts, wall_contacts, dt, sim.rebuild_count()});
      ++st.csv_rows;
      // The contact network stiffens as the bed forms: keep dt below safety x the current
      // critical-step estimate (the estimate of the loose start has one contact per disc).
      const double safe = cfg.safety * sim.critical_time_step();
      if (safe < dt) {
        sim.set_time_step(safe);
        dt = safe;
        ++st.dt_reductions;
      }
    };

    // ---------------------------------------------------------------- run
    const auto wall_start = std::chrono::steady_clock::now();
    io::progress_meter progress(std::cerr, step_limit,
                                {.interval_s = 1.0,
                                 .style = io::progress_style::automatic,
                                 .label = "settle"},
                                sim.step_count());
    if (!resuming) {
      vtk.write(sim);
      sample();
    }
    // From here on the first SIGINT or SIGTERM stops the run after its current step.
    program::install_interrupt_handlers();
    std::uint64_t hook = program::interrupt_hook_step();
    bool settled = false;
    bool interrupted = false;
    while (sim.step_count() < step_limit) {
      if (hook > 0 && sim.step_count() >= hook) {
        hook = 0;
        std::raise(SIGINT);
      }
      if (program::interrupt_requested()) {
        interrupted = true;
        break;
      }
      sim.step();
      const auto k = sim.step_count();
      if (k % cfg.csv_every == 0) {
        sample();
        // Settled: past the fall time, and the kinetic energy a tiny fraction of its peak at
        // three samples in a row (a single low sample can be a lull between two collapses).
        st.quiet_samples = st.ke_ratio < cfg.settled_ke_ratio ? st.quiet_samples + 1 : 0;
        if (cfg.steps == 0 && sim.time() > fall_time && st.quiet_samples >= 3) settled = true;
      }
      if (k % vtk_every == 0 || settled) vtk.write(sim);
      if (!cfg.quiet) progress.update(k, sim.time());
      if (settled) break;
    }
    std::string why;
    if (interrupted) {
      // No extra row or snapshot: the resumed run continues exactly where this one stopped.
      if (!cfg.quiet) std::cerr << '\n';
      csv.flush();
      why = "interrupted by " + program::signal_name(program::interrupt_signal()) + " at step " +
            std::to_string(sim.step_count()) + " of " + std::to_string(step_limit);
      program::save_checkpoint_pair(sim, ckpt, st, "settle_packing",
                                    program::options_note(app, resume_rules()));
    } else {
      if (sim.step_count() % cfg.csv_every != 0) sample();
      if (sim.step_count() % vtk_every != 0 && !settled) vtk.write(sim);
      if (!cfg.quiet) progress.finish(sim.step_count(), sim.time());
      csv.flush();
    }
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

    io::write_packing(sim, out / "packing.txt",
                      {.velocities = true,
                       .comment =
                           "settle_packing: " + std::to_string(cfg.particles) + " discs, seed " +
                           std::to_string(cfg.seed) + ", density " +
                           io::format_number(cfg.density) + " kg/m^3, box width " +
                           io::format_number(width) + " m, step " +
                           std::to_string(sim.step_count()) +
                           (interrupted ? "\nINCOMPLETE: " + why +
                                              "; the run continues with --resume " + ckpt.string()
                                        : std::string{})});
    if (!interrupted) io::save_checkpoint(sim, out / "settled.ckpt");

    // ---------------------------------------------------------------- summary (measured)
    const settle_summary m = measure_summary(sim, width, r_max);
    const char* state = interrupted ? "interrupted" : settled ? "settled" : "step limit reached";
    nlohmann::json j = {{"complete", !interrupted},
                        {"state", state},
                        {"particles", cfg.particles},
                        {"seed", cfg.seed},
                        {"steps", sim.step_count()},
                        {"step_limit", step_limit},
                        {"time_s", sim.time()},
                        {"kinetic_energy_ratio", st.ke_ratio},
                        {"bed_height_m", m.surface},
                        {"packing_fraction",
                         m.window > 0 ? nlohmann::json(m.packing_fraction) : nlohmann::json()},
                        {"coordination_number", m.z.z},
                        {"mechanical_coordination_number", m.z.z_mechanical},
                        {"touching_contacts", m.z.contacts},
                        {"rattlers", m.z.rattlers},
                        {"floor_force_per_weight", m.floor_force / weight},
                        {"largest_overlap_fraction", m.max_overlap},
                        {"time_step_s", dt},
                        {"time_step_reductions", st.dt_reductions},
                        {"time_series_rows", st.csv_rows}};
    if (interrupted) {
      j["incomplete_reason"] = why;
      j["checkpoint"] = ckpt.string();
    }
    {
      std::ofstream f(out / "summary.json");
      f << j.dump(2) << '\n';
      f.flush();
      if (!f) throw io_error("lithodem: writing '" + (out / "summary.json").string() + "' failed");
    }

    std::printf("\nsummary (measured from the %s state)\n", interrupted ? "interrupted" : "final");
    std::printf("  state                     %s after %llu steps, t = %.4f s (%.1f s wall clock, "
                "%.0f steps/s)\n",
                state, static_cast<unsigned long long>(sim.step_count()), sim.time(), elapsed,
                elapsed > 0 ? static_cast<double>(sim.step_count()) / elapsed : 0.0);
    std::printf("  kinetic energy ratio      %.3e (final / peak kinetic energy)\n", st.ke_ratio);
    std::printf("  bed height                %.2f mm (median column top)\n",
                units::to_mm(m.surface));
    if (m.window > 0) {
      std::printf("  packing fraction          %.4f (window %.1f x %.1f mm, 4 r_max from walls and "
                  "surface)\n",
                  m.packing_fraction, units::to_mm(m.window_w), units::to_mm(m.window_h));
    } else {
      std::printf("  packing fraction          n/a (bed too shallow for a measurement window)\n");
    }
    std::printf("  coordination number       %.3f (2C/N, %zu contacts); mechanical %.3f (%zu "
                "rattlers excluded)\n",
                m.z.z, m.z.contacts, m.z.z_mechanical, m.z.rattlers);
    std::printf("  floor force / weight      %.4f (floor stress %.1f Pa, weight %.3f N per m "
                "thickness)\n",
                m.floor_force / weight, sim.wall(0).stress(), weight);
    std::printf("  largest overlap           %.3f %% of the smaller radius\n", 100 * m.max_overlap);
    std::printf("  time step                 %.4g s (%llu reductions as the bed stiffened)\n", dt,
                static_cast<unsigned long long>(st.dt_reductions));
    std::printf("  output                    %s: particles/contacts/walls .pvd (%zu snapshots), "
                "time_series.csv (%llu rows), packing.txt, summary.json, %s\n",
                out.string().c_str(), vtk.snapshots(), static_cast<unsigned long long>(st.csv_rows),
                interrupted ? "resume.ckpt" : "settled.ckpt");
    std::fflush(stdout);
    if (interrupted)
      throw program::interrupted(why + ": the run is saved in " + ckpt.string() +
                                 " and the results so far in " + out.string() +
                                 " (summary.json: \"complete\": false); continue it with "
                                 "--resume " +
                                 ckpt.string() + " --out " + out.string() +
                                 " and the same options");
    return program::exit_status::ok;
  });
}
