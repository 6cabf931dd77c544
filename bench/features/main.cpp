// features: the cost of each optional feature of a scene, and the scaling of the step with
// the number of particles (docs/performance.md, "Only what a scene requires" and "Scaling").
//
// The scene is a compressed lattice that can be built at once for any size: N = n^D particles
// on a square (2D) or simple cubic (3D) lattice of spacing a = 1 mm, radii uniform in
// [0.505 a, 0.510 a], so that every lattice neighbour overlaps by 1-2 % of a (2 contacts per
// particle in 2D, 3 in 3D; the diagonal neighbours at sqrt(2) a are outside the skin), density
// 2700 kg/m^3, linear normal spring kn = 1e6 N/m, ks = kn/2, friction 0.5, no gravity, and
// random velocities of amplitude 0.1 x (1 % of a) x sqrt(kn/m), so that the lattice vibrates
// and the tangential springs work while every contact stays closed. The outermost layer of
// the lattice is held fixed (fixity fix_all), which confines it without walls; the variant
// "walls_2d" frees that layer and confines the lattice with rigid planes (two per axis), each
// overlapping the outer layer by 0.5-1 % of a. Time step 0.2 sqrt(m_min/kn), as in
// bench/throughput. The lattice barely moves, so the skin criterion seldom asks for a
// detection rebuild; --rebuild-every K forces one every K steps so that detection is costed.
//
// Every variant runs the same lattice (same seed); the program prints, per variant,
// particle-steps per second (median of --repeat runs; wall clock and per CPU second), contacts
// per particle (touching pairs + touching wall contacts, over particles) and bonds per
// particle, and the storage each variant needs: sizeof of the scene object, of one contact
// state and one bond state, and the bytes per contact entry of the contact store (key, two
// slots, state).
//
//     features --list
//     features --variant all --particles 10000 --steps 2000 --repeat 5
//     features --variant linear_2d --particles 1000000 --steps 180 --rebuild-every 90
//                                                  (scaling, one size a run:
//                                                  bench/features/scaling.sh)
#include <lithodem/boundary/wall.hpp>
#include <lithodem/contact/jiang_bond.hpp>
#include <lithodem/contact/linear.hpp>
#include <lithodem/contact/parallel_bond.hpp>
#include <lithodem/core/simulation.hpp>
#include <lithodem/detect/cell_grid.hpp>
#include <lithodem/integrate/damping.hpp>
#include <lithodem/integrate/velocity_verlet.hpp>
#include "program.hpp"
#include "program_checks.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <functional>
#include <limits>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

namespace {

using namespace lithodem;
using clock_type = std::chrono::steady_clock;

struct settings {
  std::size_t particles = 10000;
  std::uint64_t steps = 2000;
  std::uint64_t warmup = 20;
  int repeat = 3;
  int threads = 1;
  std::uint64_t seed = 1;
  std::uint64_t rebuild_every = 0;  // 0: rebuilds only when the skin criterion asks
};

constexpr double spacing = 1e-3;        // lattice spacing a (m)
constexpr double density = 2700;        // kg/m^3
constexpr double kn = 1e6;              // N/m
constexpr double huge_strength = 1e12;  // bond strengths no load of this scene reaches

// Law parameters of each family with the same particle contact: kn, ks = kn/2, friction 0.5.
template <class P>
P contact_params() {
  P p;
  p.kn = kn;
  p.ks = 0.5 * kn;
  p.friction = 0.5;
  return p;
}
template <class Params>
Params law_params_of();
template <>
contact::linear_params law_params_of<contact::linear_params>() {
  return contact_params<contact::linear_params>();
}
template <>
contact::linear_rolling_params law_params_of<contact::linear_rolling_params>() {
  auto p = contact_params<contact::linear_rolling_params>();
  p.rolling_coefficient = 0.5;
  return p;
}
template <>
contact::parallel_bond_params law_params_of<contact::parallel_bond_params>() {
  auto p = contact_params<contact::parallel_bond_params>();
  // k_n_bar A ~ kn with A = 2 R_bar x 1 m (2D) = 1e-3 m^2 for 1 mm discs (parallel_bond.hpp).
  p.bond_normal_stiffness = 1e9;
  p.bond_shear_stiffness = 4e8;
  p.tensile_strength = huge_strength;
  p.shear_strength = huge_strength;
  return p;
}
template <>
contact::jiang_bond_params law_params_of<contact::jiang_bond_params>() {
  auto p = contact_params<contact::jiang_bond_params>();
  p.tensile_strength = huge_strength;
  p.compressive_strength = 10 * huge_strength;
  return p;
}

struct variant_options {
  bool walls = false;  // confine with planes instead of a fixed outer layer
  bool bonds = false;  // install bonds at every touching pair
  double damping = 0;  // local damping alpha, for a scene type with damping::local
};

struct result {
  std::size_t particles = 0;
  double rate_wall = 0, rate_cpu = 0;
  double contacts_per_particle = 0, bonds_per_particle = 0;
  double ke_ratio = 0;  // kinetic energy at the end / at the start (a sanity check)
  std::size_t scene_bytes = 0, contact_state_bytes = 0, contact_entry_bytes = 0,
              bond_state_bytes = 0;
  std::size_t fixed = 0;
  std::uint64_t rebuilds = 0;  // detection rebuilds in the timed steps (last run)
};

template <class Scene>
double kinetic_energy(const Scene& sim) {
  const auto& p = sim.particles();
  double e = 0;
  for (std::size_t s = 0; s < p.size(); ++s) {
    if (p.inverse_inertial_masses()[s] > 0)
      e += 0.5 *
           static_cast<double>(p.velocities()[s].squaredNorm() / p.inverse_inertial_masses()[s]);
  }
  return e;
}

template <class Scene>
std::size_t wall_contacts(const Scene& sim) {
  std::size_t c = 0;
  if constexpr (Scene::has_walls)
    for (const auto& w : sim.walls()) c += w.contacts;
  return c;
}

// Builds the lattice into sim; returns the number of fixed particles.
template <class Scene>
std::size_t build_lattice(Scene& sim, const settings& cfg, const variant_options& opt) {
  using vec = typename Scene::vec;
  using S = typename Scene::scalar;
  constexpr int D = Scene::dim;
  const auto n =
      static_cast<std::size_t>(std::llround(std::pow(static_cast<double>(cfg.particles), 1.0 / D)));
  if (n < 3) throw invalid_parameter("--particles", static_cast<double>(cfg.particles), ">= 3^dim");
  std::mt19937_64 rng(cfg.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double half = 0.5 * static_cast<double>(n - 1) * spacing;  // centred on the origin
  const double r_mean = 0.5075 * spacing;
  const double m_mean = D == 2 ? density * std::numbers::pi * r_mean * r_mean
                               : density * 4.0 / 3.0 * std::numbers::pi * r_mean * r_mean * r_mean;
  const double v0 = 0.1 * 0.01 * spacing * std::sqrt(kn / m_mean);
  std::size_t total = 1;
  for (int d = 0; d < D; ++d) total *= n;
  std::size_t fixed = 0;
  for (std::size_t k = 0; k < total; ++k) {
    vec x, v;
    bool outer = false;
    std::size_t rest = k;
    for (int d = 0; d < D; ++d) {
      const std::size_t i = rest % n;
      rest /= n;
      x[d] = static_cast<S>(static_cast<double>(i) * spacing - half);
      outer = outer || i == 0 || i == n - 1;
    }
    for (int d = 0; d < D; ++d) v[d] = static_cast<S>(v0 * (2 * u(rng) - 1));
    const double r = spacing * (0.505 + 0.005 * u(rng));
    const auto id = sim.add_particle(x, static_cast<S>(r), static_cast<S>(density), v);
    if (outer && !opt.walls) {
      const auto slot = sim.particles().slot_of(id);
      sim.particles().fixities()[slot] = fix_all;
      sim.particles().velocities()[slot] = vec::Zero();
      ++fixed;
    }
  }
  if constexpr (Scene::has_walls) {
    if (opt.walls) {
      using wall = boundary::wall<typename Scene::space_type>;
      const double w = half + 0.5 * spacing;
      for (int d = 0; d < D; ++d) {
        vec p = vec::Zero(), nrm = vec::Zero();
        p[d] = static_cast<S>(-w);
        nrm[d] = 1;
        sim.add_wall(wall::plane(p, nrm));
        p[d] = static_cast<S>(w);
        nrm[d] = -1;
        sim.add_wall(wall::plane(p, nrm));
      }
    }
  }
  return fixed;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

template <class Scene>
result run_variant(const settings& cfg, const variant_options& opt) {
  using params = typename Scene::law_params;
  result out;
  std::vector<double> wall_rates, cpu_rates;
  for (int k = 0; k < cfg.repeat; ++k) {
    std::unique_ptr<Scene> sim;
    if constexpr (std::is_same_v<typename Scene::damping_type, integrate::local_damping>)
      sim = std::make_unique<Scene>(law_params_of<params>(), integrate::local_damping{opt.damping});
    else sim = std::make_unique<Scene>(law_params_of<params>());
    out.fixed = build_lattice(*sim, cfg, opt);
    if constexpr (Scene::has_bonds) {
      if (opt.bonds) sim->install_bonds();
    }
    sim->set_threads(cfg.threads);
    const auto& m = sim->particles().masses();
    const double m_min = static_cast<double>(*std::min_element(m.begin(), m.end()));
    sim->set_time_step(static_cast<typename Scene::scalar>(0.2 * std::sqrt(m_min / kn)));
    sim->run(cfg.warmup);
    const double ke0 = kinetic_energy(*sim);
    double touching = 0;
    const std::uint64_t rebuilds0 = sim->rebuild_count();
    const std::uint64_t every = cfg.rebuild_every;
    const auto t0 = clock_type::now();
    const std::clock_t c0 = std::clock();
    sim->run(cfg.steps, [&](Scene& s) {
      touching += static_cast<double>(s.touching_contacts() + wall_contacts(s));
      // The lattice barely moves, so the skin criterion never asks for a rebuild: a forced
      // one every K steps puts the detection cost in (bench/throughput's dense scene rebuilds
      // every ~90 steps). invalidate() also re-evaluates the forces once without committing
      // the history, one extra force pass per rebuild.
      if (every > 0 && s.step_count() % every == 0) s.invalidate();
    });
    const double cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    const double wall = std::chrono::duration<double>(clock_type::now() - t0).count();
    const double n = static_cast<double>(sim->particles().size());
    out.particles = sim->particles().size();
    wall_rates.push_back(n * static_cast<double>(cfg.steps) / wall);
    cpu_rates.push_back(n * static_cast<double>(cfg.steps) / cpu);
    out.contacts_per_particle = touching / static_cast<double>(cfg.steps) / n;
    out.bonds_per_particle = static_cast<double>(sim->bond_count()) / n;
    out.ke_ratio = ke0 > 0 ? kinetic_energy(*sim) / ke0 : 0;
    out.rebuilds = sim->rebuild_count() - rebuilds0;
  }
  out.rate_wall = median(wall_rates);
  out.rate_cpu = median(cpu_rates);
  out.scene_bytes = sizeof(Scene);
  out.contact_state_bytes =
      std::is_empty_v<typename Scene::contact_state> ? 0 : sizeof(typename Scene::contact_state);
  out.contact_entry_bytes = sizeof(pair_key) + 2 * sizeof(slot_index) + out.contact_state_bytes;
  if constexpr (Scene::has_bonds) out.bond_state_bytes = sizeof(typename Scene::bond_state);
  return out;
}

template <class Space, class Law, class Walls = boundary::no_walls,
          class Damping = integrate::no_damping>
using scene_t =
    simulation<Space, detect::cell_grid, Law, integrate::velocity_verlet, Damping, Walls>;

struct variant {
  const char* name;
  const char* what;
  std::function<result(const settings&)> run;
};

template <class Scene>
std::function<result(const settings&)> runner(variant_options opt = {}) {
  return [opt](const settings& cfg) { return run_variant<Scene>(cfg, opt); };
}

std::vector<variant> variants() {
  using contact::jiang_bond;
  using contact::linear;
  using contact::linear_rolling;
  using contact::parallel_bond;
  using boundary::no_walls;
  using boundary::rigid_walls;
  using integrate::local_damping;
  return {
      {"linear_2d", "base: 2D double, contact::linear, no_walls, no damping",
       runner<scene_t<dim2, linear>>()},
      {"walls_unused_2d", "rigid_walls policy, no wall added",
       runner<scene_t<dim2, linear, rigid_walls>>()},
      {"walls_2d", "rigid_walls, 4 walls confine the lattice (outer layer free)",
       runner<scene_t<dim2, linear, rigid_walls>>({.walls = true})},
      {"damping0_2d", "damping::local with alpha = 0",
       runner<scene_t<dim2, linear, no_walls, local_damping>>()},
      {"damping_2d", "damping::local with alpha = 0.7",
       runner<scene_t<dim2, linear, no_walls, local_damping>>({.damping = 0.7})},
      {"rolling_2d", "contact::linear_rolling (beta = 0.5)",
       runner<scene_t<dim2, linear_rolling>>()},
      {"pbond_unbonded_2d", "contact::parallel_bond, no bond installed",
       runner<scene_t<dim2, parallel_bond>>()},
      {"pbond_2d", "contact::parallel_bond, a bond at every contact",
       runner<scene_t<dim2, parallel_bond>>({.bonds = true})},
      {"jiang_unbonded_2d", "contact::jiang_bond<>, no bond installed",
       runner<scene_t<dim2, jiang_bond<>>>()},
      {"jiang_2d", "contact::jiang_bond<>, a bond at every contact",
       runner<scene_t<dim2, jiang_bond<>>>({.bonds = true})},
      {"linear_2d_float", "2D float, contact::linear", runner<scene_t<dim2f, linear>>()},
      {"linear_3d", "3D double, contact::linear", runner<scene_t<dim3, linear>>()},
      {"rolling_3d", "3D double, contact::linear_rolling", runner<scene_t<dim3, linear_rolling>>()},
      {"pbond_3d", "3D double, contact::parallel_bond, a bond at every contact",
       runner<scene_t<dim3, parallel_bond>>({.bonds = true})},
      {"linear_3d_float", "3D float, contact::linear", runner<scene_t<dim3f, linear>>()},
  };
}

}  // namespace

int main(int argc, char** argv) {
  settings cfg;
  std::string which = "all";
  bool list = false;
  CLI::App app{
      "features: cost of each optional scene feature, and scaling with N (docs/performance.md)"};
  app.add_option("--variant", which, "variant name, comma-separated names, or all")
      ->capture_default_str();
  app.add_flag("--list", list, "list the variants");
  app.add_option("--particles", cfg.particles, "particles (rounded to n^dim)")
      ->check(program::count_in(1, 100000000))
      ->capture_default_str();
  app.add_option("--steps", cfg.steps, "timed steps")
      ->check(program::count_in(1, std::numeric_limits<long long>::max()))
      ->capture_default_str();
  app.add_option("--warmup", cfg.warmup, "untimed steps first")
      ->check(program::count_in(0, std::numeric_limits<long long>::max()))
      ->capture_default_str();
  app.add_option("--repeat", cfg.repeat, "runs per variant (the median is reported)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--threads", cfg.threads, "force-loop threads")
      ->check(program::thread_count())
      ->capture_default_str();
  app.add_option("--seed", cfg.seed, "seed of radii and velocities")
      ->check(program::count_in(0, std::numeric_limits<long long>::max()))
      ->capture_default_str();
  app.add_option("--rebuild-every", cfg.rebuild_every,
                 "force a detection rebuild every K steps (0: never)")
      ->check(program::count_in(0, std::numeric_limits<long long>::max()))
      ->capture_default_str();
  program::add_version(app, "features");

  return program::run_main("features", app, argc, argv, [&]() -> int {
    const auto all = variants();
    if (list) {
      for (const auto& v : all) std::printf("%-18s %s\n", v.name, v.what);
      return 0;
    }
    std::vector<const variant*> chosen;
    for (const auto& v : all) {
      const std::string name = v.name;
      if (which == "all" || ("," + which + ",").find("," + name + ",") != std::string::npos)
        chosen.push_back(&v);
    }
    if (chosen.empty()) {
      throw program::usage_error("--variant = '" + which + "': no such variant (see --list)");
    }
    std::printf("%-18s %9s %11s %11s %8s %7s %6s %7s %6s %6s %6s %8s\n", "variant", "particles",
                "wall p-s/s", "cpu p-s/s", "contacts", "bonds", "KE", "scene_B", "cstate", "centry",
                "bstate", "rebuilds");
    for (const auto* v : chosen) {
      const result r = v->run(cfg);
      std::printf("%-18s %9zu %11.4g %11.4g %8.4f %7.4f %6.3f %7zu %6zu %6zu %6zu %8llu\n", v->name,
                  r.particles, r.rate_wall, r.rate_cpu, r.contacts_per_particle,
                  r.bonds_per_particle, r.ke_ratio, r.scene_bytes, r.contact_state_bytes,
                  r.contact_entry_bytes, r.bond_state_bytes,
                  static_cast<unsigned long long>(r.rebuilds));
      std::fflush(stdout);
    }
    return 0;
  });
}
