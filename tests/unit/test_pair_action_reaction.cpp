// Sign conventions of the pair forces and torques (contact/pair.hpp): for an isolated pair the
// contact force on j and on i are opposite, and the torques balance the moment of the force
// pair, sum_k (T_k + x_k x F_k) = 0, because both forces act at the same contact point
// (x_i + l_i n = x_j - l_j n since l_i + l_j = distance) and the pure moments are opposite.
// Velocity Verlet then conserves the total linear and angular momentum exactly (the kicks
// add sum F = 0 and sum (T + x x F) = 0; the drift keeps x x m v and I omega). Any sign slip
// in apply_pair, the lever arms or the law's moment breaks these identities at O(1).
#include <doctest/doctest.h>

#include <lithodem/contact/linear.hpp>
#include <lithodem/core/simulation.hpp>
#include <lithodem/detect/brute_force.hpp>

#include <algorithm>
#include <cmath>

using namespace lithodem;

namespace {

template <class Space>
using pair_scene =
    simulation<Space, detect::brute_force, contact::linear_rolling, integrate::velocity_verlet,
               integrate::no_damping, boundary::no_walls>;

// Angular momentum about the origin (scalar about z in 2D).
template <class Space>
typename Space::angvel angular_momentum(const pair_scene<Space>& sim) {
  const auto& p = sim.particles();
  auto l = geom::zero_angvel<Space>();
  for (std::size_t s = 0; s < p.size(); ++s) {
    const typename Space::vec momentum = p.masses()[s] * p.velocities()[s];
    l += geom::cross<Space>(p.positions()[s], momentum) + p.inertias()[s] * p.omegas()[s];
  }
  return l;
}

template <class A>
double norm_of(const A& a) {
  if constexpr (std::is_arithmetic_v<A>) {
    return std::abs(a);
  } else {
    return a.norm();
  }
}

template <class Space>
void check_isolated_pair(const typename Space::vec& xi, const typename Space::vec& xj,
                         const typename Space::vec& vi, const typename Space::vec& vj,
                         const typename Space::angvel& wi, const typename Space::angvel& wj) {
  using vec = typename Space::vec;
  contact::linear_rolling_params p;
  p.kn = 1.0e6;
  p.ks = 4.0e5;
  p.friction = 0.3;
  p.normal_damping = 0.2;
  p.tangential_damping = 0.2;
  p.rolling_coefficient = 0.5;
  pair_scene<Space> sim(p);
  const double ri = 0.01, rj = 0.015;
  sim.add_particle(xi, ri, 2650.0, vi, wi);
  sim.add_particle(xj, rj, 2650.0, vj, wj);
  sim.set_time_step_from_critical(0.05);  // some 30-100 steps of contact
  const vec p0 = sim.particles().masses()[0] * vi + sim.particles().masses()[1] * vj;
  const auto l0 = angular_momentum<Space>(sim);
  double max_shear = 0, max_roll = 0, max_f = 0;
  bool separated_after_contact = false;
  int contact_steps = 0;
  for (int k = 0; k < 20000 && !separated_after_contact; ++k) {
    sim.step();
    const auto& x = sim.particles().positions();
    const auto& f = sim.particles().forces();
    const auto& t = sim.particles().torques();
    const double fscale = std::max(f[0].norm(), f[1].norm());
    if (fscale == 0) {
      separated_after_contact = max_f > 0;
      continue;
    }
    max_f = std::max(max_f, fscale);
    ++contact_steps;
    CHECK((f[0] + f[1]).norm() <= 1e-12 * fscale);
    const typename Space::angvel balance =
        t[0] + t[1] + geom::cross<Space>(x[0], f[0]) + geom::cross<Space>(x[1], f[1]);
    const double tscale = fscale * (x[0].norm() + x[1].norm());
    CHECK(norm_of(balance) <= 1e-12 * tscale);
    const auto& st = sim.contacts().state(0);
    max_shear = std::max(max_shear, norm_of(st.shear));
    max_roll = std::max(max_roll, norm_of(st.rolling));
  }
  REQUIRE(separated_after_contact);
  CAPTURE(contact_steps);
  // The collision exercised every part of the law.
  CHECK(max_shear > 0.01 * max_f);
  CHECK(max_roll > 0);
  CHECK(sim.energy().kinetic_rotation > 0);
  const auto& ps = sim.particles();
  const vec p1 = ps.masses()[0] * ps.velocities()[0] + ps.masses()[1] * ps.velocities()[1];
  CHECK((p1 - p0).norm() <= 1e-12 * p0.norm());
  const auto l1 = angular_momentum<Space>(sim);
  // Scale: |x| m |v| of the pair.
  const double lscale =
      (xi.norm() + xj.norm()) * (ps.masses()[0] * vi.norm() + ps.masses()[1] * vj.norm());
  CAPTURE(norm_of(l1 - l0) / lscale);
  CHECK(norm_of(l1 - l0) <= 1e-12 * lscale);
}

}  // namespace

TEST_CASE("isolated disc pair with friction and rolling: forces cancel, angular momentum is kept") {
  using vec = dim2::vec;
  // Oblique impacts with spins of both signs (sliding, sticking, rolling moment), the pair
  // placed away from the origin: the balance of moments must hold about any point.
  check_isolated_pair<dim2>(vec(0.1, -0.05), vec(0.126, -0.041), vec(0.3, 0.05), vec(-0.2, 0.0),
                            40.0, -25.0);
  check_isolated_pair<dim2>(vec(-0.03, 0.2), vec(-0.05, 0.216), vec(-0.1, 0.25), vec(0.15, -0.2),
                            -10.0, 60.0);
}

TEST_CASE("isolated sphere pair with friction and rolling: forces cancel, angular momentum is "
          "kept") {
  using vec = dim3::vec;
  check_isolated_pair<dim3>(vec(0.05, 0.1, -0.07), vec(0.07, 0.11, -0.059), vec(0.3, 0.05, 0.0),
                            vec(-0.2, 0.0, -0.1), vec(10.0, -20.0, 30.0), vec(-15.0, 5.0, 25.0));
}
