// Stability at the extremes of run length: the energy balance of a long, bonded, damped,
// gravity-loaded and driven run.
//
// A 4 x 4 block of Jiang-bonded discs sits on a floor that is shaken up and down (a wall whose
// velocity is reversed every 250 steps: a triangle wave of 1e-2 r amplitude), under gravity,
// with normal and tangential dashpots (zeta = 0.1) and local damping (alpha = 0.05): every
// term of the ledger is active for 1e5 steps (kinetic, contact and bond strain energy,
// dashpot and damping dissipation, wall and gravity work).
//
// The bound and why. Velocity Verlet evaluates the dashpot and local-damping forces with the
// half-step velocity, an O(dt) lag: the dissipation they book is off by a relative
// O(zeta omega dt) (docs/integrators.md), and every contact that opens or closes adds an
// O((omega dt)^2) error. Both are integration errors of what happens, not a leak: in a driven
// steady state the dissipated energy and the error grow together, so the relative residual
// (residual / largest term) tends to a constant. The checks, at safety 0.2: below 2e-2 all
// along and 1e-2 at the end (measured 1.2e-2 early, 4.8e-3 at the end), no larger in the
// second half than in the first, and falling with the step (0.23 x at half the step): an
// integration error, not a leak. The block bounces on the floor (the floor's reversals are
// impulsive), so contact events dominate.
#include <doctest/doctest.h>

#include <lithodem/contact/jiang_bond.hpp>
#include <lithodem/core/simulation.hpp>
#include <lithodem/detect/cell_grid.hpp>
#include <lithodem/integrate/damping.hpp>

#include <algorithm>
#include <cmath>

using namespace lithodem;
using vec = dim2::vec;

namespace {

struct long_run {
  double worst_first = 0, worst_second = 0;  // max |relative residual| over each half
  double final_residual = 0;                 // relative residual at the end
  // Residual gained per joule of work put in, over the first and the second half: a leak (or
  // an error growing with time) would make the second much larger than the first.
  double rate_first = 0, rate_second = 0;
  energy_ledger e;
  std::size_t bonds = 0, events = 0;
};

long_run shaken_block(double safety, std::uint64_t steps) {
  constexpr double r = 1e-3, g = 9.81;
  contact::jiang_bond_params p;
  p.kn = 1e7;
  p.ks = 5e6;
  p.normal_damping = 0.1;
  p.tangential_damping = 0.1;
  p.tensile_strength = 1e6;  // strong: the block stays bonded
  p.compressive_strength = 1e7;
  simulation<dim2, detect::cell_grid, contact::jiang_bond<>, integrate::velocity_verlet,
             damping::local>
      s(p, damping::local{0.05});
  s.add_wall(boundary::wall<dim2>::plane(vec(0, 0), vec(0, 1)));
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) s.add_particle(vec((2 * i + 1) * r, (2 * j + 1) * r), r, 2700);
  long_run out;
  out.bonds = s.install_bonds();
  s.set_gravity(vec(0, -g));
  const double dt = s.set_time_step_from_critical(safety);
  // Triangle wave of the floor: +-V for `half_period` steps each, amplitude 1e-2 r, the same
  // physical period whatever dt.
  const auto half_period = static_cast<std::uint64_t>(std::llround(250 * 0.2 / safety));
  const double V = 1e-2 * r / (half_period * dt);
  s.wall(0).velocity = vec(0, V);
  s.enable_energy_ledger();
  energy_ledger half;
  for (std::uint64_t k = 0; k < steps; ++k) {
    if (k % half_period == 0) s.wall(0).velocity = vec(0, (k / half_period) % 2 == 0 ? V : -V);
    s.step();
    if (k % 100 == 99) {
      double& worst = k < steps / 2 ? out.worst_first : out.worst_second;
      worst = std::max(worst, std::abs(s.energy().relative_residual()));
    }
    if (k + 1 == steps / 2) half = s.energy();
  }
  out.e = s.energy();
  out.final_residual = out.e.relative_residual();
  out.rate_first = half.residual() / half.input();
  out.rate_second = (out.e.residual() - half.residual()) / (out.e.input() - half.input());
  out.events = s.events().size();
  return out;
}

}  // namespace

TEST_CASE("a long bonded, damped, gravity-loaded, driven run: the energy residual stays bounded") {
  const long_run a = shaken_block(0.2, 100000);
  CAPTURE(a.worst_first);
  CAPTURE(a.worst_second);
  CAPTURE(a.final_residual);
  // Everything is active and nothing broke.
  CHECK(a.bonds == 24);
  CHECK(a.events == 0);
  CHECK(a.e.wall_work > 0);
  CHECK(a.e.body_force_work != 0);
  CHECK(a.e.dashpot_dissipation > 0.01 * a.e.wall_work);
  CHECK(a.e.damping_dissipation > 0.01 * a.e.wall_work);
  CHECK(a.e.elastic_bond > 0);
  // Bounded (measured: 1.2e-2 at worst, early, when every term is still small; 4.8e-3 at the
  // end), and not growing: the second half is no worse than the first, relative to the terms
  // (measured 5.6e-3 against 1.2e-2) and per joule put in (measured 7.9e-3 against 2.4e-3:
  // the same order, set by the few impacts of a bouncing block; the relative residual wanders
  // about -5e-3 over the second half instead of growing).
  CAPTURE(a.rate_first);
  CAPTURE(a.rate_second);
  CHECK(a.worst_first < 2e-2);
  CHECK(a.worst_second < 1e-2);
  CHECK(a.worst_second <= a.worst_first);
  CHECK(std::abs(a.final_residual) < 1e-2);
  CHECK(std::abs(a.rate_second) < 2e-2);
  // An integration error: it falls with dt (the same physical time at half the step; measured
  // 0.23 x, between first and second order: dashpot lag and contact events).
  const long_run b = shaken_block(0.1, 200000);
  CAPTURE(b.final_residual);
  CHECK(std::abs(b.final_residual) < 0.7 * std::abs(a.final_residual));
}
