// Convergence order of every integrator, measured on problems with analytic solutions.
//
// Translation: a frictionless disc (2D) or sphere (3D) held between two parallel walls, each
// overlapping it by delta_0, oscillates harmonically about the mid-plane with
// omega = sqrt(2 k_n / m) as long as both contacts stay closed (amplitude < delta_0). Started
// off-centre (so that the first force evaluation is not zero) with an initial velocity, its
// state at T = 1.3 periods is compared with y(t) = a cos(omega t) + (v_0 / omega) sin(omega t).
// The error e = |(y - y_ex, (v - v_ex) / omega)| / delta_0 is measured for N, 2N, 4N, 8N
// steps and the order is the least-squares slope of log e against log dt.
//
// Rotation: the same disc with friction, its translation fixed, twisted about its axis: each
// wall contact's tangential spring gives a restoring torque k_s d^2 theta (d the lever arm),
// I theta'' = -2 k_s d^2 theta (no slip: the spring stays far below mu F_n). This exercises the
// incremental tangential spring in the co-rotating frame, the torque assembly and, in 3D, the
// quaternion update.
//
// Why this catches real bugs: wrong stage coefficients, a lost or stale first force
// evaluation, a half kick applied twice, or velocities and positions at different time levels
// all lower the measured order (cf. the swapped velocity-Verlet coefficients of odeint-v2#150).
#include <doctest/doctest.h>

#include <lithodem/core/simulation.hpp>
#include <lithodem/integrate/odeint.hpp>
#include <lithodem/integrate/symplectic_euler.hpp>
#include <lithodem/integrate/velocity_verlet.hpp>

#include <array>
#include <cmath>
#include <numbers>

using namespace lithodem;

namespace {

constexpr double radius = 0.01;   // m
constexpr double density = 2650;  // kg/m^3
constexpr double kn = 1e6;        // N/m
constexpr double delta0 = 1e-4;   // wall overlap at rest (m), 1 % of the radius
constexpr double periods = 1.3;   // end time in periods (not a multiple of a half period)
constexpr int base_steps = 40;    // omega dt = 0.20 on the coarsest level

template <class Space, class Integrator>
using wall_scene = simulation<Space, detect::brute_force, contact::linear, Integrator>;

// Two walls, y = 0 (normal +y) and y = H (normal -y), H = 2 (r - delta_0).
template <class Sim>
void add_clamping_walls(Sim& s) {
  using Space = typename Sim::space_type;
  using vec = typename Space::vec;
  vec up = vec::Zero();
  up[1] = 1;
  s.add_wall(boundary::wall<Space>::plane(vec::Zero(), up));
  s.add_wall(boundary::wall<Space>::plane(2 * (radius - delta0) * up, -up));
}

// Error of the translational oscillator after `steps` steps; zeta is the normal dashpot ratio.
template <class Space, class Integrator>
double translation_error(int steps, double zeta = 0.0) {
  using vec = typename Space::vec;
  contact::linear_params p;
  p.kn = kn;
  p.ks = 0;
  p.friction = 0;
  p.normal_damping = zeta;
  wall_scene<Space, Integrator> s(p);
  add_clamping_walls(s);
  const double mid = radius - delta0;
  const double m = particle_store<Space>::mass_of(radius, density);
  const double w = std::sqrt(2 * kn / m);
  const double a = 0.5 * delta0, v0 = 0.3 * delta0 * w;  // amplitude 0.58 delta_0
  vec x = vec::Zero(), v = vec::Zero();
  x[1] = mid + a;
  v[1] = v0;
  s.add_particle(x, radius, density, v);
  const double t_end = periods * 2 * std::numbers::pi / w;
  s.set_time_step(t_end / steps);
  s.run(static_cast<std::uint64_t>(steps));
  REQUIRE(s.time() == doctest::Approx(t_end).epsilon(1e-12));
  const double y = s.particles().positions()[0][1] - mid;
  const double vy = s.particles().velocities()[0][1];
  double ye = 0, ve = 0;
  if (zeta == 0) {
    ye = a * std::cos(w * t_end) + v0 / w * std::sin(w * t_end);
    ve = -a * w * std::sin(w * t_end) + v0 * std::cos(w * t_end);
  } else {
    // Two dashpots c = 2 zeta sqrt(m k_n) (m_eff = m for a wall) on the stiffness 2 k_n:
    // the damping ratio of the mode is c_total / (2 sqrt(2 k_n m)) = sqrt(2) zeta.
    const double z = std::sqrt(2.0) * zeta;
    const double wd = w * std::sqrt(1 - z * z);
    const double b = (v0 + z * w * a) / wd;
    const double e = std::exp(-z * w * t_end);
    ye = e * (a * std::cos(wd * t_end) + b * std::sin(wd * t_end));
    ve = -z * w * ye + e * wd * (-a * std::sin(wd * t_end) + b * std::cos(wd * t_end));
  }
  return std::hypot(y - ye, (vy - ve) / w) / delta0;
}

// Error of the rotational oscillator (angle and angular velocity about z) after `steps` steps.
template <class Space, class Integrator>
double rotation_error(int steps) {
  using vec = typename Space::vec;
  contact::linear_params p;
  p.kn = kn;
  p.ks = 5e5;
  p.friction = 1.0;
  wall_scene<Space, Integrator> s(p);
  add_clamping_walls(s);
  const double m = particle_store<Space>::mass_of(radius, density);
  const double inertia = particle_store<Space>::inertia_of(radius, m);
  const double d = radius - delta0;  // lever arm: centre to wall plane
  const double w = std::sqrt(2 * p.ks * d * d / inertia);
  const double theta_a = 0.01;  // rad; spring k_s d theta_a = 25 N << mu k_n delta_0 = 100 N
  typename Space::angvel w0;
  if constexpr (Space::dim == 2) {
    w0 = theta_a * w;
  } else {
    w0 = typename Space::angvel(0, 0, theta_a * w);
  }
  vec x = vec::Zero();
  x[1] = d;
  s.add_particle(x, radius, density, vec::Zero(), w0);
  s.particles().fixities()[0] = fix_translation;
  const double t_end = periods * 2 * std::numbers::pi / w;
  s.set_time_step(t_end / steps);
  s.run(static_cast<std::uint64_t>(steps));
  double theta = 0, omega = 0;
  if constexpr (Space::dim == 2) {
    theta = s.particles().rotations()[0];
    omega = s.particles().omegas()[0];
  } else {
    const auto q = s.particles().rotations()[0];
    theta = 2 * std::atan2(q.z(), q.w());
    omega = s.particles().omegas()[0][2];
  }
  const double th_e = theta_a * std::sin(w * t_end), om_e = theta_a * w * std::cos(w * t_end);
  return std::hypot(theta - th_e, (omega - om_e) / w) / theta_a;
}

struct convergence {
  std::array<double, 4> error{};
  double order = 0;  // least-squares slope of log2(e) against -log2(dt)
};

template <class ErrorOf>
convergence measure(ErrorOf&& error_of) {
  convergence c;
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (int k = 0; k < 4; ++k) {
    c.error[k] = error_of(base_steps << k);
    const double x = k, y = -std::log2(c.error[k]);
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
  }
  c.order = (4 * sxy - sx * sy) / (4 * sxx - sx * sx);
  return c;
}

void check_order(const convergence& c, double nominal, double coarse_error_bound) {
  CAPTURE(c.error[0]);
  CAPTURE(c.error[1]);
  CAPTURE(c.error[2]);
  CAPTURE(c.error[3]);
  CAPTURE(c.order);
  CHECK(std::abs(c.order - nominal) <= 0.3);
  // The error constant is sane too (a right order with a huge constant is still a bug).
  CHECK(c.error[0] < coarse_error_bound);
}

}  // namespace

// Coarse-level error bounds are about twice the values measured with the present code
// (omega dt = 0.2): velocity_verlet 6.7e-3, symplectic_euler 6.1e-2, odeint_euler 0.73,
// odeint_rk4 6.9e-5, odeint_cash_karp54 2.4e-7.
TEST_CASE_TEMPLATE("translational convergence order matches the nominal order", Space, dim2, dim3) {
  using namespace integrate;
  SUBCASE("velocity_verlet: 2") {
    check_order(measure([](int n) { return translation_error<Space, velocity_verlet>(n); }),
                velocity_verlet::order, 1.5e-2);
  }
  SUBCASE("symplectic_euler: 1") {
    check_order(measure([](int n) { return translation_error<Space, symplectic_euler>(n); }),
                symplectic_euler::order, 0.12);
  }
  SUBCASE("odeint_euler: 1") {
    check_order(measure([](int n) { return translation_error<Space, odeint_euler>(n); }),
                odeint_euler::order, 1.5);
  }
  SUBCASE("odeint_rk4: 4") {
    check_order(measure([](int n) { return translation_error<Space, odeint_rk4>(n); }),
                odeint_rk4::order, 1.5e-4);
  }
  SUBCASE("odeint_cash_karp54: 5") {
    check_order(measure([](int n) { return translation_error<Space, odeint_cash_karp54>(n); }),
                odeint_cash_karp54::order, 5e-7);
  }
}

TEST_CASE("velocity-dependent forces: the odeint steppers keep their order, Verlet drops to 1") {
  // A normal dashpot (zeta = 0.1) makes the force depend on the velocity. The odeint stages
  // evaluate it at the stage velocity: full order. Velocity Verlet evaluates F(t + dt) with
  // the half-step velocity v(t + dt/2) (as LAMMPS fix nve/sphere does), an O(dt) lag of the
  // dashpot: the scheme is first order whenever dashpots or local damping act. This test pins
  // the documented behaviour (docs/integrators.md); improve the scheme, then update both.
  using namespace integrate;
  const auto rk4 = measure([](int n) { return translation_error<dim2, odeint_rk4>(n, 0.1); });
  check_order(rk4, 4, 5e-5);
  const auto vv = measure([](int n) { return translation_error<dim2, velocity_verlet>(n, 0.1); });
  check_order(vv, 1, 5e-2);
}

TEST_CASE_TEMPLATE("rotational convergence: velocity Verlet is second order with a tangential "
                   "spring in the co-rotating frame",
                   Space, dim2, dim3) {
  using namespace integrate;
  // Measured: 1.35e-2, 3.38e-3, 8.44e-4, 2.11e-4 (2D and 3D alike).
  check_order(measure([](int n) { return rotation_error<Space, velocity_verlet>(n); }), 2, 3e-2);
  check_order(measure([](int n) { return rotation_error<Space, symplectic_euler>(n); }), 1, 0.2);
}

TEST_CASE("odeint steppers integrate incremental spring history at first order") {
  // Stage evaluations do not commit contact history: a stage sees the committed spring plus
  // k_s v_stage (t_stage - t_0), and the step commits the spring once, from the final
  // velocity. The tangential spring is therefore integrated at first order whatever the
  // stepper; the rotational oscillator, driven only by that spring, converges at order 1
  // (docs/integrators.md). Pinned here so that the documentation stays true.
  using namespace integrate;
  const auto rk4 = measure([](int n) { return rotation_error<dim2, odeint_rk4>(n); });
  check_order(rk4, 1, 0.5);
  const auto ck = measure([](int n) { return rotation_error<dim2, odeint_cash_karp54>(n); });
  check_order(ck, 1, 0.5);
}

TEST_CASE("odeint: one step commits the spring once, from the final velocity") {
  // The rotational oscillator from rest angle 0 with spin w0: after one step of rk4 the wall
  // contact's committed spring is exactly k_s dt (d w_1) (the tangential velocity of the
  // contact point at the end of the step, d w_1, over dt), not a sum over the four stages.
  using vec = dim2::vec;
  contact::linear_params p;
  p.kn = kn;
  p.ks = 5e5;
  p.friction = 1.0;
  wall_scene<dim2, integrate::odeint_rk4> s(p);
  add_clamping_walls(s);
  const double d = radius - delta0;
  s.add_particle(vec(0, d), radius, density, vec::Zero(), 10.0);
  s.particles().fixities()[0] = fix_translation;
  const double dt = 1e-5;
  s.set_time_step(dt);
  s.step();
  const double w1 = s.particles().omegas()[0];
  REQUIRE(w1 < 10.0);  // the springs did brake the spin
  REQUIRE(s.wall_contacts().size() == 2);
  for (std::size_t c = 0; c < 2; ++c) {
    // Bottom wall: n = -y, t = z x n = +x, contact point velocity w d (+x), v_rel = -w d t:
    // spring = -k_s dt v_s = +k_s dt d w_1. The top wall gives the same by symmetry.
    CHECK(s.wall_contacts().state(c).shear == doctest::Approx(p.ks * dt * d * w1).epsilon(1e-12));
  }
}

TEST_CASE("odeint steppers follow a scene whose particle count changes between steps") {
  // Regression: odeint's default initially_resizer sized the stepper buffers at the first
  // step only; particles added later overran them (heap-buffer-overflow under ASan).
  using vec = dim2::vec;
  simulation<dim2, detect::brute_force, contact::linear, integrate::odeint_rk4> s;
  s.add_particle(vec(0, 0), 0.01, 2650, vec(1, 0));
  s.set_time_step(1e-5);
  s.run(3);
  for (int k = 0; k < 40; ++k) s.add_particle(vec(0.1 + 0.03 * k, 0), 0.01, 2650, vec(0, 1));
  s.run(10);
  CHECK(s.particles().positions()[0][0] == doctest::Approx(13e-5).epsilon(1e-12));
  CHECK(s.particles().positions().back()[1] == doctest::Approx(10e-5).epsilon(1e-12));
  s.remove_particles([](slot_index slot) { return slot % 2 == 1; });
  s.run(10);
  CHECK(s.particles().positions()[0][0] == doctest::Approx(23e-5).epsilon(1e-12));
  CHECK(s.particles().positions().back()[1] == doctest::Approx(20e-5).epsilon(1e-12));
}
