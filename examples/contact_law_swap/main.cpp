// contact_law_swap: one bonded sample, three contact laws. A dense random packing of discs is
// generated and compacted once; copies of it are loaded in unconfined compression between two
// velocity-controlled platens with the linear law (no bonds), the parallel bond (Potyondy &
// Cundall 2004) and the Jiang bond, which differ by one template argument of the scene. The
// program prints a side-by-side table: peak stress, strain at peak, broken bonds by mode,
// steps and run time.
//
//     contact_law_swap                       (300 discs, a few seconds)
//     contact_law_swap --particles 600 --max-strain 0.01 --out swap_out
//
// Every number of the table is measured from the simulations.
#include "lithodem_include.hpp"

#include "bonded_sample.hpp"
#include "program.hpp"
#include "program_checks.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

namespace {

using namespace lithodem;
using swap_example::vec;
using wall = boundary::wall<dim2>;

/// The scene: everything fixed but the contact law.
template <class Law>
using scene = simulation<dim2, detect::cell_grid, Law, integrate::velocity_verlet, damping::local>;

struct settings {
  swap_example::sample_settings sample;
  double kn = 1.0e9;               // contact normal stiffness (N/m), all laws
  double ks = 0.4e9;               // contact tangential stiffness (N/m), all laws
  double tensile = 1.0e3;          // bond tensile capacity (N): Jiang R_t, parallel bond sigma_c A
  double strength_ratio = 10.0;    // Jiang R_c / R_t
  double strain_per_step = 2e-7;   // axial strain increment per step
  double max_strain = 0.008;       // stop at this axial strain
  double density_scaling = 100.0;  // inertial mass factor (quasi-static loading)
  double gap_tolerance = 0.02;     // bonds at gaps <= this x smallest radius
  int threads = 1;
  std::string out;         // directory for the breakage logs (CSV), empty: none
  bool overwrite = false;  // replace the logs of an earlier run in out
};

struct result {
  std::string law;
  std::size_t bonds = 0;
  double peak_stress = 0;       // Pa
  double strain_at_peak = 0;    // -
  double mismatch_at_peak = 0;  // |top - bottom| / mean platen stress at the peak
  std::size_t broken[5] = {0, 0, 0, 0, 0};
  std::uint64_t steps = 0;
  double seconds = 0;
};

template <class Law>
result compress(const swap_example::packing& pk, const typename scene<Law>::law_params& params,
                const settings& st, const std::string& name) {
  scene<Law> sim(params, damping::local{0.7});
  for (std::size_t k = 0; k < pk.centres.size(); ++k)
    sim.add_particle(pk.centres[k], pk.radii[k], pk.density);
  double lo = 1e300, hi = -1e300, left = 1e300, right = -1e300;
  for (std::size_t k = 0; k < pk.centres.size(); ++k) {
    lo = std::min(lo, pk.centres[k][1] - pk.radii[k]);
    hi = std::max(hi, pk.centres[k][1] + pk.radii[k]);
    left = std::min(left, pk.centres[k][0] - pk.radii[k]);
    right = std::max(right, pk.centres[k][0] + pk.radii[k]);
  }
  const double height = hi - lo, width = right - left;
  result res;
  res.law = name;
  if constexpr (scene<Law>::has_bonds)
    res.bonds = sim.install_bonds(st.gap_tolerance * sim.particles().min_radius());
  // Platens touching the sample; lateral walls removed (unconfined).
  sim.add_wall(wall::plane(vec(0, lo), vec(0, 1)));
  sim.add_wall(wall::plane(vec(0, hi), vec(0, -1)));
  for (std::size_t k = 0; k < 2; ++k) sim.wall(k).area = width;
  sim.set_threads(st.threads);
  sim.set_density_scaling(st.density_scaling);
  const double dt = sim.set_time_step_from_critical(0.5);
  const double v = 0.5 * st.strain_per_step * height / dt;  // each platen
  sim.wall(0).velocity = vec(0, v);
  sim.wall(1).velocity = vec(0, -v);

  const auto t0 = std::chrono::steady_clock::now();
  const auto steps = static_cast<std::uint64_t>(st.max_strain / st.strain_per_step);
  for (std::uint64_t s = 1; s <= steps; ++s) {
    sim.step();
    const double top = sim.wall(1).stress(), bottom = sim.wall(0).stress();
    const double stress = 0.5 * (top + bottom);
    const double strain = (sim.wall(0).displacement[1] - sim.wall(1).displacement[1]) / height;
    if (stress > res.peak_stress) {
      res.peak_stress = stress;
      res.strain_at_peak = strain;
      res.mismatch_at_peak = std::abs(top - bottom) / stress;
    }
    res.steps = s;
    // Well past the peak: the sample has failed.
    if (res.peak_stress > 0 && stress < 0.3 * res.peak_stress &&
        strain > 1.5 * res.strain_at_peak && scene<Law>::has_bonds)
      break;
  }
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (auto m : {contact::failure_mode::tension, contact::failure_mode::compression,
                 contact::failure_mode::shear, contact::failure_mode::rolling})
    res.broken[static_cast<int>(m)] = sim.events().count(m);
  if (!st.out.empty()) {
    std::filesystem::create_directories(st.out);
    io::write_bond_events_csv(st.out + "/" + name + "_breaks.csv", sim.events());
  }
  return res;
}

void print_table(const std::vector<result>& rs) {
  auto row = [&](const char* label, auto&& cell) {
    std::printf("%-30s", label);
    for (const auto& r : rs) std::printf("%16s", cell(r).c_str());
    std::printf("\n");
  };
  auto num = [](double v, const char* fmt) {
    char b[64];
    std::snprintf(b, sizeof b, fmt, v);
    return std::string(b);
  };
  row("", [](const result& r) { return r.law; });
  row("bonds installed",
      [&](const result& r) { return num(static_cast<double>(r.bonds), "%.0f"); });
  row("peak axial stress (MPa)",
      [&](const result& r) { return num(units::to_MPa(r.peak_stress), "%.4f"); });
  row("axial strain at peak (%)",
      [&](const result& r) { return num(100 * r.strain_at_peak, "%.4f"); });
  row("platen mismatch at peak (%)",
      [&](const result& r) { return num(100 * r.mismatch_at_peak, "%.2f"); });
  row("broken bonds: tension",
      [&](const result& r) { return num(static_cast<double>(r.broken[1]), "%.0f"); });
  row("broken bonds: compression",
      [&](const result& r) { return num(static_cast<double>(r.broken[2]), "%.0f"); });
  row("broken bonds: shear",
      [&](const result& r) { return num(static_cast<double>(r.broken[3]), "%.0f"); });
  row("broken bonds: rolling",
      [&](const result& r) { return num(static_cast<double>(r.broken[4]), "%.0f"); });
  row("steps", [&](const result& r) { return num(static_cast<double>(r.steps), "%.0f"); });
  row("run time (s)", [&](const result& r) { return num(r.seconds, "%.2f"); });
}

}  // namespace

int main(int argc, char** argv) {
  settings st;
  CLI::App app{
      "contact_law_swap: one bonded sample in unconfined compression with three contact laws"};
  app.add_option("--particles", st.sample.particles, "number of discs")
      ->check(CLI::Range(20, 100000));
  app.add_option("--seed", st.sample.seed, "random seed of the packing")
      ->check(program::count_in(0, std::numeric_limits<long long>::max()));
  app.add_option("--max-strain", st.max_strain, "stop at this axial strain")
      ->check(CLI::Range(1e-5, 0.5));
  app.add_option("--strain-per-step", st.strain_per_step, "axial strain increment per step")
      ->check(CLI::Range(1e-9, 1e-4));
  app.add_option("--tensile", st.tensile, "bond tensile capacity (N)")->check(CLI::PositiveNumber);
  app.add_option("--threads", st.threads, "threads of the force loop")
      ->check(program::thread_count());
  app.add_option("--out", st.out,
                 "write the breakage logs (CSV) to this directory (a new one, or see --overwrite)");
  app.add_flag("--overwrite", st.overwrite, "replace the breakage logs of an earlier run in --out");
  program::add_version(app, "contact_law_swap");

  return program::run_main("contact_law_swap", app, argc, argv, [&] {
    if (!st.out.empty())
      program::prepare_output_folder("--out", st.out, st.overwrite, false,
                                     {"linear_breaks.csv", "parallel_bond_breaks.csv",
                                      "jiang_bond_breaks.csv"});
    if (!st.out.empty()) program::write_config(app, st.out);
    const auto t0 = std::chrono::steady_clock::now();
    const auto pk = swap_example::make_packing(st.sample);
    const double t_sample =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("sample: %zu discs, radii %.2f-%.2f mm, solid fraction %.3f (%.1f s to "
                "generate)\n\n",
                pk.radii.size(), units::to_mm(st.sample.r_min), units::to_mm(st.sample.r_max),
                pk.solid_fraction, t_sample);

    contact::linear_params lin;
    lin.kn = st.kn;
    lin.ks = st.ks;
    lin.friction = 0.5;

    // Parallel bond: lambda = 1, k_n_bar A = k_n for the mean pair (R_bar = mean radius),
    // sigma_c A = c A = the tensile capacity for the mean pair.
    const double r_mean = 0.5 * (st.sample.r_min + st.sample.r_max);
    const double a_mean = 2 * r_mean * units::unit_thickness;
    contact::parallel_bond_params pb;
    pb.kn = st.kn;
    pb.ks = st.ks;
    pb.friction = 0.5;
    pb.bond_normal_stiffness = st.kn / a_mean;
    pb.bond_shear_stiffness = st.ks / a_mean;
    pb.tensile_strength = st.tensile / a_mean;
    pb.shear_strength = st.tensile / a_mean;

    // Jiang bond: Table 3 coefficients (mu_p = 1, beta_p = 1.5, mu_b = 0.5, beta_b = 0.5),
    // bond springs as stiff as the particle springs.
    contact::jiang_bond_params jb;
    jb.kn = st.kn;
    jb.ks = st.ks;
    jb.tensile_strength = st.tensile;
    jb.compressive_strength = st.strength_ratio * st.tensile;

    std::vector<result> rs;
    rs.push_back(compress<contact::linear>(pk, lin, st, "linear"));
    rs.push_back(compress<contact::parallel_bond>(pk, pb, st, "parallel_bond"));
    rs.push_back(compress<contact::jiang_bond<>>(pk, jb, st, "jiang_bond"));
    print_table(rs);
    if (!st.out.empty()) std::printf("\nbreakage logs written to %s/\n", st.out.c_str());
    return 0;
  });
}
