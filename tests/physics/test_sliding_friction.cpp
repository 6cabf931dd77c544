// Coulomb friction of contact::linear on a disc (and a sphere) sliding on a horizontal wall
// under gravity.
//
// (1) Rotation fixed: the friction force mu m g decelerates the disc uniformly; it stops after
//     d = v0^2 / (2 mu g) at t = v0 / (mu g).
// (2) Rotation free: the friction force also spins the disc up, I alpha = mu m g r. The slip
//     velocity v + omega r (contact point, 2D counter-clockwise omega; v - omega_y r in 3D)
//     falls at mu g (1 + m r^2 / I) until it vanishes, then the disc rolls without slip (no
//     rolling resistance, no friction needed):
//       disc,   I = m r^2/2:  t* = v0 / (3 mu g),    v* = 2/3 v0;
//       sphere, I = 2 m r^2/5: t* = 2 v0 / (7 mu g), v* = 5/7 v0.
//     A wrong torque sign spins the disc the wrong way and it never rolls; a wrong lever or
//     inertia changes t* and v*.
//
// The disc starts at its equilibrium overlap m g / k_n, so the normal force is m g from the
// first step (no bounce). Errors of the set-up: the first half step is taken without friction
// (the initial force evaluation has no tangential history): the stop comes about one step
// late, 1e-3 of d for the disc here and 1e-4 for the sphere (smaller step); the lever is
// r - m g / k_n instead of r (m g / (k_n r) = 8e-4);
// the tangential spring takes mu m g / k_s = 5e-6 m to load. All far below the tolerances.
#include <doctest/doctest.h>

#include <lithodem/boundary/wall.hpp>
#include <lithodem/contact/linear.hpp>
#include <lithodem/core/simulation.hpp>
#include <lithodem/detect/brute_force.hpp>

#include <cmath>
#include <cstdint>

using namespace lithodem;

namespace {

constexpr double radius = 0.01;   // m
constexpr double density = 2650;  // kg/m^3
constexpr double g = 9.81;        // m/s^2
constexpr double mu = 0.3;
constexpr double v0 = 0.5;    // m/s
constexpr double kn = 1.0e6;  // N/m; overlap m g / k_n = 8e-6 m (2D)

template <class Space>
struct slider {
  using scene = simulation<Space, detect::brute_force, contact::linear>;
  using vec = typename Space::vec;
  static constexpr int up = Space::dim - 1;

  scene sim;
  double mass = 0;

  // A particle on the wall "up = 0", at rest vertically at its equilibrium overlap, moving
  // along +x at v0. zeta_s: tangential dashpot (inactive while sliding).
  explicit slider(bool rotation_fixed, double zeta_s = 0) : sim(params(zeta_s)) {
    sim.add_wall(boundary::wall<Space>::plane(vec::Zero(), vec(vec::Unit(up))));
    mass = particle_store<Space>::mass_of(radius, density);
    vec x = vec::Zero();
    x[up] = radius - mass * g / kn;
    sim.add_particle(x, radius, density, vec(v0 * vec::UnitX()));
    if (rotation_fixed) sim.particles().fixities()[0] = fix_rotation;
    vec grav = vec::Zero();
    grav[up] = -g;
    sim.set_gravity(grav);
    sim.set_time_step_from_critical(0.1);
  }

  static contact::linear_params params(double zeta_s) {
    contact::linear_params p;
    p.kn = kn;
    p.ks = 0.5 * kn;
    p.friction = mu;
    p.tangential_damping = zeta_s;
    return p;
  }

  double x() const { return sim.particles().positions()[0][0]; }
  double v() const { return sim.particles().velocities()[0][0]; }
  // Velocity of the contact point along x: v + omega x (-l e_up), l = distance to the wall.
  double slip() const {
    const double l = sim.particles().positions()[0][up];
    const auto& w = sim.particles().omegas()[0];
    if constexpr (Space::dim == 2) {
      return v() + w * l;
    } else {
      return v() - w[1] * l;
    }
  }
};

template <class Space>
void check_stopping_distance() {
  slider<Space> s(true);
  const double d = v0 * v0 / (2 * mu * g);
  const double t_stop = v0 / (mu * g);
  const double x0 = s.x();
  // Stepping until the velocity first reaches zero; the discrete deceleration is uniform, so
  // the crossing is interpolated linearly within the last step.
  double t_prev = 0, v_prev = s.v(), x_prev = x0;
  double x_stop = -1, t_at = -1;
  while (s.sim.time() < 2 * t_stop) {
    s.sim.step();
    if (s.v() <= 0) {
      const double f = v_prev / (v_prev - s.v());
      x_stop = x_prev + f * (s.x() - x_prev);
      t_at = t_prev + f * (s.sim.time() - t_prev);
      break;
    }
    t_prev = s.sim.time();
    v_prev = s.v();
    x_prev = s.x();
  }
  REQUIRE(x_stop > 0);
  CAPTURE(Space::dim);
  CAPTURE(x_stop - x0);
  CAPTURE(d);
  CHECK(std::abs((x_stop - x0) / d - 1) < 0.01);  // the 1 %
  CHECK(std::abs(t_at / t_stop - 1) < 0.01);
  // It stays stopped: the tangential spring holds it (elastic rebound ~ mu m g / k_s).
  const double x_end = s.x();
  s.sim.run(2000);
  CHECK(std::abs(s.x() - x_end) < 1e-3 * d);
  CHECK(s.sim.energy().friction_dissipation >= 0);
}

// Free particle: slip phase, then rolling. inertia_ratio = I / (m r^2).
template <class Space>
void check_slide_then_roll(double inertia_ratio) {
  // A tangential dashpot damps the elastic oscillation of the stuck contact after the
  // transition (it is inactive while the disc slides, so the sliding phase is pure Coulomb).
  slider<Space> s(false, 0.5);
  const double k = 1 + 1 / inertia_ratio;
  const double t_star = v0 / (k * mu * g);
  const double v_star = v0 / (1 + inertia_ratio);
  double t_prev = 0, s_prev = s.slip(), t_roll = -1;
  while (s.sim.time() < 2 * t_star) {
    s.sim.step();
    if (s.slip() <= 0) {
      t_roll = t_prev + s_prev / (s_prev - s.slip()) * (s.sim.time() - t_prev);
      break;
    }
    t_prev = s.sim.time();
    s_prev = s.slip();
  }
  REQUIRE(t_roll > 0);
  // Rolling velocity: averaged over [2 t*, 3 t*], long after the stick transient.
  while (s.sim.time() < 2 * t_star) s.sim.step();
  double sum = 0, slip_max = 0;
  std::uint64_t n = 0;
  while (s.sim.time() < 3 * t_star) {
    s.sim.step();
    sum += s.v();
    slip_max = std::max(slip_max, std::abs(s.slip()));
    ++n;
  }
  const double v_roll = sum / static_cast<double>(n);
  CAPTURE(Space::dim);
  CAPTURE(t_roll);
  CAPTURE(t_star);
  CAPTURE(v_roll);
  CAPTURE(v_star);
  CHECK(std::abs(t_roll / t_star - 1) < 0.01);
  CHECK(std::abs(v_roll / v_star - 1) < 0.005);
  CHECK(slip_max < 1e-3 * v_star);  // rolling without slip
}

}  // namespace

TEST_CASE("rotation-fixed disc sliding on a wall stops at v0^2 / (2 mu g)") {
  check_stopping_distance<dim2>();
}

TEST_CASE("rotation-fixed sphere sliding on a wall stops at v0^2 / (2 mu g)") {
  check_stopping_distance<dim3>();
}

TEST_CASE("free disc slides, then rolls at 2/3 v0 from t* = v0 / (3 mu g)") {
  check_slide_then_roll<dim2>(0.5);
}

TEST_CASE("free sphere slides, then rolls at 5/7 v0 from t* = 2 v0 / (7 mu g)") {
  check_slide_then_roll<dim3>(0.4);
}
