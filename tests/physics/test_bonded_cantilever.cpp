// A cantilever of bonded discs (spheres) under a transverse tip load: static tip deflection
// and rotation against Euler-Bernoulli beam theory, delta = P L^3 / (3 E I) and
// theta = P L^2 / (2 E I), for the parallel bond (2D and 3D) and the Jiang bond (2D).
//
// A chain of n + 1 particles at spacing s, bonded with a tiny gap (the contact parts never
// engage), clamped at particle 0, loaded at particle n: a beam of length L = n s whose
// bending stiffness is the bond's moment per relative rotation k_b times the segment length:
// E I = k_b s. The discrete chain bends at the bond points (k - 1/2) s from the tip, which
// changes the deflection by -1/(4 n^2) relative; the shear springs add 3 k_b / (k_s n^2 s^2)
// (Timoshenko); both are < 0.2 % here.
#include <doctest/doctest.h>

#include <lithodem/contact/jiang_bond.hpp>
#include <lithodem/contact/parallel_bond.hpp>
#include <lithodem/core/simulation.hpp>
#include <lithodem/detect/cell_grid.hpp>
#include <lithodem/integrate/damping.hpp>

#include <cmath>
#include <numbers>
#include <string>

using namespace lithodem;

namespace {

// doctest::Approx adds an absolute slack of epsilon (its default scale is 1): every comparison
// here is relative.
inline doctest::Approx rel(double v) { return doctest::Approx(v).scale(0.0); }

constexpr double r = 1.0e-3;
constexpr int n = 20;              // bonds; slenderness L / (2 r) = 20
constexpr double gap = 1.0e-6;     // 1e-3 r
constexpr double s = 2 * r + gap;  // centre spacing

struct beam_result {
  double deflection = 0;  // tip deflection along the load (m)
  double rotation = 0;    // tip rotation magnitude (rad)
  std::size_t bonds = 0;
  std::uint64_t steps = 0;
};

// Builds, loads and relaxes the cantilever; k_b is returned through the law.
template <class Space, class Policy>
beam_result relax_cantilever(const typename Policy::template bind<Space>::params_type& p,
                             double load) {
  using scene = simulation<Space, detect::cell_grid, Policy, integrate::velocity_verlet,
                           damping::local, boundary::no_walls>;
  using vec = typename Space::vec;
  scene sim(p, damping::local{0.7});
  for (int k = 0; k <= n; ++k) sim.add_particle(vec(k * s * vec::UnitX()), r, 2700.0);
  for (int k = 0; k < n; ++k)
    REQUIRE(sim.install_bond(static_cast<particle_id>(k), static_cast<particle_id>(k + 1)));
  sim.particles().fixities()[0] = fix_all;
  sim.apply_load(static_cast<particle_id>(n), vec(-load * vec::UnitY()));
  sim.set_time_step_from_critical(0.5);
  beam_result out;
  double last = 0;
  for (int chunk = 0; chunk < 400; ++chunk) {
    sim.run(2000);
    const double y = -sim.particles().positions()[n][1];
    if (chunk > 10 && std::abs(y - last) < 1e-7 * std::abs(y)) break;
    last = y;
  }
  out.deflection = -sim.particles().positions()[n][1];
  if constexpr (Space::dim == 2) {
    out.rotation = std::abs(sim.particles().rotations()[n]);
  } else {
    out.rotation = Eigen::AngleAxis<double>(sim.particles().rotations()[n]).angle();
  }
  out.bonds = sim.bond_count();
  out.steps = sim.step_count();
  REQUIRE(sim.touching_contacts() == static_cast<std::size_t>(n));  // bonds only: contacts open
  return out;
}

// bending_stiffness: bond moment per relative rotation (N m/rad); shear_stiffness: bond shear
// force per shear displacement (N/m).
template <class Space, class Policy>
void check_against_beam_theory(const typename Policy::template bind<Space>::params_type& p,
                               double bending_stiffness, double shear_stiffness,
                               const std::string& what) {
  const double EI = bending_stiffness * s;
  const double L = n * s;
  // Load for a tip deflection of 1e-4 L: geometrically linear.
  const double P = 3 * EI * 1e-4 * L / (L * L * L);
  const auto res = relax_cantilever<Space, Policy>(p, P);
  const double d_eb = P * L * L * L / (3 * EI), t_eb = P * L * L / (2 * EI);
  MESSAGE(what << ": tip deflection / Euler-Bernoulli = " << res.deflection / d_eb
               << ", rotation / EB = " << res.rotation / t_eb << " after " << res.steps
               << " steps");
  CHECK(res.bonds == static_cast<std::size_t>(n));
  CHECK(res.deflection / d_eb == rel(1.0).epsilon(0.02));
  CHECK(res.rotation / t_eb == rel(1.0).epsilon(0.02));
  // The exact static response of the chain: rotation springs at (k - 1/2) s from the tip and
  // n shear springs carrying P.
  const double d_chain =
      P * s * s * (n * n * n / 3.0 - n / 12.0) / bending_stiffness + n * P / shear_stiffness;
  CHECK(res.deflection / d_chain == rel(1.0).epsilon(2e-4));
  CHECK(res.rotation / t_eb == rel(1.0).epsilon(2e-4));
}

contact::parallel_bond_params pb_params() {
  contact::parallel_bond_params p;
  // The contact springs never engage (the gap stays open) but count in the critical-step
  // estimate of a bonded pair: keep them below the bond's (3D: k_n_bar A = 1.6e5 N/m) so the
  // step, and the relaxation, stay bond-limited.
  p.kn = 1.0e5;
  p.ks = 4.0e4;
  p.bond_normal_stiffness = 5.0e10;
  p.bond_shear_stiffness = 2.0e10;
  p.tensile_strength = p.shear_strength = 1.0e12;  // elastic
  return p;
}

}  // namespace

TEST_CASE("cantilever of parallel-bonded discs deflects as Euler-Bernoulli predicts (2D)") {
  const auto p = pb_params();
  const double I = 2.0 / 3.0 * r * r * r;  // (2/3) R^3 per unit thickness
  check_against_beam_theory<dim2, contact::parallel_bond>(p, p.bond_normal_stiffness * I,
                                                          p.bond_shear_stiffness * 2 * r,
                                                          "parallel bond 2D");
}

TEST_CASE("cantilever of parallel-bonded spheres deflects as Euler-Bernoulli predicts (3D)") {
  const auto p = pb_params();
  const double I = std::numbers::pi * r * r * r * r / 4;
  check_against_beam_theory<dim3, contact::parallel_bond>(p, p.bond_normal_stiffness * I,
                                                          p.bond_shear_stiffness *
                                                              std::numbers::pi * r * r,
                                                          "parallel bond 3D");
}

TEST_CASE("cantilever of Jiang-bonded discs deflects as Euler-Bernoulli predicts") {
  contact::jiang_bond_params p;
  p.kn = 1.0e8;
  p.ks = 5.0e7;
  p.tensile_strength = 1.0e9;
  p.compressive_strength = 1.0e10;
  for (auto conv : {contact::rolling_angle::jiang, contact::rolling_angle::relative_rotation}) {
    p.convention = conv;
    const double B = p.bond_width_ratio * r;  // r_common = r
    const double per_rad = conv == contact::rolling_angle::jiang ? 0.5 : 1.0;
    check_against_beam_theory<dim2, contact::jiang_bond<>>(p, p.kn * B * B / 12 * per_rad, p.ks,
                                                           conv == contact::rolling_angle::jiang
                                                               ? "Jiang bond (Jiang rolling angle)"
                                                               : "Jiang bond (relative rotation)");
  }
}
