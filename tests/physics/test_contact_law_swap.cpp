// One scene, three contact laws: the linear law, the parallel bond and the Jiang bond differ by
// one template argument. A hexagonal block of touching discs is bonded (where the law has
// bonds) and pulled apart: the linear law carries no tension, the bonded laws carry it until
// their bonds break, with the breakage events in deterministic (step, pair) order.
#include <doctest/doctest.h>

#include <lithodem/contact/jiang_bond.hpp>
#include <lithodem/contact/linear.hpp>
#include <lithodem/contact/parallel_bond.hpp>
#include <lithodem/core/simulation.hpp>
#include <lithodem/detect/cell_grid.hpp>
#include <lithodem/integrate/damping.hpp>

#include <cmath>
#include <string>
#include <type_traits>
#include <vector>

using namespace lithodem;
using vec = dim2::vec;

namespace {

// doctest::Approx adds an absolute slack of epsilon (its default scale is 1): every comparison
// here is relative.
inline doctest::Approx rel(double v) { return doctest::Approx(v).scale(0.0); }

constexpr double r = 1.0e-3;
constexpr int nx = 10, ny = 8;

template <class Law>
using block_scene = simulation<dim2, detect::cell_grid, Law, integrate::velocity_verlet,
                               damping::local, boundary::no_walls>;

// Parameters of comparable stiffness (contact k_n = 1e8 N/m) for each law.
template <class Law>
typename block_scene<Law>::law_params params_for() {
  if constexpr (std::is_same_v<Law, contact::linear>) {
    contact::linear_params p;
    p.kn = 1.0e8;
    p.ks = 4.0e7;
    return p;
  } else if constexpr (std::is_same_v<Law, contact::parallel_bond>) {
    contact::parallel_bond_params p;
    p.kn = 1.0e8;
    p.ks = 4.0e7;
    p.bond_normal_stiffness = 5.0e10;  // k_n_bar A = 1e8 N/m
    p.bond_shear_stiffness = 2.0e10;
    p.tensile_strength = 5.0e5;  // sigma_c A = 1000 N
    p.shear_strength = 1.0e6;
    return p;
  } else {
    contact::jiang_bond_params p;
    p.kn = 1.0e8;
    p.ks = 4.0e7;
    p.tensile_strength = 1.0e3;
    p.compressive_strength = 1.0e4;
    return p;
  }
}

// Hexagonal block of exactly touching discs; rows at y = j sqrt(3) r.
// With spacing > 1 the lattice is dilated and the discs no longer touch.
template <class Scene>
void build_block(Scene& sim, double spacing = 1.0) {
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      sim.add_particle(spacing * vec((2 * i + (j % 2)) * r, j * std::sqrt(3.0) * r), r, 2700.0);
}
constexpr std::size_t lattice_contacts = ny * (nx - 1) + (ny - 1) * (2 * nx - 1);

struct pull_result {
  double peak_force = 0;   // largest tensile reaction on the top row (N)
  double final_force = 0;  // reaction at the end
  std::size_t bonds = 0;
  std::vector<break_event<dim2>> events;
};

// Bottom row held, top row pulled up at speed v for the given number of steps.
template <class Law>
pull_result pull_block(int steps, int threads = 1) {
  block_scene<Law> sim(params_for<Law>(), damping::local{0.7});
  build_block(sim);
  if constexpr (block_scene<Law>::has_bonds) {
    REQUIRE(sim.install_bonds(0.0) == lattice_contacts);
  } else {
    CHECK(sim.bond_count() == 0);
  }
  const double v = 0.02;  // m/s
  auto& fx = sim.particles().fixities();
  auto& vel = sim.particles().velocities();
  for (int i = 0; i < nx; ++i) {
    fx[static_cast<std::size_t>(i)] = fix_all;
    fx[static_cast<std::size_t>((ny - 1) * nx + i)] = fix_all;
    vel[static_cast<std::size_t>((ny - 1) * nx + i)] = vec(0, v);
  }
  sim.set_threads(threads);
  sim.set_time_step_from_critical(0.5);
  pull_result out;
  for (int s = 0; s < steps; ++s) {
    sim.step();
    double f = 0;
    for (int i = 0; i < nx; ++i)
      f -= sim.particles().forces()[static_cast<std::size_t>((ny - 1) * nx + i)][1];
    out.peak_force = std::max(out.peak_force, f);
    out.final_force = f;
  }
  out.bonds = sim.bond_count();
  out.events = sim.events().events();
  return out;
}

}  // namespace

TEST_CASE_TEMPLATE("the same scene runs with the linear law, the parallel bond and the Jiang bond",
                   Law, contact::linear, contact::parallel_bond, contact::jiang_bond<>) {
  constexpr bool bonded = block_scene<Law>::has_bonds;
  const auto res = pull_block<Law>(6000);
  if constexpr (bonded) {
    // Tension is carried (more than one bond's pure-tension strength of 1000 N: 19 bonds hold
    // the top row) until the bonds break; then the block comes apart.
    CHECK(res.peak_force > 1.0e3);
    CHECK(res.events.size() > 0);
    CHECK(res.bonds + res.events.size() == lattice_contacts);
    CHECK(std::abs(res.final_force) < 1e-2 * res.peak_force);
    std::size_t modes = 0;
    for (auto m : {contact::failure_mode::tension, contact::failure_mode::compression,
                   contact::failure_mode::shear, contact::failure_mode::rolling}) {
      std::size_t k = 0;
      for (const auto& e : res.events) k += e.mode == m;
      modes += k;
      MESSAGE(std::string(contact::to_string(m)) << ": " << k);
    }
    CHECK(modes == res.events.size());
  } else {
    // No tension, no bonds, no events: the top row simply lifts off.
    CHECK(res.peak_force == 0.0);
    CHECK(res.events.empty());
  }
}

TEST_CASE_TEMPLATE("breakage events come in (step, pair) order and repeat exactly", Law,
                   contact::parallel_bond, contact::jiang_bond<>) {
  const auto a = pull_block<Law>(3000);
  const auto b = pull_block<Law>(3000);
  REQUIRE(a.events.size() > 5);
  REQUIRE(a.events.size() == b.events.size());
  for (std::size_t k = 0; k < a.events.size(); ++k) {
    CHECK(a.events[k].step == b.events[k].step);
    CHECK(a.events[k].id_i == b.events[k].id_i);
    CHECK(a.events[k].id_j == b.events[k].id_j);
    CHECK(a.events[k].released_energy == b.events[k].released_energy);
    CHECK(a.events[k].mode == b.events[k].mode);
    CHECK(a.events[k].id_i < a.events[k].id_j);
    CHECK(a.events[k].released_energy > 0);
  }
  auto ordered = [](const std::vector<break_event<dim2>>& ev) {
    for (std::size_t k = 1; k < ev.size(); ++k) {
      const auto &p = ev[k - 1], &q = ev[k];
      if (q.step < p.step) return false;
      if (q.step == p.step && !(pair_key{p.id_i, p.id_j} < pair_key{q.id_i, q.id_j})) return false;
    }
    return true;
  };
  CHECK(ordered(a.events));
#if LITHODEM_HAS_OPENMP
  const auto c = pull_block<Law>(3000, 2);
  CHECK(c.events.size() > 5);
  CHECK(ordered(c.events));
#endif
}

namespace {

// Largest mechanical energy over a run of an undamped bonded lattice (contacts open) started
// with random velocities, relative to the initial energy, at dt = factor x the estimate.
template <class Law>
double energy_growth(double factor, int steps) {
  auto p = params_for<Law>();
  if constexpr (std::is_same_v<Law, contact::parallel_bond>) {
    p.tensile_strength = p.shear_strength = 1e12;
  } else {
    p.tensile_strength = 1e9;
    p.compressive_strength = 1e10;
  }
  block_scene<Law> sim(p, damping::local{0.0});
  build_block(sim, 1 + 1e-3);  // gaps of 2e-3 r: the small vibration never closes a contact
  REQUIRE(sim.install_bonds(3e-3 * r) == lattice_contacts);
  std::uint64_t seed = 12345;
  auto next = [&] {  // small LCG: deterministic on every platform
    seed = seed * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(seed >> 11) / 9007199254740992.0 - 0.5;
  };
  for (auto& v : sim.particles().velocities()) v = 1e-4 * vec(next(), next());
  for (auto& w : sim.particles().omegas()) w = 0.1 * next();
  sim.set_time_step(factor * sim.critical_time_step(), time_step_check::allow_above_critical);
  sim.set_guard(1e6, 1e6);  // let an unstable run grow instead of stopping it
  const double e0 = sim.energy().mechanical();
  double emax = 0;
  for (int s = 0; s < steps && emax < 1e6 * e0; ++s) {
    sim.step();
    emax = std::max(emax, sim.energy().mechanical());
  }
  CHECK(sim.events().size() == 0);
  return emax / e0;
}

}  // namespace

TEST_CASE_TEMPLATE("the critical-step estimate with bonds is conservative", Law,
                   contact::parallel_bond, contact::jiang_bond<>) {
  // Velocity Verlet's measured energy fluctuates by O((omega dt)^2) but stays bounded below
  // the stability limit; above it the highest mode grows exponentially.
  // Measured: bounded (x1.2) at 0.95; the parallel bond stays bounded at 1.5 and the Jiang
  // bond (its rolling spring couples more strongly) grows from 1.5; both explode at 2.
  CHECK(energy_growth<Law>(0.95, 4000) < 1.5);
  // Not uselessly small either: at three times the estimate the run is unstable.
  CHECK(energy_growth<Law>(3.0, 4000) > 1e3);
}

TEST_CASE("bond installation: every touching pair at zero tolerance, gaps up to the tolerance, "
          "stress-free") {
  using scene = block_scene<contact::jiang_bond<>>;
  SUBCASE("touching lattice") {
    scene sim(params_for<contact::jiang_bond<>>());
    build_block(sim);
    CHECK(sim.install_bonds() == lattice_contacts);
    CHECK(sim.install_bonds() == 0);  // already bonded pairs are kept, not doubled
    CHECK(sim.bond_count() == lattice_contacts);
  }
  SUBCASE("gap tolerance") {
    scene sim(params_for<contact::jiang_bond<>>());
    sim.add_particle(vec(0, 0), r, 2700.0);
    sim.add_particle(vec(2 * r + 1e-4 * r, 0), r, 2700.0);  // gap 1e-4 r
    sim.add_particle(vec(0, 2 * r + 1e-2 * r), r, 2700.0);  // gap 1e-2 r
    CHECK(sim.install_bonds(0.0) == 0);
    CHECK(sim.install_bonds(2e-4 * r) == 1);
    CHECK(sim.install_bonds(2e-2 * r) == 1);
    CHECK(sim.bond_count() == 2);
    CHECK_THROWS_AS(sim.install_bonds(-1.0), invalid_parameter);
    // Stress-free at installation: no force, no energy, however big the gap.
    sim.set_time_step_from_critical(0.5);
    sim.step();
    for (const auto& f : sim.particles().forces()) CHECK(f.norm() == 0.0);
    CHECK(sim.energy().elastic_bond == 0.0);
  }
  SUBCASE("the critical step shrinks with the bond stiffness") {
    // A slightly dilated lattice: only the bonds are stiff, the contacts are open.
    const double spacing = 1 + 1e-6, tol = 1e-5 * r;
    scene loose(params_for<contact::jiang_bond<>>());
    build_block(loose, spacing);
    const double dt_unbonded = loose.critical_time_step();
    REQUIRE(loose.install_bonds(tol) == lattice_contacts);
    const double dt_bonded = loose.critical_time_step();
    CHECK(dt_bonded < dt_unbonded);
    // Stiffer bonds alone shorten the step; the contact spring of a bonded pair counts too,
    // open or not (it engages at the first compression), so the ratio is not exactly 10.
    auto stiff = params_for<contact::jiang_bond<>>();
    stiff.bond_normal_stiffness_ratio = 100;
    stiff.bond_shear_stiffness_ratio = 100;
    scene hard(stiff);
    build_block(hard, spacing);
    hard.install_bonds(tol);
    const double dt_hard = hard.critical_time_step();
    CHECK(dt_hard < dt_bonded / 5.0);
    CHECK(dt_hard > dt_bonded / 10.05);
    // Every spring of every bonded pair (contact and bond, normal, shear and rolling) 100
    // times stiffer: exactly dt / 10.
    auto all = params_for<contact::jiang_bond<>>();
    all.kn *= 100;
    all.ks *= 100;
    scene hardest(all);
    build_block(hardest, spacing);
    hardest.install_bonds(tol);
    CHECK(hardest.critical_time_step() == rel(dt_bonded / 10.0).epsilon(1e-9));
  }
}
