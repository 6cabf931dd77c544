// The parallel bond (contact/parallel_bond.hpp), Potyondy & Cundall (2004), on kinematically
// driven pairs: breakage at the maximum periphery stresses from force and moment (tension,
// shear, bending, twisting; moment factor; friction angle), 3D objectivity under a large
// rigid rotation, the elastic identity with the 2D Jiang bond, released energy, validation.
#include <doctest/doctest.h>

#include "bonded_pair_rig.hpp"

#include <lithodem/contact/jiang_bond.hpp>
#include <lithodem/contact/parallel_bond.hpp>
#include <lithodem/core/simulation.hpp>
#include <lithodem/detect/brute_force.hpp>

#include <cmath>
#include <numbers>

using namespace lithodem;
using lithodem::testing::bonded_pair_rig;
using vec2 = dim2::vec;
using vec3 = dim3::vec;

namespace {

// doctest::Approx adds an absolute slack of epsilon (its default scale is 1): every comparison
// here is relative.
inline doctest::Approx rel(double v) { return doctest::Approx(v).scale(0.0); }

constexpr double r = 1.0e-3;       // radius (m)
constexpr double knb = 5.0e10;     // bond normal stiffness per area (Pa/m)
constexpr double ksb = 2.0e10;     // bond shear stiffness per area (Pa/m)
constexpr double sigma_c = 1.0e6;  // tensile strength (Pa)
constexpr double coh = 1.5e6;      // shear strength (Pa)
constexpr double dt = 1.0e-6;

contact::parallel_bond_params base_params() {
  contact::parallel_bond_params p;
  p.kn = 1.0e8;
  p.ks = 4.0e7;
  p.bond_normal_stiffness = knb;
  p.bond_shear_stiffness = ksb;
  p.tensile_strength = sigma_c;
  p.shear_strength = coh;
  return p;
}

// 2D section of the bond between two discs of radius r (lambda = 1): A = 2R, I = 2R^3/3.
constexpr double A2 = 2 * r;
constexpr double I2 = 2.0 / 3.0 * r * r * r;

struct break_record {
  bool broke = false;
  contact::parallel_bond_action<dim2> last{};
};

template <class Rig, class Drive>
break_record run_to_break(Rig& rig, Drive&& drive, int max_steps) {
  break_record rec;
  for (int s = 0; s < max_steps; ++s) {
    drive();
    rig.step();
    if (!rig.bonded()) {
      rec.broke = true;
      return rec;
    }
    rec.last = rig.bond_forces();
  }
  return rec;
}

// The ratio last/limit of the last intact step: in (1 - 5e-3, 1].
void check_at_limit(double last, double limit) {
  CHECK(last / limit <= 1.0);
  CHECK(last / limit > 1.0 - 5e-3);
}

}  // namespace

TEST_CASE("parallel bond 2D: breaks when the periphery stresses reach the strengths") {
  using law = contact::parallel_bond;
  const auto p = base_params();
  SUBCASE("pure tension at sigma_c A") {
    bonded_pair_rig<law> rig(p, r, 0.0, dt);
    const double v = 1e-4 * sigma_c * A2 / (knb * A2 * dt);
    const auto rec = run_to_break(
        rig, [&] { rig.drive(vec2(v, 0), 0, 0); }, 30000);
    REQUIRE(rec.broke);
    CHECK(rig.sim().events().count(contact::failure_mode::tension) == 1);
    check_at_limit(-rec.last.normal, sigma_c * A2);
    // Released energy F^2 / (2 k_n A) with the breaking force.
    const double f = std::sqrt(2 * rig.sim().events().events()[0].released_energy * knb * A2);
    CHECK(f >= sigma_c * A2);
    CHECK(f < sigma_c * A2 * (1 + 1e-3));
  }
  SUBCASE("pure shear at c A") {
    bonded_pair_rig<law> rig(p, r, 1e-6, dt);  // small gap: the linear contact stays open
    const double speed = 1e-4 * coh * A2 / (ksb * A2 * dt);
    const auto rec = run_to_break(
        rig, [&] { rig.drive(rig.tangent_velocity(speed), 0, 0); }, 30000);
    REQUIRE(rec.broke);
    CHECK(rig.sim().events().count(contact::failure_mode::shear) == 1);
    check_at_limit(std::abs(rec.last.shear), coh * A2);
  }
  SUBCASE("bending: tensile periphery stress |M| R / I = sigma_c") {
    bonded_pair_rig<law> rig(p, r, 1e-6, dt);
    const double mlim = sigma_c * I2 / r;
    const double w = 1e-4 * mlim / (knb * I2 * 2 * dt);
    const auto rec = run_to_break(
        rig, [&] { rig.drive(vec2::Zero(), -w, w); }, 30000);
    REQUIRE(rec.broke);
    CHECK(rig.sim().events().count(contact::failure_mode::tension) == 1);
    check_at_limit(std::abs(rec.last.bending), mlim);
  }
  SUBCASE("bending under tension: -F_n/A + |M| R / I = sigma_c") {
    bonded_pair_rig<law> rig(p, r, 1e-6, dt);
    const double fn = -0.5 * sigma_c * A2;
    rig.set_distance(2 * r + 1e-6 - fn / (knb * A2));
    const double w = 1e-4 * 0.5 * sigma_c * I2 / r / (knb * I2 * 2 * dt);
    const auto rec = run_to_break(
        rig, [&] { rig.drive(vec2::Zero(), -w, w); }, 30000);
    REQUIRE(rec.broke);
    const double sigma = -rec.last.normal / A2 + std::abs(rec.last.bending) * r / I2;
    check_at_limit(sigma, sigma_c);
    CHECK(rec.last.normal == rel(fn).epsilon(1e-9));
  }
  SUBCASE("moment factor beta = 0.5 doubles the bending capacity") {
    auto q = p;
    q.moment_factor = 0.5;
    bonded_pair_rig<law> rig(q, r, 1e-6, dt);
    const double mlim = sigma_c * I2 / r / 0.5;
    const double w = 1e-4 * mlim / (knb * I2 * 2 * dt);
    const auto rec = run_to_break(
        rig, [&] { rig.drive(vec2::Zero(), -w, w); }, 30000);
    REQUIRE(rec.broke);
    check_at_limit(std::abs(rec.last.bending), mlim);
  }
  SUBCASE("friction angle: tau_c = c + |sigma| tan(phi) under compression") {
    auto q = p;
    q.friction_angle = std::numbers::pi / 6;
    bonded_pair_rig<law> rig(q, r, 0.0, dt);
    const double fn = 2.0 * coh * A2;  // compressive bond force
    rig.set_distance(2 * r - fn / (knb * A2));
    const double tau_c = coh + fn / A2 * std::tan(std::numbers::pi / 6);
    const double speed = 1e-4 * tau_c * A2 / (ksb * A2 * dt);
    const auto rec = run_to_break(
        rig, [&] { rig.drive(rig.tangent_velocity(speed), 0, 0); }, 30000);
    REQUIRE(rec.broke);
    CHECK(rig.sim().events().count(contact::failure_mode::shear) == 1);
    const double tau_c_actual = coh + rec.last.normal / A2 * std::tan(std::numbers::pi / 6);
    check_at_limit(std::abs(rec.last.shear) / A2, tau_c_actual);
    // The linear contact was compressed too and still carries its share after the break.
    CHECK(rig.normal_force() == rel(q.kn * rig.geometry().overlap).epsilon(1e-12));
  }
}

TEST_CASE("parallel bond 2D is elastically identical to the Jiang bond of width 2 R_bar") {
  // docs/reconstructions.md, 'Bond and contact springs': k_n A = k_n^b, k_s A = k_s^b and
  // k_n I = k_n^b B^2 / 12 with B = 2 R_bar
  // (relative-rotation convention). Same driven motion -> same bond action.
  auto pp = base_params();
  pp.tensile_strength = pp.shear_strength = 1e12;
  contact::jiang_bond_params jp;
  jp.kn = knb * A2;
  jp.ks = ksb * A2;
  jp.bond_normal_stiffness_ratio = 1;
  jp.bond_shear_stiffness_ratio = 1;
  jp.bond_width_ratio = 2.0;  // r_common = r for equal discs
  jp.convention = contact::rolling_angle::relative_rotation;
  jp.tensile_strength = 1e9;
  jp.compressive_strength = 1e10;
  bonded_pair_rig<contact::parallel_bond> a(pp, r, 1e-6, dt);
  bonded_pair_rig<contact::jiang_bond<>> b(jp, r, 1e-6, dt);
  for (int s = 0; s < 3000; ++s) {
    const double ph = 1e-3 * s;
    const vec2 v(0.02 * std::sin(ph), 0.03 * std::cos(1.3 * ph));
    a.drive(v, 5.0 * std::sin(2 * ph), -3.0 * std::cos(ph));
    b.drive(v, 5.0 * std::sin(2 * ph), -3.0 * std::cos(ph));
    a.step();
    b.step();
  }
  const auto fa = a.bond_forces();
  const auto fb = b.bond_forces();
  CHECK(std::abs(fa.normal) > 1.0);
  CHECK(std::abs(fa.shear) > 1.0);
  CHECK(std::abs(fa.bending) > 1e-3);
  CHECK(fa.normal == rel(fb.normal).epsilon(1e-10));
  CHECK(fa.shear == rel(fb.shear).epsilon(1e-10));
  CHECK(fa.bending == rel(fb.moment).epsilon(1e-10));
  CHECK(a.sim().law().bond_energy(a.geometry(), a.bond()) ==
        rel(b.sim().law().bond_energy(b.geometry(), b.bond())).epsilon(1e-10));
}

namespace {

// A driven pair of bonded spheres (3D).
struct sphere_rig {
  using scene = simulation<dim3, detect::brute_force, contact::parallel_bond,
                           integrate::velocity_verlet, integrate::no_damping, boundary::no_walls>;
  scene sim;
  explicit sphere_rig(const contact::parallel_bond_params& p, const vec3& axis, double gap = 1e-6)
      : sim(p) {
    sim.add_particle(vec3::Zero(), r, 2700.0);
    sim.add_particle((2 * r + gap) * axis.normalized(), r, 2700.0);
    for (auto& f : sim.particles().fixities()) f = fix_all;
    sim.install_bond(0, 1);
    sim.set_time_step(dt);
  }
  void drive(const vec3& v1, const vec3& w0, const vec3& w1) {
    sim.particles().velocities()[0].setZero();
    sim.particles().velocities()[1] = v1;
    sim.particles().omegas()[0] = w0;
    sim.particles().omegas()[1] = w1;
  }
  auto geometry() const { return sim.geometry(0, 1); }
  auto forces() const { return sim.law().bond_forces(geometry(), sim.bonds().states().at(0)); }
  bool bonded() const { return sim.bond_count() == 1; }
};

constexpr double pi = std::numbers::pi;
const double A3 = pi * r * r, I3 = pi * r * r * r * r / 4, J3 = 2 * I3;

}  // namespace

TEST_CASE("parallel bond 3D: tension, shear, bending and twisting failure") {
  const auto p = base_params();
  const vec3 axis = vec3(1.0, 2.0, -0.5).normalized();  // an arbitrary bond direction
  // Two unit vectors perpendicular to the axis.
  const vec3 e1 = axis.unitOrthogonal(), e2 = axis.cross(e1);
  SUBCASE("tension") {
    sphere_rig rig(p, axis);
    const double v = 1e-4 * sigma_c / (knb * dt);
    bool broke = false;
    double last = 0;
    for (int s = 0; s < 30000 && !broke; ++s) {
      rig.drive(v * axis, vec3::Zero(), vec3::Zero());
      rig.sim.step();
      broke = !rig.bonded();
      if (!broke) last = rig.forces().normal;
    }
    REQUIRE(broke);
    CHECK(rig.sim.events().count(contact::failure_mode::tension) == 1);
    check_at_limit(-last, sigma_c * A3);
  }
  SUBCASE("shear by equal spins (the normal does not move)") {
    sphere_rig rig(p, axis);
    // Both spheres spin about e1: the contact points slide along -2 l w (e1 x n).
    const double l = r + 0.5e-6;
    const double w = 1e-4 * coh / (ksb * 2 * l * dt);
    bool broke = false;
    vec3 last = vec3::Zero();
    for (int s = 0; s < 30000 && !broke; ++s) {
      rig.drive(vec3::Zero(), w * e1, w * e1);
      rig.sim.step();
      broke = !rig.bonded();
      if (!broke) last = rig.forces().shear;
    }
    REQUIRE(broke);
    CHECK(rig.sim.events().count(contact::failure_mode::shear) == 1);
    check_at_limit(last.norm(), coh * A3);
    CHECK(std::abs(last.normalized().dot(e2)) == rel(1.0).epsilon(1e-9));
  }
  SUBCASE("bending by counter-rotation about e2") {
    sphere_rig rig(p, axis);
    const double mlim = sigma_c * I3 / r;
    const double w = 1e-4 * mlim / (knb * I3 * 2 * dt);
    bool broke = false;
    vec3 last = vec3::Zero();
    for (int s = 0; s < 30000 && !broke; ++s) {
      rig.drive(vec3::Zero(), -w * e2, w * e2);
      rig.sim.step();
      broke = !rig.bonded();
      if (!broke) last = rig.forces().bending;
    }
    REQUIRE(broke);
    CHECK(rig.sim.events().count(contact::failure_mode::tension) == 1);
    check_at_limit(last.norm(), mlim);
    CHECK(last.normalized().dot(-e2) == rel(1.0).epsilon(1e-9));
  }
  SUBCASE("twisting by counter-rotation about the axis") {
    sphere_rig rig(p, axis);
    const double mlim = coh * J3 / r;
    const double w = 1e-4 * mlim / (ksb * J3 * 2 * dt);
    bool broke = false;
    double last = 0;
    for (int s = 0; s < 30000 && !broke; ++s) {
      rig.drive(vec3::Zero(), -w * axis, w * axis);
      rig.sim.step();
      broke = !rig.bonded();
      if (!broke) last = rig.forces().twist;
    }
    REQUIRE(broke);
    CHECK(rig.sim.events().count(contact::failure_mode::shear) == 1);
    check_at_limit(std::abs(last), mlim);
  }
}

TEST_CASE("parallel bond 3D: stored shear and moments rotate with a rigidly rotating pair") {
  auto p = base_params();
  p.tensile_strength = p.shear_strength = 1e12;
  sphere_rig rig(p, vec3::UnitX(), 0.0);
  // Preload without moving the normal: equal spins shear, counter-spins bend and twist.
  for (int s = 0; s < 2000; ++s) {
    rig.drive(vec3::Zero(), vec3(5.0, 20.0, 30.0), vec3(15.0, 40.0, 10.0));
    rig.sim.step();
  }
  const auto f0 = rig.forces();
  REQUIRE(f0.shear.norm() > 1e-3);
  REQUIRE(f0.bending.norm() > 1e-9);
  REQUIRE(std::abs(f0.twist) > 1e-9);
  CHECK(std::abs(f0.shear.dot(vec3::UnitX())) < 1e-12 * f0.shear.norm());
  // A quarter turn about z through the midpoint, the spheres spinning with the pair.
  const double w = 200.0, spin = std::sin(w * dt) / dt;
  const int steps = static_cast<int>(std::round(0.5 * pi / (w * dt)));
  const vec3 c = 0.5 * (rig.sim.particles().positions()[0] + rig.sim.particles().positions()[1]);
  const double half = 0.5 * rig.geometry().distance;
  for (int s = 0; s < steps; ++s) {
    const double a1 = w * (s + 1) * dt;
    const vec3 x1 = c + half * vec3(std::cos(a1), std::sin(a1), 0);
    const vec3 x0 = 2 * c - x1;
    auto& x = rig.sim.particles().positions();
    auto& v = rig.sim.particles().velocities();
    v[0] = (x0 - x[0]) / dt;
    v[1] = (x1 - x[1]) / dt;
    // Spin sin(w dt)/dt matches the tangential part of the chord velocities: no slip at all.
    rig.sim.particles().omegas()[0] = vec3(0, 0, spin);
    rig.sim.particles().omegas()[1] = vec3(0, 0, spin);
    rig.sim.step();
  }
  const double turned = w * steps * dt;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(turned, vec3::UnitZ()).toRotationMatrix();
  const auto f1 = rig.forces();
  CHECK(rig.geometry().normal.dot(R * vec3::UnitX()) == rel(1.0).epsilon(1e-12));
  // Projecting the stored vectors onto the new contact plane instead of rotating them would
  // lose N (w dt)^2 / 2 = 1.6e-4 of their magnitude here.
  CHECK((f1.shear - R * f0.shear).norm() < 1e-9 * f0.shear.norm());
  CHECK((f1.bending - R * f0.bending).norm() < 1e-9 * f0.bending.norm());
  CHECK(f1.twist == rel(f0.twist).epsilon(1e-12));
  CHECK(std::abs(f1.normal - f0.normal) < 1e-6 * sigma_c * A3);
}

TEST_CASE("parallel bond: released energy, stiffness report and validation") {
  using law_t = contact::parallel_bond_law<dim3>;
  const law_t law(base_params());
  contact::pair_geometry<dim3> g;
  g.normal = vec3::UnitX();
  g.distance = 2 * r + 1e-5;
  g.overlap = -1e-5;
  g.radius_i = g.radius_j = g.radius_common = g.radius_min = r;
  g.lever_i = g.lever_j = r + 0.5e-5;
  g.mass_eff = 1;
  auto b = law.install(g);
  b.reference_distance = 2 * r;  // stretched by 1e-5
  b.shear = vec3(0, 0.3, 0.4);
  b.bending = vec3(0, 1e-4, 0);
  b.twist = 2e-4;
  const auto sec = law.bond_section(g);
  CHECK(sec.area == rel(A3));
  CHECK(sec.inertia == rel(I3));
  CHECK(sec.polar == rel(J3));
  const double expect = 0.5 * std::pow(knb * A3 * 1e-5, 2) / (knb * A3) + 0.5 * 0.25 / (ksb * A3) +
                        0.5 * 1e-8 / (knb * I3) + 0.5 * 4e-8 / (ksb * J3);
  CHECK(law.bond_energy(g, b) == rel(expect).epsilon(1e-12));
  // sigma = k_n A 1e-5 / A + |M_b| R / I = 5e5 + 1e-4 r / I  -> pushed over sigma_c by the
  // bending increment of this step.
  contact::pair_kinematics<dim3> k;
  k.v_rel.setZero();
  k.omega_rel = vec3(0, -1.0e4, 0);
  const auto res = law.bonded(g, k, 1e-6, law_t::contact_state{}, b);
  const auto st = law.bond_stresses(g, b);
  REQUIRE(st.tensile < sigma_c);
  REQUIRE(res.broken == contact::failure_mode::tension);
  auto trial = b;
  trial.bending = b.bending - knb * I3 * 1e-6 * k.omega_rel;
  CHECK(res.released_energy == rel(law.bond_energy(g, trial)).epsilon(1e-14));
  CHECK(res.f.force.norm() == 0.0);  // gap: the linear contact is open, the bond is gone
  const auto ks = law.bond_stiffness(g, b);
  CHECK(ks.normal == rel(knb * A3));
  CHECK(ks.tangential == rel(ksb * A3));
  CHECK(ks.rolling == rel(std::max(knb * I3, ksb * J3)));

  auto expect_bad = [](contact::parallel_bond_params p, const char* name) {
    try {
      static_cast<void>(law_t{p});
      FAIL("accepted an invalid " << name);
    } catch (const invalid_parameter& e) {
      CHECK(e.name() == name);
    }
  };
  auto q = base_params();
  q.radius_multiplier = 0;
  expect_bad(q, "parallel_bond.radius_multiplier");
  q = base_params();
  q.bond_normal_stiffness = -1;
  expect_bad(q, "parallel_bond.bond_normal_stiffness");
  q = base_params();
  q.bond_shear_stiffness = 0;
  expect_bad(q, "parallel_bond.bond_shear_stiffness");
  q = base_params();
  q.tensile_strength = 0;
  expect_bad(q, "parallel_bond.tensile_strength");
  q = base_params();
  q.shear_strength = std::nan("");
  expect_bad(q, "parallel_bond.shear_strength");
  q = base_params();
  q.friction_angle = 2.0;
  expect_bad(q, "parallel_bond.friction_angle");
  q = base_params();
  q.moment_factor = 1.5;
  expect_bad(q, "parallel_bond.moment_factor");
}
