// Stability at the extremes of bond strength: very weak bonds, very strong bonds, and the
// weakest weathering state the paper's chain supports.
//
// - Very weak (strengths of 1e-4 of a disc's weight): a bonded chain hanging from a fixed disc
//   under gravity loses its top bond within a few steps and nothing else: below it the chain
//   is in free fall, where no bond is loaded. One clean event (at the step its stretch
//   predicts, the right pair, tension, the contact point, a finite released energy), an exact
//   free fall, no NaN; for the Jiang bond (2D) and the parallel bond (2D, 3D). A bonded square
//   block on a floor has every vertical bond crushed by its weight (and no horizontal one: a
//   square lattice has no Poisson effect) and comes to rest carrying its weight.
//   The floor on strength: a bond weaker than k_b x the round-off of the positions
//   (1e8 N/m x 1e-18 m = 1e-10 N here) breaks under round-off alone and means nothing.
// - Very strong (strengths 1e12 N, 1e15 Pa): never break; the static response matches the
//   bond stiffness to round-off in tension and compression (bond and contact springs in
//   parallel), and to the geometric nonlinearity in shear, up to a stretch of half a radius.
// - Weathering: the paper's chain (basalt and rhyolite) at the end of its supported range
//   (12 ka, Eq. (4) ends it) gives the weakest bonds in tension (R_t falls x 0.46; R_c grows);
//   a chain of d50 discs with those micro-parameters, mapped by lab::jiang_bond_params_from()
//   and pulled quasi-statically, is elastic with the series stiffness k_n / 3 and breaks in
//   tension at R_t(12 ka). Beyond the range the chain refuses with out_of_range_error naming
//   the law that ends it.
//
// Regression (engine): a bonded pair installed exactly touching had its contact spring left
// out of the critical-step estimate; with the 3D parallel-bond defaults (k_n = 1e8 N/m, bond
// k_n_bar A = 1.6e5 N/m) the step was 25 x too large and the chain blew up after its bonds
// broke. The estimate now counts the contact part of every bonded pair.
#include <doctest/doctest.h>

#include <lithodem/contact/jiang_bond.hpp>
#include <lithodem/contact/parallel_bond.hpp>
#include <lithodem/core/simulation.hpp>
#include <lithodem/core/units.hpp>
#include <lithodem/detect/brute_force.hpp>
#include <lithodem/detect/cell_grid.hpp>
#include <lithodem/integrate/damping.hpp>
#include <lithodem/lab/jiang_parameters.hpp>
#include <lithodem/weathering/datasets.hpp>
#include <lithodem/weathering/micro_laws.hpp>

#include <cmath>
#include <numbers>
#include <string>

using namespace lithodem;

namespace {

constexpr double r = 1e-3, density = 2700, g = 9.81;

contact::jiang_bond_params jiang(double strength) {
  contact::jiang_bond_params p;
  p.kn = 1e8;
  p.ks = 5e7;
  p.tensile_strength = strength;
  p.compressive_strength = 10 * strength;
  return p;
}

template <class Space>
contact::parallel_bond_params parallel(double force) {
  // Strengths in Pa such that the section carries `force` (A = 2 r (1 m) in 2D, pi r^2 in 3D).
  const double area = Space::dim == 2 ? 2 * r : std::numbers::pi * r * r;
  contact::parallel_bond_params p;
  p.tensile_strength = force / area;
  p.shear_strength = force / area;
  return p;
}

// bond_stiffness: the bond's normal stiffness (N/m), to predict the step of the break.
template <class Space, class Law>
void check_hanging_chain(const typename simulation<Space, detect::brute_force, Law>::law_params& p,
                         double strength, double bond_stiffness) {
  using vec = typename Space::vec;
  simulation<Space, detect::brute_force, Law> s(p);
  constexpr int n = 5;
  for (int i = 0; i < n; ++i) {
    vec x = vec::Zero();
    x[1] = -2 * r * i;
    s.add_particle(x, r, density);
  }
  s.particles().fixities()[0] = fix_all;
  REQUIRE(s.install_bonds() == n - 1);
  vec gv = vec::Zero();
  gv[1] = -g;
  s.set_gravity(gv);
  s.set_time_step_from_critical(0.2);
  s.enable_energy_ledger();
  const double weight = s.particles().masses()[1] * g;
  REQUIRE(strength <= 1e-4 * weight);
  s.run(1000);
  // One event: the top bond, in tension, at the contact point (0, -r), at the first step k
  // where its stretch g (k dt)^2 / 2 (Verlet's exact free fall; the bond's pull is 1e-4 of the
  // weight) reaches strength / k_b.
  const double dt = s.time_step();
  const auto k_break =
      static_cast<std::uint64_t>(std::ceil(std::sqrt(2 * strength / (bond_stiffness * g)) / dt));
  REQUIRE(s.events().size() == 1);
  const auto& e = s.events().events()[0];
  CHECK(e.step == k_break);
  CHECK(e.id_i == 0);
  CHECK(e.id_j == 1);
  CHECK(e.mode == contact::failure_mode::tension);
  CHECK(e.position[1] == doctest::Approx(-r).epsilon(1e-9));
  CHECK(std::abs(e.position[0]) < 1e-12);
  CHECK(std::isfinite(e.released_energy));
  CHECK(e.released_energy >= 0);
  CHECK(s.bond_count() == n - 2);
  // Below it: an exact free fall (Verlet integrates a constant force exactly), bonds unloaded.
  const double t = s.time();
  for (int i = 1; i < n; ++i) {
    const auto& x = s.particles().positions()[i];
    CHECK(x.allFinite());
    CHECK(static_cast<double>(x[1]) ==
          doctest::Approx(-2 * r * i - 0.5 * g * t * t).epsilon(1e-12));
  }
  const auto en = s.energy();
  CHECK(en.elastic_bond < 1e-20);
  CHECK(std::abs(en.relative_residual()) < 1e-6);
}

}  // namespace

TEST_CASE("very weak bonds: a hanging chain loses its top bond within a few steps and falls "
          "freely") {
  // Strengths of 1e-4 of a disc's weight: 1e-6 N in 2D (8.3e-2 N/m per disc), 1e-8 N in 3D
  // (1.1e-4 N).
  SUBCASE("Jiang bond, 2D") {
    check_hanging_chain<dim2, contact::jiang_bond<>>(jiang(1e-6), 1e-6, jiang(1e-6).kn);
  }
  SUBCASE("parallel bond, 2D") {
    const auto p = parallel<dim2>(1e-6);
    check_hanging_chain<dim2, contact::parallel_bond>(p, 1e-6, p.bond_normal_stiffness * 2 * r);
  }
  SUBCASE("parallel bond, 3D") {
    const double strength = 1e-8;
    // The 3D defaults make the contact (1e8 N/m) 640 x stiffer than the bond
    // (k_n_bar pi r^2 = 1.6e5 N/m): the step must follow the contact.
    simulation<dim3, detect::brute_force, contact::parallel_bond> probe(parallel<dim3>(strength));
    probe.add_particle(dim3::vec(0, 0, 0), r, density);
    probe.add_particle(dim3::vec(0, -2 * r, 0), r, density);
    probe.install_bonds();
    const double m_eff = 0.5 * probe.particles().masses()[0];
    CHECK(probe.critical_time_step() <= 2 * std::sqrt(m_eff / contact::parallel_bond_params{}.kn));
    const auto p = parallel<dim3>(strength);
    check_hanging_chain<dim3, contact::parallel_bond>(p, strength,
                                                      p.bond_normal_stiffness * std::numbers::pi *
                                                          r * r);
  }
}

TEST_CASE("very weak bonds: a bonded block on a floor crumbles cleanly into a pile that carries "
          "its weight") {
  using scene = simulation<dim2, detect::cell_grid, contact::jiang_bond<>,
                           integrate::velocity_verlet, damping::local>;
  using vec = dim2::vec;
  auto p = jiang(1e-6);
  p.normal_damping = 0.2;
  scene s(p, damping::local{0.3});
  s.add_wall(boundary::wall<dim2>::plane(vec(0, 0), vec(0, 1)));
  constexpr int n = 6;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) s.add_particle(vec((2 * i + 1) * r, (2 * j + 1) * r), r, density);
  const std::size_t bonds = s.install_bonds();
  CHECK(bonds == 2 * n * (n - 1));
  s.set_gravity(vec(0, -g));
  s.set_time_step_from_critical(0.3);
  s.enable_energy_ledger();
  s.run(20000);
  // The block's weight crushes every vertical bond (ids i n + j and i n + j + 1); the
  // horizontal ones carry nothing (a square lattice of normal springs has no Poisson effect)
  // and survive: six rows of bonded discs stacked on the floor. Every event is clean.
  CHECK(s.events().size() == n * (n - 1));
  CHECK(s.bond_count() == n * (n - 1));
  for (const auto& e : s.events().events()) {
    CHECK(e.id_j == e.id_i + 1);
    CHECK(e.mode == contact::failure_mode::compression);
    CHECK(e.position.allFinite());
    CHECK(e.position[0] > 0);
    CHECK(e.position[0] < 2 * n * r);
    CHECK(e.position[1] > 0);
    CHECK(e.position[1] < 2 * n * r + r);
    CHECK(std::isfinite(e.released_energy));
    CHECK(e.released_energy >= 0);
    CHECK(e.released_energy < 1e-15);  // at most R^2 / k per spring
  }
  for (const auto& x : s.particles().positions()) CHECK(x.allFinite());
  // At rest: the floor carries the weight of the block.
  double weight = 0;
  for (const double m : s.particles().masses()) weight += m * g;
  CHECK(-static_cast<double>(s.wall(0).force[1]) == doctest::Approx(weight).epsilon(1e-6));
  CHECK(std::abs(s.energy().relative_residual()) < 0.05);
}

namespace {

// A bonded pair under opposite loads +-F along `dir` (x: tension for F > 0; y: shear), rotation
// fixed (the fixity takes the couple of a shear load), damped to rest. Returns the relative
// displacement of disc 1 from its installed position along dir.
template <class Law>
double static_displacement(const typename Law::template bind<dim2>::params_type& p, double F,
                           int dir, std::size_t& events) {
  using vec = dim2::vec;
  simulation<dim2, detect::brute_force, Law, integrate::velocity_verlet, damping::local> s(
      p, damping::local{0.5});
  s.add_particle(vec(0, 0), r, density);
  s.add_particle(vec(2 * r, 0), r, density);
  REQUIRE(s.install_bonds() == 1);
  for (auto& f : s.particles().fixities()) f = fix_rotation;
  const vec load = dir == 0 ? vec(F, 0) : vec(0, F);
  s.apply_load(0, -load);
  s.apply_load(1, load);
  s.set_time_step_from_critical(0.3);
  s.run(20000);
  events = s.events().size();
  const vec d = s.particles().positions()[1] - s.particles().positions()[0];
  CHECK(s.particles().velocities()[1].norm() < 1e-9);
  return dir == 0 ? d[0] - 2 * r : d[1];
}

}  // namespace

TEST_CASE("very strong bonds never break and respond with their stiffness") {
  SUBCASE("Jiang bond: k_n^b in tension, k_n^b + k_n in compression, k_s^b in shear") {
    const auto p = jiang(1e12);
    std::size_t events = 0;
    for (const double F : {1e2, 1e4, 5e4}) {  // stretch up to 5e-4 m = half a radius
      CAPTURE(F);
      CHECK(static_displacement<contact::jiang_bond<>>(p, F, 0, events) ==
            doctest::Approx(F / p.kn).epsilon(1e-9));
      CHECK(events == 0);
    }
    // In compression the particle contact (no tension) acts beside the bond.
    CHECK(static_displacement<contact::jiang_bond<>>(p, -1e3, 0, events) ==
          doctest::Approx(-1e3 / (2 * p.kn)).epsilon(1e-9));
    CHECK(events == 0);
    // Shear: the normal turns by u / 2r, which the second-order stretch feeds back (~1e-5).
    CHECK(static_displacement<contact::jiang_bond<>>(p, 1e3, 1, events) ==
          doctest::Approx(1e3 / p.ks).epsilon(1e-4));
    CHECK(events == 0);
  }
  SUBCASE("parallel bond: k_n_bar A in tension, shear k_s_bar A") {
    contact::parallel_bond_params p;
    p.tensile_strength = 1e15;
    p.shear_strength = 1e15;
    const double area = 2 * r;
    std::size_t events = 0;
    CHECK(static_displacement<contact::parallel_bond>(p, 1e4, 0, events) ==
          doctest::Approx(1e4 / (p.bond_normal_stiffness * area)).epsilon(1e-9));
    CHECK(events == 0);
    CHECK(static_displacement<contact::parallel_bond>(p, -1e3, 0, events) ==
          doctest::Approx(-1e3 / (p.bond_normal_stiffness * area + p.kn)).epsilon(1e-9));
    CHECK(events == 0);
    CHECK(static_displacement<contact::parallel_bond>(p, 1e3, 1, events) ==
          doctest::Approx(1e3 / (p.bond_shear_stiffness * area)).epsilon(1e-3));
    CHECK(events == 0);
  }
}

namespace {

// Pulls a chain of four d50 discs (three bonds in series) at constant speed from a fixed end;
// returns the peak reaction force and the stiffness measured before the peak.
struct pull_result {
  double peak = 0, stiffness = 0;
  std::size_t events = 0;
  contact::failure_mode mode = contact::failure_mode::none;
};

pull_result pull_chain(const lithodem::weathering::jiang_micro_parameters& m) {
  namespace wt = lithodem::weathering;
  using vec = dim2::vec;
  // The library's adapter from the chain's micro-parameters to the law (lab/jiang_parameters.hpp).
  const contact::jiang_bond_params p = lab::jiang_bond_params_from(m);
  simulation<dim2, detect::brute_force, contact::jiang_bond<>, integrate::velocity_verlet,
             damping::local>
      s(p, damping::local{0.7});
  const double rd = 0.5 * wt::paper::coefficients().d50;
  for (int i = 0; i < 4; ++i) s.add_particle(vec(2 * rd * i, 0), rd, m.density);
  REQUIRE(s.install_bonds() == 3);
  s.particles().fixities()[0] = fix_all;
  s.particles().fixities()[3] = fix_all;
  // Quasi-static: the pull reaches the breaking stretch 3 R_t / k_n in 300 periods
  // 2 pi sqrt(m / k_n) of a disc on one bond, whatever the rock (a fixed speed is 2.4 x more
  // dynamic for the soft rhyolite than for the basalt, and its reaction then lags by 2 %).
  const double mass = particle_store<dim2>::mass_of(rd, m.density);
  const double period = 2 * std::numbers::pi * std::sqrt(mass / m.kn);
  const double speed = (3 * m.rt / m.kn) / (300 * period);
  s.particles().velocities()[3] = vec(speed, 0);
  s.set_time_step_from_critical(0.5);
  pull_result res;
  while (s.bond_count() == 3 && s.step_count() < 400000) {
    s.step();
    if (s.bond_count() != 3) break;
    const double f = s.particles().forces()[0][0];  // the fixed end's reaction (N)
    if (f > res.peak) {
      res.peak = f;
      const double stretch = s.particles().positions()[3][0] - 6 * rd;
      res.stiffness = f / stretch;
    }
  }
  res.events = s.events().size();
  if (res.events > 0) res.mode = s.events().events()[0].mode;
  return res;
}

}  // namespace

TEST_CASE("the weakest weathering states (basalt, rhyolite at 12 ka): a bonded chain is elastic "
          "and breaks at R_t(12 ka)") {
  namespace wt = lithodem::weathering;
  // Basalt through the library's own entry point, rhyolite (the weaker rock: R_t(12 ka) =
  // 2.8e3 N against 3.7e4 N) through the chain directly.
  struct rock_case {
    const char* name;
    wt::weathering_chain chain;
  };
  for (const rock_case& rock :
       {rock_case{"basalt", wt::paper_chain(wt::basalt_unweathered())},
        rock_case{"rhyolite", wt::paper_chain(wt::rhyolite_unweathered())}}) {
    CAPTURE(rock.name);
    const auto& chain = rock.chain;
    const auto range = chain.supported_range();
    CHECK(units::to_ka(range.lo) == doctest::Approx(0.0));
    CHECK(units::to_ka(range.hi) == doctest::Approx(12.0).epsilon(1e-12));
    CHECK(chain.range_limited_by().find("Eq. (4)") != std::string::npos);

    const auto weakest = chain.micro(range.hi);
    const auto fresh = chain.micro(range.lo);
    if (std::string(rock.name) == "basalt") {
      // lab::paper_basalt_micro() is the same chain.
      CHECK(lab::paper_basalt_micro(range.hi).rt == weakest.rt);
      CHECK(lab::paper_basalt_micro(range.hi).kn == weakest.kn);
    }
    // Weathering weakens the bond in tension and softens it; R_c grows (docs/weathering.md 7).
    CHECK(weakest.rt < fresh.rt);
    CHECK(weakest.kn < fresh.kn);
    CHECK(weakest.rc > fresh.rc);
    const pull_result w = pull_chain(weakest), f0 = pull_chain(fresh);
    CAPTURE(w.peak / weakest.rt);
    CAPTURE(w.stiffness / (weakest.kn / 3));
    REQUIRE(w.events >= 1);
    CHECK(w.mode == contact::failure_mode::tension);
    // Three bonds (k_n^b = k_n, the adapter's default) in series, each with its own contact
    // spring idle in tension: k_n / 3; the first bond breaks when the force reaches R_t.
    // Measured within 1.1e-3 (peak) and 7e-4 (stiffness) for both rocks and both ends: the
    // residual dynamics of a pull over 300 periods.
    CHECK(w.peak == doctest::Approx(weakest.rt).epsilon(3e-3));
    CHECK(w.stiffness == doctest::Approx(weakest.kn / 3).epsilon(3e-3));
    CHECK(f0.peak == doctest::Approx(fresh.rt).epsilon(3e-3));
    CHECK(f0.stiffness == doctest::Approx(fresh.kn / 3).epsilon(3e-3));
    CHECK(w.peak / f0.peak == doctest::Approx(weakest.rt / fresh.rt).epsilon(5e-3));

    // Beyond the supported range: refused, naming the law.
    for (const double t_ka : {12.5, 100.0}) {
      CAPTURE(t_ka);
      try {
        (void)chain.micro(units::from_ka(t_ka));
        FAIL_CHECK("no out_of_range_error");
      } catch (const wt::out_of_range_error& e) {
        const std::string what = e.what();
        CAPTURE(what);
        CHECK(e.law().find("Eq. (4)") != std::string::npos);
        CHECK(what.find("supported range is [0, 12] ka") != std::string::npos);
        CHECK(e.time() == units::from_ka(t_ka));
      }
    }
    try {
      (void)chain.micro(units::from_ka(-1.0));
      FAIL_CHECK("no out_of_range_error");
    } catch (const wt::out_of_range_error& e) {
      CHECK(e.law().find("Eq. (1)") != std::string::npos);
      CHECK(std::string(e.what()).find("the whole chain supports [0, 12] ka") != std::string::npos);
    }
    CHECK_THROWS_AS((void)chain.micro(std::nextafter(range.hi, 2 * range.hi)),
                    wt::out_of_range_error);
  }
}
