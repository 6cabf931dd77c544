// Rolling resistance of contact::linear_rolling (Jiang, Yu & Harris 2005; equations in
// contact/linear.hpp; the reasoning in docs/reconstructions.md, 'Rolling resistance').
//
// 2D: contact width B = beta r_common, r_common = 2 r_i r_j / (r_i + r_j) (2 r for a wall),
//     rolling stiffness per radian of the rolling angle k_n B^2 / 12, limit M* = F_n B / 6.
//     Rolling angle: rolling_angle::jiang is half the relative rotation (omega_j - omega_i) dt,
//     rolling_angle::relative_rotation the relative rotation itself, so per radian of relative
//     rotation the stiffness is k_n B^2 / 24 (jiang) or k_n B^2 / 12.
// 3D: the circular-contact analogues k_n B^2 / 16 and M* = F_n B / 8, on the bending part of
//     the relative rotation only (no twisting resistance).
#include <doctest/doctest.h>

#include <lithodem/boundary/wall.hpp>
#include <lithodem/contact/linear.hpp>
#include <lithodem/core/simulation.hpp>
#include <lithodem/detect/brute_force.hpp>

#include <cmath>
#include <cstdint>
#include <numbers>

using namespace lithodem;

namespace {

constexpr double density = 2650;  // kg/m^3

// Rolling moment on j of the single particle-particle contact (from the contact state: what
// the engine applies as the pure moment).
template <class Scene>
auto rolling_moment(const Scene& sim) {
  REQUIRE(sim.contacts().size() == 1);
  return sim.contacts().state(0).rolling;
}

// Two particles of radii ri (at the origin) and rj (along +x), overlapping by `overlap`, with
// every degree of freedom prescribed: the normal force is k_n overlap throughout, and the
// test sets the angular velocities.
template <class Space>
struct pressed_pair {
  using scene = simulation<Space, detect::brute_force, contact::linear_rolling,
                           integrate::velocity_verlet, integrate::no_damping, boundary::no_walls>;
  using vec = typename Space::vec;
  scene sim;
  pressed_pair(const contact::linear_rolling_params& p, double ri, double rj, double overlap,
               double dt)
      : sim(p) {
    sim.add_particle(vec::Zero(), ri, density);
    sim.add_particle(vec((ri + rj - overlap) * vec::UnitX()), rj, density);
    for (auto& f : sim.particles().fixities()) f = fix_all;
    sim.set_time_step(dt);
  }
};

contact::linear_rolling_params frictionless(double beta, contact::rolling_angle conv) {
  contact::linear_rolling_params p;
  p.kn = 1.0e7;
  p.ks = 0;
  p.friction = 0;  // no tangential force: the torques are the rolling moment alone
  p.rolling_coefficient = beta;
  p.convention = conv;
  return p;
}

}  // namespace

TEST_CASE("rolling moment: elastic slope k_n B^2/12 (x 1/2 for jiang) and plateau F_n B/6 (2D)") {
  const double ri = 0.01, rj = 0.02, overlap = 1.0e-5, beta = 0.5, omega = 1.0, dt = 1.0e-5;
  for (const auto conv :
       {contact::rolling_angle::jiang, contact::rolling_angle::relative_rotation}) {
    CAPTURE(static_cast<int>(conv));
    pressed_pair<dim2> rig(frictionless(beta, conv), ri, rj, overlap, dt);
    auto& sim = rig.sim;
    sim.particles().omegas()[1] = omega;  // j turns counter-clockwise at a constant rate
    const double kn = 1.0e7;
    const double fn = kn * overlap;
    const double b = beta * 2 * ri * rj / (ri + rj);
    const double factor = conv == contact::rolling_angle::jiang ? 0.5 : 1.0;
    const double kr = kn * b * b / 12 * factor;  // per radian of relative rotation
    const double m_star = fn * b / 6;
    const double theta_star = m_star / kr;  // relative rotation at which the moment saturates
    CHECK(sim.law().rolling_stiffness(sim.geometry(0, 1)) == doctest::Approx(kr).epsilon(1e-12));
    // Elastic branch: sample at half the threshold rotation.
    const auto n_half = static_cast<std::uint64_t>(0.5 * theta_star / (omega * dt));
    sim.run(n_half);
    const double theta = omega * static_cast<double>(n_half) * dt;
    const double m_el = rolling_moment(sim);
    CAPTURE(m_el);
    CHECK(m_el < 0);  // resists the rotation of j
    CHECK(std::abs(-m_el / (kr * theta) - 1) < 5e-3);
    // The engine applies it as equal and opposite pure moments (no tangential force here).
    CHECK(sim.particles().torques()[1] == doctest::Approx(m_el).epsilon(1e-12));
    CHECK(sim.particles().torques()[0] == doctest::Approx(-m_el).epsilon(1e-12));
    // Plateau: at three times the threshold.
    sim.run(5 * n_half);
    const double m_pl = rolling_moment(sim);
    CAPTURE(m_pl);
    CAPTURE(m_star);
    CHECK(std::abs(-m_pl / m_star - 1) < 5e-3);
    // Reversing the rotation unloads elastically from the cap (the stored moment was capped,
    // not the rotation): after a relative rotation of -theta_star the moment is back to zero.
    sim.particles().omegas()[1] = -omega;
    sim.run(static_cast<std::uint64_t>(std::round(theta_star / (omega * dt))));
    CHECK(std::abs(rolling_moment(sim)) < 0.01 * m_star);
  }
}

TEST_CASE("disc on an incline: at rest below the critical angle tan(theta_c) = beta/3, rolls "
          "above") {
  // Static equilibrium on an incline of angle theta: the friction force m g sin(theta) at the
  // contact, at the lever l = r - overlap from the centre, must be balanced by the rolling
  // moment, M = m g sin(theta) l. The limit is M* = F_n B / 6 with F_n = m g cos(theta) and,
  // for a wall, r_common = 2 r: M* = m g cos(theta) beta r / 3. Rest is possible while
  // M <= M*: tan(theta_c) = beta r / (3 l) ~ beta / 3, provided friction can supply
  // m g sin(theta) <= mu m g cos(theta), i.e. tan(theta) < mu (here 0.11 < 0.5).
  // Above theta_c the disc rolls with the moment at M*: m a = m g sin - F_t, I a / l = F_t l -
  // M*, so a = (m g sin(theta) - M*/l) / (m + I/l^2) and F_t = I a / l^2 + M*/l < mu F_n.
  //
  // Gravity is ramped smoothly from 0 to g over 0.4 s (~7 periods of the slowest, rocking
  // mode) and then held: a sudden load would overshoot the static moment by up to 2x and
  // slip the contact at 0.9 theta_c. Light dashpots damp what the ramp leaves.
  using scene = simulation<dim2, detect::brute_force, contact::linear_rolling>;
  using vec = dim2::vec;
  const double r = 0.01, g = 9.81, beta = 0.3, mu = 0.5;
  const double ramp = 0.4, hold = 0.3;
  contact::linear_rolling_params p;
  p.kn = 1.0e6;
  p.ks = 5.0e5;
  p.friction = mu;
  p.normal_damping = 0.3;
  p.tangential_damping = 0.3;
  p.rolling_coefficient = beta;
  const double m = particle_store<dim2>::mass_of(r, density);
  const double inertia = particle_store<dim2>::inertia_of(r, m);
  const double theta_c0 = std::atan(beta / 3);
  for (const double ratio : {0.9, 1.1}) {
    CAPTURE(ratio);
    const double theta = ratio * theta_c0;
    const vec down(-std::cos(theta), -std::sin(theta));  // down the slope
    const vec normal(-std::sin(theta), std::cos(theta));
    scene sim(p);
    sim.add_wall(boundary::wall<dim2>::plane(vec::Zero(), normal));
    const double overlap = m * g * std::cos(theta) / p.kn;  // at full gravity
    sim.add_particle(vec(r * normal), r, density);          // touching, unloaded
    sim.set_time_step_from_critical(0.2);
    const double dt = sim.time_step();
    auto gravity_at = [&](double t) {
      const double s = t < ramp ? 0.5 * (1 - std::cos(std::numbers::pi * t / ramp)) : 1.0;
      return vec(0, -g * s);
    };
    while (sim.time() < ramp) {
      sim.set_gravity(gravity_at(sim.time()));
      sim.step();
    }
    sim.set_gravity(gravity_at(ramp));
    const auto& x = sim.particles().positions()[0];
    const auto& v = sim.particles().velocities()[0];
    const double s0 = x.dot(down), v0 = v.dot(down), t0 = sim.time();
    sim.run(static_cast<std::uint64_t>(hold / dt));
    const double l = r - overlap;
    const double m_star = m * g * std::cos(theta) * beta * 2 * r / 6;
    const auto& st = sim.wall_contacts().state(0);
    if (ratio < 1) {
      // At rest: the displacement over the hold is elastic creep of nothing (< 1e-4 r), and
      // the rolling moment balances the friction moment.
      CAPTURE(x.dot(down) - s0);
      CHECK(std::abs(x.dot(down) - s0) < 1e-4 * r);
      CHECK(std::abs(v.dot(down)) < 1e-4);
      const double m_eq = m * g * std::sin(theta) * l;
      CAPTURE(st.rolling);
      CAPTURE(m_eq);
      CHECK(std::abs(std::abs(st.rolling) / m_eq - 1) < 5e-3);
      CHECK(std::abs(st.rolling) < m_star);
      CHECK(std::abs(st.shear) / (m * g * std::cos(theta)) < mu);  // friction sufficed
    } else {
      const double a = (m * g * std::sin(theta) - m_star / l) / (m + inertia / (l * l));
      const double a_meas = (v.dot(down) - v0) / (sim.time() - t0);
      CAPTURE(a);
      CAPTURE(a_meas);
      CHECK(x.dot(down) - s0 > 0.5 * a * hold * hold * 0.9);  // it rolls down, and far
      CHECK(std::abs(a_meas / a - 1) < 0.01);
      CHECK(std::abs(st.rolling) == doctest::Approx(m_star).epsilon(1e-9));  // at the limit
      const double ft = inertia * a / (l * l) + m_star / l;
      CHECK(std::abs(st.shear) == doctest::Approx(ft).epsilon(0.01));  // rolls, no slip
      CHECK(ft < mu * m * g * std::cos(theta));
      // Rolling without slip: the contact point, at -l normal, is at rest; z x normal = down,
      // so its velocity along the slope is v.down - omega l.
      const double omega = sim.particles().omegas()[0];
      CHECK(std::abs(v.dot(down) - omega * l) < 1e-3 * std::abs(v.dot(down)));
    }
  }
}

TEST_CASE("rolling-angle conventions: gear-like rolling vs same-sense spinning of equal discs") {
  // Gear-like (omega_i = -omega_j): the contact points move together, no sliding, relative
  // rotation -2 omega: pure rolling under both conventions, the jiang moment being half the
  // relative-rotation one. Same-sense (omega_i = omega_j): no relative rotation, so no
  // rolling moment under either convention, but the contact points slide past each other
  // at 2 omega r: pure sliding, the tangential force reaches mu F_n.
  using conv_t = contact::rolling_angle;
  const double r = 0.01, overlap = 1.0e-5, beta = 0.5, omega = 0.5, dt = 1.0e-5;
  const std::uint64_t n = 200;  // relative rotation 2e-3 rad, below the threshold
  double gear_moment[2] = {0, 0};
  int k = 0;
  for (const auto conv : {conv_t::jiang, conv_t::relative_rotation}) {
    CAPTURE(static_cast<int>(conv));
    contact::linear_rolling_params p = frictionless(beta, conv);
    p.ks = 5.0e6;
    p.friction = 0.5;
    const double fn = p.kn * overlap;
    // Gear-like.
    {
      pressed_pair<dim2> rig(p, r, r, overlap, dt);
      rig.sim.particles().omegas()[0] = omega;
      rig.sim.particles().omegas()[1] = -omega;
      rig.sim.run(n);
      const double shear = rig.sim.contacts().state(0).shear;
      gear_moment[k] = rolling_moment(rig.sim);
      const double b = beta * r;
      const double kr = p.kn * b * b / 12 * (conv == conv_t::jiang ? 0.5 : 1.0);
      CHECK(std::abs(shear) < 1e-9 * fn);  // no sliding
      const double theta = 2 * omega * static_cast<double>(n) * dt;
      CHECK(gear_moment[k] == doctest::Approx(kr * theta).epsilon(1e-9));
      CHECK(std::abs(gear_moment[k]) < fn * b / 6);  // still elastic
    }
    // Same-sense.
    {
      pressed_pair<dim2> rig(p, r, r, overlap, dt);
      rig.sim.particles().omegas()[0] = omega;
      rig.sim.particles().omegas()[1] = omega;
      rig.sim.run(n);
      CHECK(rolling_moment(rig.sim) == 0.0);
      const double shear = rig.sim.contacts().state(0).shear;
      CHECK(std::abs(shear) == doctest::Approx(p.friction * fn).epsilon(1e-9));
    }
    ++k;
  }
  CHECK(gear_moment[1] == doctest::Approx(2 * gear_moment[0]).epsilon(1e-12));
}

TEST_CASE("3D rolling moment: slope k_n B^2/16 (x 1/2 for jiang), plateau F_n B/8, no twisting") {
  using vec3 = Eigen::Vector3d;
  const double ri = 0.01, rj = 0.02, overlap = 1.0e-5, beta = 0.5, omega = 1.0, dt = 1.0e-5;
  for (const auto conv :
       {contact::rolling_angle::jiang, contact::rolling_angle::relative_rotation}) {
    CAPTURE(static_cast<int>(conv));
    const double kn = 1.0e7;
    const double fn = kn * overlap;
    const double b = beta * 2 * ri * rj / (ri + rj);
    const double kr = kn * b * b / 16 * (conv == contact::rolling_angle::jiang ? 0.5 : 1.0);
    const double m_star = fn * b / 8;
    const double theta_star = m_star / kr;
    // Bending: j turns about y, perpendicular to the normal x.
    {
      pressed_pair<dim3> rig(frictionless(beta, conv), ri, rj, overlap, dt);
      auto& sim = rig.sim;
      sim.particles().omegas()[1] = vec3(0, omega, 0);
      const auto n_half = static_cast<std::uint64_t>(0.5 * theta_star / (omega * dt));
      sim.run(n_half);
      const vec3 m_el = rolling_moment(sim);
      const double theta = omega * static_cast<double>(n_half) * dt;
      CAPTURE(m_el.transpose());
      CHECK(std::abs(-m_el.y() / (kr * theta) - 1) < 5e-3);
      CHECK(std::abs(m_el.x()) + std::abs(m_el.z()) < 1e-12 * std::abs(m_el.y()));
      CHECK((sim.particles().torques()[1] - m_el).norm() < 1e-12 * m_el.norm());
      CHECK((sim.particles().torques()[0] + m_el).norm() < 1e-12 * m_el.norm());
      sim.run(5 * n_half);
      const vec3 m_pl = rolling_moment(sim);
      CAPTURE(m_pl.transpose());
      CHECK(std::abs(-m_pl.y() / m_star - 1) < 5e-3);
    }
    // Twisting about the normal: no rolling (bending) moment.
    {
      pressed_pair<dim3> rig(frictionless(beta, conv), ri, rj, overlap, dt);
      rig.sim.particles().omegas()[1] = vec3(omega, 0, 0);
      rig.sim.run(200);
      CHECK(rolling_moment(rig.sim).norm() == 0.0);
    }
  }
}
