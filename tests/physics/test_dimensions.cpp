// One scene, four spaces: 2D and 3D, double and float, run through the same code (one test
// template instantiated for dim2, dim3, dim2f, dim3f).
//
// Gravity settling onto a wall: a single particle (radius r_1) and a column of two equal
// particles (radius r_2) come to rest on the floor y = 0. Static equilibrium of the linear
// contact (F_n = k_n delta) gives the overlaps
//   single on the floor:          delta = m_1 g / k_n
//   column, lower on the floor:   delta = 2 m_2 g / k_n
//   column, upper on the lower:   delta = m_2 g / k_n
// with m = rho pi r^2 (2D, per metre of thickness) or rho 4/3 pi r^3 (3D); the floor carries
// the total weight. Dashpots and local damping remove the motion and do not change the
// equilibrium. Tolerances (relative): 1e-9 in double (measured: 5e-14 after 4000 steps, the
// decay of the motion being complete); 5e-4 in float, where the centres (about 5 mm) are
// resolved to about 5e-10 m, i.e. 2e-5 of the overlaps (measured: up to 4e-5).
#include <doctest/doctest.h>

#include <lithodem/core/simulation.hpp>
#include <lithodem/detect/cell_grid.hpp>

#include <cmath>
#include <numbers>
#include <type_traits>

using namespace lithodem;

namespace {

template <class Space>
constexpr double tolerance() {
  return std::is_same_v<typename Space::scalar, double> ? 1e-9 : 5e-4;
}

}  // namespace

TEST_CASE_TEMPLATE("gravity settling gives the analytic overlaps m g / k_n", Space, dim2, dim3,
                   dim2f, dim3f) {
  using S = typename Space::scalar;
  using vec = typename Space::vec;
  constexpr int D = Space::dim;
  const double g = 9.81, rho = 2650, r1 = 6e-3, r2 = 4e-3;
  const double m1 = particle_store<Space>::mass_of(S(r1), S(rho));
  const double m2 = particle_store<Space>::mass_of(S(r2), S(rho));
  CHECK(m1 == doctest::Approx(D == 2 ? rho * std::numbers::pi * r1 * r1
                                     : rho * 4.0 / 3.0 * std::numbers::pi * r1 * r1 * r1)
                  .epsilon(1e-6));
  // Stiffness for an overlap of 1 % of r_1 under the single particle's weight.
  contact::linear_params p;
  p.kn = m1 * g / (0.01 * r1);
  p.ks = 0.5 * p.kn;
  p.friction = 0.5;
  p.normal_damping = 0.3;
  p.tangential_damping = 0.3;
  simulation<Space, detect::cell_grid, contact::linear, integrate::velocity_verlet, damping::local>
      s(p, damping::local{0.3});
  vec up = vec::Zero();
  up[1] = 1;
  const std::size_t floor = s.add_wall(boundary::wall<Space>::plane(vec::Zero(), up));
  s.wall(floor).area = S(0.1);
  // Released just touching (no initial overlap): settling is the overlap build-up only.
  vec x1 = vec::Zero(), x2 = vec::Zero(), x3 = vec::Zero();
  x1[0] = S(0.02);
  x1[1] = S(r1);
  x2[0] = x3[0] = S(0.05);
  x2[1] = S(r2);
  x3[1] = S(3 * r2);
  const auto single = s.add_particle(x1, S(r1), S(rho));
  const auto lower = s.add_particle(x2, S(r2), S(rho));
  const auto upper = s.add_particle(x3, S(r2), S(rho));
  vec gv = vec::Zero();
  gv[1] = S(-g);
  s.set_gravity(gv);
  s.set_time_step_from_critical(S(0.5));
  s.run(4000);

  const auto& x = s.particles().positions();
  const auto y = [&](particle_id id) {
    return static_cast<double>(x[s.particles().slot_of(id)][1]);
  };
  const double kn = p.kn;
  CHECK(r1 - y(single) == doctest::Approx(m1 * g / kn).epsilon(tolerance<Space>()));
  CHECK(r2 - y(lower) == doctest::Approx(2 * m2 * g / kn).epsilon(tolerance<Space>()));
  CHECK(2 * r2 - (y(upper) - y(lower)) == doctest::Approx(m2 * g / kn).epsilon(tolerance<Space>()));
  // The floor carries the total weight: force on the wall downwards, stress = weight / area.
  const double weight = (m1 + 2 * m2) * g;
  CHECK(static_cast<double>(s.wall(floor).force[1]) ==
        doctest::Approx(-weight).epsilon(tolerance<Space>()));
  CHECK(static_cast<double>(s.wall(floor).stress()) ==
        doctest::Approx(weight / 0.1).epsilon(tolerance<Space>()));
  CHECK(s.wall(floor).contacts == 2);
  CHECK(s.touching_contacts() == 1);
  // At rest: the column stayed a column (no spurious lateral force in any space).
  CHECK(static_cast<double>(x[s.particles().slot_of(upper)][0]) ==
        doctest::Approx(0.05).epsilon(1e-9));
  for (const auto& v : s.particles().velocities()) CHECK(static_cast<double>(v.norm()) < 1e-6);
}
