// The Jiang bond (contact/jiang_bond.hpp) on a kinematically driven pair of discs: tension and
// compression cut-offs, envelope tracing for both shapes and both interaction policies,
// post-failure friction and rolling limits, bonds beyond the detection range, objectivity
// and the energy released at breakage.
#include <doctest/doctest.h>

#include "bonded_pair_rig.hpp"

#include <lithodem/contact/jiang_bond.hpp>
#include <lithodem/core/simulation.hpp>
#include <lithodem/detect/brute_force.hpp>
#include <lithodem/detect/cell_grid.hpp>

#include <cmath>
#include <numbers>
#include <vector>

using namespace lithodem;
using lithodem::testing::bonded_pair_rig;
using vec = dim2::vec;

namespace {

// doctest::Approx adds an absolute slack of epsilon (its default scale is 1): every comparison
// here is relative.
inline doctest::Approx rel(double v) { return doctest::Approx(v).scale(0.0); }

constexpr double r = 1.0e-3;   // disc radius (m)
constexpr double kn = 1.0e8;   // particle normal stiffness (N/m)
constexpr double ks = 5.0e7;   // particle tangential stiffness (N/m)
constexpr double Rt = 1.0e3;   // tensile cut-off (N)
constexpr double Rc = 1.0e4;   // compressive cut-off (N)
constexpr double dt = 1.0e-6;  // time step (s); the discs are driven, not integrated

contact::jiang_bond_params base_params() {
  contact::jiang_bond_params p;
  p.kn = kn;
  p.ks = ks;
  p.tensile_strength = Rt;
  p.compressive_strength = Rc;
  return p;  // Table 3 coefficients: mu_p = 1, beta_p = 1.5, mu_b = 0.5, beta_b = 0.5
}

// Envelope shapes written out independently of bond_envelope.hpp.
double log_shape(double fn) { return (fn + Rt) * std::log((Rc + Rt) / (fn + Rt)); }
double parabolic_shape(double fn) {
  return 4.0 * (Rc + Rt) / std::numbers::e * (fn + Rt) * (Rc - fn) / ((Rc + Rt) * (Rc + Rt));
}
template <class Shape>
double shape(double fn) {
  if constexpr (std::is_same_v<Shape, contact::envelope::logarithmic>) {
    return log_shape(fn);
  } else {
    return parabolic_shape(fn);
  }
}

template <class P>
struct shape_of;
template <class S, class I>
struct shape_of<contact::jiang_bond<S, I>> {
  using type = S;
};

struct break_record {
  bool broke = false;
  std::uint64_t steps = 0;
  contact::bond_action_2d<double> last{};  // last intact bond action
};

// Steps the rig with the drive refreshed by set_drive() until the bond breaks (or max_steps).
template <class Rig, class Drive>
break_record run_to_break(Rig& rig, Drive&& set_drive, std::uint64_t max_steps) {
  break_record rec;
  for (std::uint64_t s = 0; s < max_steps; ++s) {
    set_drive();
    rig.step();
    if (!rig.bonded()) {
      rec.broke = true;
      rec.steps = s + 1;
      return rec;
    }
    rec.last = rig.bond_forces();
  }
  return rec;
}

}  // namespace

TEST_CASE("jiang bond: a pulled pair breaks in tension at R_t, a pushed pair in compression at "
          "R_c") {
  using law = contact::jiang_bond<>;
  const double kb = kn;  // bond normal stiffness ratio 1
  SUBCASE("tension") {
    bonded_pair_rig<law> rig(base_params(), r, 0.0, dt);
    // 1e-4 R_t per step.
    const double v = 1.0e-4 * Rt / (kb * dt);
    const auto rec = run_to_break(
        rig, [&] { rig.drive(vec(v, 0), 0, 0); }, 20000);
    REQUIRE(rec.broke);
    CHECK(rec.last.normal < -Rt * (1 - 1e-3));
    CHECK(rec.last.normal > -Rt);
    const auto& ev = rig.sim().events().events();
    REQUIRE(ev.size() == 1);
    CHECK(ev[0].mode == contact::failure_mode::tension);
    CHECK(ev[0].id_i == 0);
    CHECK(ev[0].id_j == 1);
    CHECK(ev[0].step == rig.sim().step_count());
    CHECK(ev[0].time == rel(rig.sim().step_count() * dt).epsilon(1e-12));
    // Contact point midway between the discs.
    CHECK(ev[0].position[0] == rel(rig.geometry().distance / 2).epsilon(1e-9));
    // Released energy 1/2 F^2 / k with the breaking force: R_t within 0.1 %.
    const double f_break = std::sqrt(2 * ev[0].released_energy * kb);
    CHECK(f_break >= Rt);
    CHECK(f_break < Rt * (1 + 1e-3));
    // The bond force was excluded at once: the separated pair carries nothing.
    CHECK(rig.sim().particles().forces()[1].norm() == 0.0);
  }
  SUBCASE("compression") {
    bonded_pair_rig<law> rig(base_params(), r, 0.0, dt);
    const double v = 1.0e-4 * Rc / (kb * dt);
    double total_before = 0;
    const auto rec = run_to_break(
        rig,
        [&] {
      total_before = rig.sim().bond_count() ? rig.normal_force() : total_before;
      rig.drive(vec(-v, 0), 0, 0);
        },
        20000);
    REQUIRE(rec.broke);
    CHECK(rec.last.normal > Rc * (1 - 1e-3));
    CHECK(rec.last.normal < Rc);
    const auto& ev = rig.sim().events().events();
    REQUIRE(ev.size() == 1);
    CHECK(ev[0].mode == contact::failure_mode::compression);
    // The particle spring (same stiffness) carried as much again while bonded ...
    CHECK(total_before == rel(2 * rec.last.normal).epsilon(1e-9));
    // ... and is all that is left in the breaking step: k_n u, the bond part excluded.
    CHECK(rig.normal_force() == rel(kn * rig.geometry().overlap).epsilon(1e-12));
    CHECK(rig.normal_force() == rel(Rc).epsilon(2e-3));
  }
  SUBCASE("compression with the total force in the envelope") {
    auto p = base_params();
    p.envelope_input = contact::envelope_force::total;
    bonded_pair_rig<law> rig(p, r, 0.0, dt);
    const double v = 1.0e-4 * Rc / (2 * kb * dt);
    const auto rec = run_to_break(
        rig, [&] { rig.drive(vec(-v, 0), 0, 0); }, 20000);
    REQUIRE(rec.broke);
    // Bond part and particle part share the load: the bond breaks at R_c / 2.
    CHECK(rec.last.normal == rel(Rc / 2).epsilon(1e-3));
    CHECK(rig.sim().events().count(contact::failure_mode::compression) == 1);
  }
}

TEST_CASE_TEMPLATE(
    "jiang bond: breaking shear and rolling follow the envelope formula", Policy,
    contact::jiang_bond<contact::envelope::logarithmic, contact::interaction::separate>,
    contact::jiang_bond<contact::envelope::logarithmic, contact::interaction::elliptical>,
    contact::jiang_bond<contact::envelope::parabolic, contact::interaction::separate>,
    contact::jiang_bond<contact::envelope::parabolic, contact::interaction::elliptical>) {
  using shape_policy = typename shape_of<Policy>::type;
  const auto p = base_params();
  const double kb = kn, ksb = ks;
  const double B = p.bond_width_ratio * r;    // r_common = r for equal discs
  const double kr = kb * B * B / 12.0 * 0.5;  // per rad of relative rotation (Jiang angle)
  for (double level : {-0.9 * Rt, -0.5 * Rt, 0.0, 0.1 * Rc, 0.3 * Rc, 0.6 * Rc, 0.9 * Rc}) {
    CAPTURE(level);
    const double rs = p.bond_friction * shape<shape_policy>(level);
    const double rr = p.bond_rolling_coefficient * r * shape<shape_policy>(level) / 6.0;
    {  // shear: disc 1 orbits disc 0 at constant distance, no rotation
      bonded_pair_rig<Policy> rig(p, r, 0.0, dt);
      rig.set_distance(2 * r - level / kb);
      const double speed = 1.0e-4 * rs / (ksb * dt);  // 1e-4 R_s per step
      const auto rec = run_to_break(
          rig, [&] { rig.drive(rig.tangent_velocity(speed), 0, 0); }, 30000);
      REQUIRE(rec.broke);
      // Peak-section failures under tension are tension failures (bond_envelope.hpp); at the
      // level 0 the orbit drifts the normal force by -1e-5 R_t, so the recorded force decides.
      CHECK(rig.sim().events().count(rec.last.normal < 0 ? contact::failure_mode::tension
                                                         : contact::failure_mode::shear) == 1);
      // The orbit lengthens the distance by (v dt)^2 / 2d per step: the level drifts by < 1e-5 R_t.
      CHECK(std::abs(rec.last.normal - level) < 1e-5 * Rt);
      const double rs_actual = p.bond_friction * shape<shape_policy>(rec.last.normal);
      CHECK(std::abs(rec.last.shear) / rs_actual <= 1.0);
      CHECK(std::abs(rec.last.shear) / rs_actual > 1.0 - 5e-3);
      CHECK(std::abs(rec.last.moment) < 1e-12);
    }
    {  // rolling: counter-rotation, omega_rel = 2 w and no slip at the contact point
      bonded_pair_rig<Policy> rig(p, r, 0.0, dt);
      rig.set_distance(2 * r - level / kb);
      const double w = 1.0e-4 * rr / (kr * 2 * dt);
      const auto rec = run_to_break(
          rig, [&] { rig.drive(vec::Zero(), -w, w); }, 30000);
      REQUIRE(rec.broke);
      CHECK(rig.sim().events().count(rec.last.normal < 0 ? contact::failure_mode::tension
                                                         : contact::failure_mode::rolling) == 1);
      const double rr_actual =
          p.bond_rolling_coefficient * r * shape<shape_policy>(rec.last.normal) / 6.0;
      CHECK(std::abs(rec.last.moment) / rr_actual <= 1.0);
      CHECK(std::abs(rec.last.moment) / rr_actual > 1.0 - 5e-3);
      CHECK(std::abs(rec.last.shear) < 1e-9 * Rt);
    }
  }
}

TEST_CASE_TEMPLATE(
    "jiang bond: combined shear and rolling break on the interaction surface", Policy,
    contact::jiang_bond<contact::envelope::logarithmic, contact::interaction::separate>,
    contact::jiang_bond<contact::envelope::logarithmic, contact::interaction::elliptical>) {
  constexpr bool elliptical =
      std::is_same_v<Policy, contact::jiang_bond<contact::envelope::logarithmic,
                                                 contact::interaction::elliptical>>;
  const auto p = base_params();
  const double kb = kn, ksb = ks;
  const double B = p.bond_width_ratio * r;
  const double kr = kb * B * B / 24.0;
  const double level = 0.2 * Rc;
  const double rs = p.bond_friction * log_shape(level);
  const double rr = p.bond_rolling_coefficient * r * log_shape(level) / 6.0;
  bonded_pair_rig<Policy> rig(p, r, 0.0, dt);
  rig.set_distance(2 * r - level / kb);
  // Proportional path F_s = s R_s, M = s R_r: separate checks break at s = 1, the ellipse at
  // s = 1/sqrt(2).
  const double rate = 1.0e-4;  // ds per step
  const double speed = rate * rs / (ksb * dt), w = rate * rr / (kr * 2 * dt);
  const auto rec = run_to_break(
      rig, [&] { rig.drive(rig.tangent_velocity(speed), -w, w); }, 30000);
  REQUIRE(rec.broke);
  const double a = std::abs(rec.last.shear) / (p.bond_friction * log_shape(rec.last.normal));
  const double b = std::abs(rec.last.moment) /
                   (p.bond_rolling_coefficient * r * log_shape(rec.last.normal) / 6.0);
  CHECK(a == rel(b).epsilon(1e-3));
  if constexpr (elliptical) {
    CHECK(std::hypot(a, b) == rel(1.0).epsilon(5e-3));
    CHECK(std::hypot(a, b) <= 1.0);
  } else {
    CHECK(std::max(a, b) == rel(1.0).epsilon(5e-3));
    CHECK(std::max(a, b) <= 1.0);
  }
}

TEST_CASE("jiang bond: after breakage the pair carries no tension and obeys the friction and "
          "rolling limits") {
  using law = contact::jiang_bond<>;
  const auto p = base_params();
  const double level = 0.3 * Rc;  // bond normal force; the particle spring carries as much
  SUBCASE("sliding after a shear break") {
    bonded_pair_rig<law> rig(p, r, 0.0, dt);
    rig.set_distance(2 * r - level / kn);
    const double speed = 1.0e-4 * Rc / (ks * dt);
    const auto rec = run_to_break(
        rig, [&] { rig.drive(rig.tangent_velocity(speed), 0, 0); }, 30000);
    REQUIRE(rec.broke);
    REQUIRE(rig.sim().events().events().back().mode == contact::failure_mode::shear);
    double max_ratio = 0, last_ratio = 0;
    for (int s = 0; s < 20000; ++s) {
      rig.drive(rig.tangent_velocity(speed), 0, 0);
      rig.step();
      const double fn = rig.normal_force(), ft = rig.tangential_force();
      REQUIRE(fn > 0);
      last_ratio = std::abs(ft) / (p.friction * fn);
      max_ratio = std::max(max_ratio, last_ratio);
    }
    CHECK(max_ratio <= 1.0 + 1e-12);
    CHECK(last_ratio == rel(1.0).epsilon(1e-9));  // sliding on the Coulomb limit
    CHECK(rig.normal_force() == rel(kn * rig.geometry().overlap).epsilon(1e-12));
    CHECK(rig.sim().bond_count() == 0);
  }
  SUBCASE("rolling on the limit after a rolling break") {
    bonded_pair_rig<law> rig(p, r, 0.0, dt);
    rig.set_distance(2 * r - level / kn);
    const double kr = kn * (p.bond_width_ratio * r) * (p.bond_width_ratio * r) / 24.0;
    const double rr = p.bond_rolling_coefficient * r * log_shape(level) / 6.0;
    const double w = 1.0e-4 * rr / (kr * 2 * dt);  // 1e-4 R_r per step
    const auto rec = run_to_break(
        rig, [&] { rig.drive(vec::Zero(), -w, w); }, 30000);
    REQUIRE(rec.broke);
    REQUIRE(rig.sim().events().events().back().mode == contact::failure_mode::rolling);
    const double mlim_over_fn = p.rolling_coefficient * r / 6.0;  // beta_p r_common / 6
    double max_ratio = 0, last_ratio = 0;
    for (int s = 0; s < 40000; ++s) {
      rig.drive(vec::Zero(), -w, w);
      rig.step();
      last_ratio = std::abs(rig.pure_moment()) / (mlim_over_fn * rig.normal_force());
      max_ratio = std::max(max_ratio, last_ratio);
    }
    CHECK(max_ratio <= 1.0 + 1e-12);
    CHECK(last_ratio == rel(1.0).epsilon(1e-9));
  }
  SUBCASE("no tension after a tensile break, and no re-bonding on contact") {
    bonded_pair_rig<law> rig(p, r, 0.0, dt);
    const double v = 1.0e-4 * Rt / (kn * dt);
    const auto rec = run_to_break(
        rig, [&] { rig.drive(vec(v, 0), 0, 0); }, 20000);
    REQUIRE(rec.broke);
    for (int s = 0; s < 5000; ++s) {
      rig.drive(vec(v, 0), 0, 0);
      rig.step();
      REQUIRE(rig.sim().particles().forces()[1].norm() == 0.0);
    }
    // Push back into contact and beyond: compression only, the bond stays broken.
    double fmax = 0;
    for (int s = 0; s < 40000; ++s) {
      rig.drive(vec(-v, 0), 0, 0);
      rig.step();
      const double fn = rig.normal_force();
      REQUIRE(fn >= 0);
      if (rig.geometry().overlap > 0) {
        REQUIRE(fn == rel(kn * rig.geometry().overlap).epsilon(1e-12));
      } else {
        REQUIRE(fn == 0.0);
      }
      fmax = std::max(fmax, fn);
    }
    CHECK(fmax > 0.5 * Rt);
    CHECK(rig.sim().bond_count() == 0);
    CHECK(rig.sim().events().size() == 1);
  }
}

TEST_CASE("jiang bond: a bond keeps working when the pair is beyond the detection range") {
  // Two free discs bonded with a gap of 0.6 r oscillate between gaps of 0.1 r and 1.1 r; the
  // detection range ends at a gap of skin = 0.3 r. Undamped: harmonic with
  // omega = sqrt(k_b / m_eff), never touching.
  using scene = simulation<dim2, detect::cell_grid, contact::jiang_bond<>,
                           integrate::velocity_verlet, integrate::no_damping, boundary::no_walls>;
  auto p = base_params();
  p.tensile_strength = 1.0e6;
  p.compressive_strength = 1.0e7;
  scene sim(p);
  const double d0 = 2.6 * r, amp = 0.5 * r;
  sim.add_particle(vec(0, 0), r, 2700.0);
  sim.add_particle(vec(d0, 0), r, 2700.0);
  REQUIRE(sim.install_bond(0, 1));
  const double m = 2700.0 * std::numbers::pi * r * r;
  const double omega = std::sqrt(kn / (m / 2));
  sim.particles().velocities()[0] = vec(-amp * omega / 2, 0);
  sim.particles().velocities()[1] = vec(amp * omega / 2, 0);
  sim.set_time_step(2.0e-4 * 2 * std::numbers::pi / omega, time_step_check::checked);
  sim.enable_energy_ledger();
  const double e0 = sim.energy().mechanical();
  const pair_key key = pair_key::of(0, 1);
  double dmax = 0, t_at_max = 0, dmin = 1;
  bool left_range = false, back_in_range = false;
  const auto steps = static_cast<int>(1.25 * 2 * std::numbers::pi / omega / sim.time_step());
  for (int s = 0; s < steps; ++s) {
    sim.step();
    const double d = sim.geometry(0, 1).distance;
    if (d > dmax) {
      dmax = d;
      t_at_max = sim.time();
    }
    dmin = std::min(dmin, d);
    sim.update_contacts();
    const bool candidate = sim.contacts().find(key) != npos32;
    // Each disc moves less than skin/2 between rebuilds: beyond a gap of 2 skin the pair cannot
    // be a detection candidate.
    if (d > 2 * r + 2 * sim.skin()) {
      left_range = true;
      REQUIRE_FALSE(candidate);
    }
    if (left_range && candidate) back_in_range = true;
  }
  CHECK(left_range);
  CHECK(back_in_range);
  CHECK(sim.bond_count() == 1);
  CHECK(sim.events().size() == 0);
  CHECK(dmax - d0 == rel(amp).epsilon(2e-4));
  CHECK(d0 - dmin == rel(amp).epsilon(2e-4));
  CHECK(t_at_max == rel(0.25 * 2 * std::numbers::pi / omega).epsilon(2e-3));
  CHECK(sim.energy().mechanical() == rel(e0).epsilon(1e-5));
}

TEST_CASE("jiang bond: rigid-body rotation of a bonded pair leaves the bond unloaded") {
  using law = contact::jiang_bond<>;
  bonded_pair_rig<law> rig(base_params(), r, 0.0, dt);
  auto& sim = rig.sim();
  const double w = 100.0;  // rad/s; 2 pi / (w dt) = 62832 steps per turn
  const double spin = std::sin(w * dt) / dt;
  const int steps = static_cast<int>(std::round(2 * std::numbers::pi / (w * dt)));
  const vec c = 0.5 * (sim.particles().positions()[0] + sim.particles().positions()[1]);
  const double half = r;
  for (int s = 0; s < steps; ++s) {
    // Chord velocities put both centres exactly on the circle after the step.
    const double a1 = w * (s + 1) * dt;
    const vec x1(c[0] + half * std::cos(a1), c[1] + half * std::sin(a1));
    const vec x0 = 2 * c - x1;
    auto& x = sim.particles().positions();
    auto& v = sim.particles().velocities();
    v[0] = (x0 - x[0]) / dt;
    v[1] = (x1 - x[1]) / dt;
    // Spin sin(w dt)/dt matches the tangential part of the chord velocities: no slip.
    sim.particles().omegas()[0] = spin;
    sim.particles().omegas()[1] = spin;
    sim.step();
  }
  REQUIRE(rig.bonded());
  const auto a = rig.bond_forces();
  CHECK(std::abs(a.normal) < 1e-6 * Rt);
  CHECK(std::abs(a.shear) < 1e-9 * Rt);
  CHECK(std::abs(a.moment) == 0.0);
}

TEST_CASE("jiang bond: the energy released at breakage is the bond's strain energy") {
  using scene = simulation<dim2, detect::brute_force, contact::jiang_bond<>>;
  using law_t = scene::law_type;
  const law_t law(base_params());
  SUBCASE("law level: released energy equals bond_energy of the breaking state") {
    contact::pair_geometry<dim2> g;
    g.normal = vec(1, 0);
    g.radius_i = g.radius_j = g.radius_common = g.radius_min = r;
    g.mass_eff = 1.0;
    g.distance = 2 * r - 0.2 * Rc / kn;
    g.overlap = 2 * r - g.distance;
    g.lever_i = g.lever_j = r - g.overlap / 2;
    auto b = law.install(g);
    b.reference_distance = 2 * r;
    b.shear = -0.999 * law.envelope().shear_strength(0.2 * Rc);
    b.moment = 0.3 * law.envelope().rolling_strength(0.2 * Rc, r);
    contact::pair_kinematics<dim2> k;
    k.v_rel = vec(0, 1.0);  // pushes the shear beyond the envelope in this step
    k.omega_rel = 0;
    const auto res = law.bonded(g, k, 1e-6, law_t::contact_state{}, b);
    REQUIRE(res.broken == contact::failure_mode::shear);
    auto trial = b;
    trial.shear = b.shear - ks * 1.0 * 1e-6;
    CHECK(res.released_energy == rel(law.bond_energy(g, trial)).epsilon(1e-14));
    const double expect = 0.5 * (0.2 * Rc) * (0.2 * Rc) / kn +
                          0.5 * trial.shear * trial.shear / ks +
                          0.5 * trial.moment * trial.moment / law.bond_rolling_stiffness(g);
    CHECK(res.released_energy == rel(expect).epsilon(1e-12));
    // The force of the breaking step is the particle part only.
    const auto cres = law.contact(g, k, 1e-6, law_t::contact_state{});
    CHECK((res.f.force - cres.f.force).norm() == 0.0);
    CHECK(res.f.moment == cres.f.moment);
  }
  SUBCASE("engine level: the ledger balances through a breakage") {
    // A free pair snapped by a tensile impulse: kinetic + bond strain energy before, kinetic +
    // released energy after.
    using free_scene =
        simulation<dim2, detect::brute_force, contact::jiang_bond<>, integrate::velocity_verlet,
                   integrate::no_damping, boundary::no_walls>;
    free_scene sim(base_params());
    sim.add_particle(vec(0, 0), r, 2700.0);
    sim.add_particle(vec(2 * r + 0.1 * r, 0), r, 2700.0);
    sim.install_bond(0, 1);
    const double m = 2700.0 * std::numbers::pi * r * r;
    const double omega = std::sqrt(kn / (m / 2));
    const double amp = 2.0 * Rt / kn;  // would reach 2 R_t: breaks on the way out
    sim.particles().velocities()[0] = vec(-amp * omega / 2, 0);
    sim.particles().velocities()[1] = vec(amp * omega / 2, 0);
    sim.set_time_step(2.0e-5 * 2 * std::numbers::pi / omega);
    sim.enable_energy_ledger();
    double bond_energy_before = 0;
    for (int s = 0; s < 20000 && sim.bond_count() == 1; ++s) {
      bond_energy_before = sim.energy().elastic_bond;
      sim.step();
    }
    REQUIRE(sim.events().size() == 1);
    const auto e = sim.energy();
    CHECK(e.elastic_bond == 0.0);
    CHECK(e.breakage_release == rel(sim.events().events()[0].released_energy).epsilon(1e-14));
    // Energy at breakage: 1/2 R_t^2 / k_b, and within one step's increment of what was stored.
    CHECK(e.breakage_release == rel(0.5 * Rt * Rt / kn).epsilon(2e-3));
    CHECK(e.breakage_release == rel(bond_energy_before).epsilon(5e-3));
    CHECK(std::abs(e.relative_residual()) < 5e-3);
  }
}

TEST_CASE("jiang bond: parameters are validated with the parameter's name") {
  using law_t = contact::jiang_bond_law<dim2>;
  auto expect_bad = [](contact::jiang_bond_params p, const char* name) {
    try {
      static_cast<void>(law_t{p});
      FAIL("accepted an invalid " << name);
    } catch (const invalid_parameter& e) {
      CHECK(e.name() == name);
    }
  };
  auto p = base_params();
  p.tensile_strength = 0;
  expect_bad(p, "jiang_bond.tensile_strength");
  p = base_params();
  p.compressive_strength = -1;
  expect_bad(p, "jiang_bond.compressive_strength");
  p = base_params();
  p.tensile_strength = 2 * p.compressive_strength;  // R_t < R_c violated
  expect_bad(p, "jiang_bond.tensile_strength");
  p = base_params();
  p.bond_width_ratio = 0;
  expect_bad(p, "jiang_bond.bond_width_ratio");
  p = base_params();
  p.bond_friction = 0;
  expect_bad(p, "jiang_bond.bond_friction");
  p = base_params();
  p.bond_rolling_coefficient = std::nan("");
  expect_bad(p, "jiang_bond.bond_rolling_coefficient");
  p = base_params();
  p.bond_normal_stiffness_ratio = -1;
  expect_bad(p, "jiang_bond.bond_normal_stiffness_ratio");
  p = base_params();
  p.kn = 0;
  expect_bad(p, "jiang_bond.kn");
  p = base_params();
  p.friction = -0.1;
  expect_bad(p, "jiang_bond.friction");
  p = base_params();
  p.normal_damping = 1.0;
  expect_bad(p, "jiang_bond.normal_damping");
  CHECK_NOTHROW(static_cast<void>(law_t{base_params()}));
}
