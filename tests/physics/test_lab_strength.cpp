// Strength of bonded rock samples in the laboratory tests (lab/uniaxial_compression.hpp,
// lab/direct_tension.hpp, lab/specimen.hpp): unbonded, weakly and strongly bonded samples of
// the same packing order their strengths as the bond strength does, the compression test stops
// after the post-peak drop and stays quasi-static, and a dog-bone specimen breaks in its
// neck, in tension, at a fraction of the compressive strength.
//
// One packing of 300 discs (the paper's PSD; multilayer under-compaction, consolidation under
// 529 kPa, bonding; the paper's basalt at t = 0, Eqs. 11-14 and Table 3) serves every sample:
// - strong: the basalt bonds (R_t = 5.8e4 N, R_c = 2.5e6 N);
// - weak:   the same bonds with R_t and R_c divided by 10 (same R_t/R_c);
// - unbonded: the same particles under the Jiang bond's particle part alone
//   (contact::linear_rolling with k_n, k_s, mu_p, beta_p of the basalt).
#include <doctest/doctest.h>

#include "lab_samples.hpp"

#include <algorithm>
#include <cmath>
#include <string>

using namespace lithodem;
using lab_samples::bonded_scene;
using lab_samples::unbonded_scene;

namespace {

const bonded_scene& strong_sample() {
  static const bonded_scene s = [] {
    bonded_scene sim(lab_samples::basalt(), damping::local{0.7});
    lab_samples::prepare(sim, 300);
    return sim;
  }();
  return s;
}

lab::compression_params ucs_params() {
  lab::compression_params p;
  p.strain_rate = 5.0;
  p.record_strain = 4e-6;  // the weak sample peaks near 1.4e-4
  p.stop.max_strain = 4e-3;
  return p;
}

template <class Sim>
lab::test_summary compress(Sim& sim, lab::compression_params p,
                           std::size_t* first_event = nullptr) {
  lab::uniaxial_compression<Sim> t(sim, lab::sample_walls(sim), p);
  t.advance();
  if (first_event) *first_event = t.first_loading_event();
  const auto s = t.summary();
  MESSAGE("  rest " << t.setup().at_rest << " after " << t.setup().rest_steps << " steps, stopped "
                    << std::string(lab::to_string(s.stopped)) << ", imbalance " << s.force_imbalance
                    << ", I " << s.inertial_number << ", records " << t.records().size());
  return s;
}

}  // namespace

TEST_CASE("unbonded, weakly and strongly bonded samples order their strengths") {
  bonded_scene strong = strong_sample();
  bonded_scene weak = strong_sample();
  contact::jiang_bond_params wp = lab_samples::basalt();
  wp.tensile_strength /= 10;
  wp.compressive_strength /= 10;
  weak.set_law_params(wp);
  contact::linear_rolling_params up;
  up.kn = wp.kn;
  up.ks = wp.ks;
  up.friction = wp.friction;
  up.rolling_coefficient = wp.rolling_coefficient;
  unbonded_scene loose(up, damping::local{0.7});
  lab_samples::copy_packing(strong_sample(), loose);

  const lab::test_summary s = compress(strong, ucs_params());
  const lab::test_summary w = compress(weak, ucs_params());
  lab::compression_params lp = ucs_params();
  lp.rest.max_steps = 20000;
  const lab::test_summary u = compress(loose, lp);
  MESSAGE("peak stress: unbonded " << u.peak.stress / 1e6 << " MPa, weak " << w.peak.stress / 1e6
                                   << " MPa at " << w.peak.strain << ", strong "
                                   << s.peak.stress / 1e6 << " MPa at " << s.peak.strain);
  // Ordering, with margins far above the scatter of the measurement (the unbonded column's
  // below, from its slower test: at 5 /s its peak is the inertia of its sides, not a strength).
  CHECK(w.peak.stress < 0.5 * s.peak.stress);
  // At a fixed R_t/R_c the strength is proportional to the bond strength (the paper's
  // Eq. 8, sigma_c = k R_t): a tenfold R_t gives a strength between 5 and 15 times higher
  // (the residual friction of the particle part adds the same to both).
  CHECK(s.peak.stress / w.peak.stress > 5.0);
  CHECK(s.peak.stress / w.peak.stress < 15.0);
  // A cohesionless column without lateral support has no static strength: it does not come
  // to rest once the lateral walls are gone, its platens do not balance, and the stress it
  // shows is inertial: a five times slower test shows less than half of it.
  CHECK(u.force_imbalance > 0.1);
  unbonded_scene slow_loose(up, damping::local{0.7});
  lab_samples::copy_packing(strong_sample(), slow_loose);
  lp.strain_rate = 1.0;
  const lab::test_summary u_slow = compress(slow_loose, lp);
  MESSAGE("unbonded at 1/s: " << u_slow.peak.stress / 1e6 << " MPa");
  CHECK(u_slow.peak.stress < 0.5 * u.peak.stress);
  // What is left at 1 /s bounds the column's strength from above: far below the weak rock's.
  CHECK(u_slow.peak.stress < 0.25 * w.peak.stress);
  // Both bonded samples stopped after the post-peak drop, breaking bonds in tension and in
  // shear-rolling.
  CHECK(s.stopped == lab::stop_reason::post_peak_drop);
  CHECK(w.stopped == lab::stop_reason::post_peak_drop);
  CHECK(s.broken_tension > 0);
  CHECK(s.broken_shear + s.broken_rolling > 0);
  CHECK(s.broken_compression == 0);  // R_c is never reached in unconfined compression
  // Same elastic network before any bond fails: E does not depend on the strength.
  REQUIRE(s.elastic_ok);
  REQUIRE(w.elastic_ok);
  CHECK(w.elastic.E == doctest::Approx(s.elastic.E).epsilon(0.1));
}

TEST_CASE("uniaxial compression of the basalt sample: quasi-static, stops after the peak, fails in "
          "bands") {
  bonded_scene sim = strong_sample();
  std::size_t first = 0;
  lab::compression_params p = ucs_params();
  lab::uniaxial_compression<bonded_scene> t(sim, lab::sample_walls(sim), p);
  t.advance();
  first = t.first_loading_event();
  const lab::test_summary s = t.summary();
  MESSAGE("E " << s.elastic.E / 1e9 << " GPa, nu " << s.elastic.nu << ", peak "
               << s.peak.stress / 1e6 << " MPa at " << s.peak.strain << ", imbalance "
               << s.force_imbalance << ", I " << s.inertial_number);
  CHECK(t.setup().at_rest);
  // The stop rule: the last record is below 70 % of the peak, the one before was not.
  const auto& r = t.records();
  REQUIRE(r.size() > 3);
  CHECK(r.back().axial_stress < 0.7 * s.peak.stress);
  CHECK(r[r.size() - 2].axial_stress >= 0.7 * s.peak.stress);
  // Quasi-static by the inertial number (the rate criterion). The end-force imbalance of a
  // 300-disc sample before its peak depends on the realisation of the (chaotic) preparation,
  // not on the rate: 0.062, 0.052 and 0.050 at 5, 2.5 and 1 /s for one realisation (bursts of
  // bond failure before the peak), 0.03-0.05 for others; the lab flags above 0.05
  // (docs/lab-tests.md), and 0.1 bounds it here.
  CHECK(s.inertial_number < 1e-3);
  CHECK(s.force_imbalance < 0.1);
  // Bonds broken during loading were counted by mode, and every event is one of them.
  CHECK(s.broken_tension + s.broken_shear + s.broken_rolling + s.broken_compression ==
        sim.events().size() - first);
  // The record is monotone in strain and starts at zero strain near the seating stress.
  CHECK(r.front().axial_strain == 0.0);
  CHECK(std::abs(r.front().axial_stress - p.seating_stress) < 0.5 * p.seating_stress);
  for (std::size_t k = 1; k < r.size(); ++k) CHECK(r[k].axial_strain > r[k - 1].axial_strain);
  // Failure is a few per cent of the bonds, concentrated: well under half of them broke.
  CHECK(s.broken_tension + s.broken_shear + s.broken_rolling < s.bonds_at_start / 2);
}

TEST_CASE("direct tension of the dog-bone specimen: fails in the neck, in tension, far below the "
          "UCS") {
  bonded_scene sim = strong_sample();
  const box<dim2> region = lab::sample_region(sim, lab::sample_walls(sim));
  const lab::dog_bone_params shape;  // the default: neck 0.5 W over 0.2 H, tapers 0.15 H
  const auto spec = lab::make_tension_specimen(sim, region, shape);
  CHECK(spec.removed_by_cut > 0);
  CHECK(sim.walls().empty());
  lab::direct_tension<bonded_scene> t(sim, spec, lab::tension_params{});
  t.advance();
  const lab::test_summary s = t.summary();
  MESSAGE("tensile strength " << s.peak.stress / 1e6 << " MPa at " << s.peak.strain << ", E "
                              << s.elastic.E / 1e9 << " GPa, broken t/s/r " << s.broken_tension
                              << "/" << s.broken_shear << "/" << s.broken_rolling << ", imbalance "
                              << s.force_imbalance);
  CHECK(s.stopped == lab::stop_reason::post_peak_drop);
  // Quasi-static by the inertial number, the end-force imbalance bounded as in the compression
  // case above: a 300-disc dog-bone that fails after a few bonds unbalances its grips by the
  // realisation, not by the rate (docs/samples.md: 0.064 and 0.056 with thinner layers; this
  // realisation breaks 3 bonds with 0.064, above the lab's 0.05 flag).
  CHECK(s.inertial_number < 1e-3);
  CHECK(s.force_imbalance < 0.1);
  // Tension failures dominate a direct tension test.
  CHECK(s.broken_tension > s.broken_shear + s.broken_rolling);
  // The crack runs through the narrowed part: most breaks lie between the ends of the tapers.
  const double H = region.hi[1] - region.lo[1];
  const double lo = spec.neck_lo - shape.taper_length * H,
               hi = spec.neck_hi + shape.taper_length * H;
  std::size_t inside = 0, total = 0;
  const auto& ev = sim.events().events();
  for (std::size_t k = t.first_loading_event(); k < ev.size(); ++k) {
    ++total;
    if (ev[k].position[1] >= lo && ev[k].position[1] <= hi) ++inside;
  }
  REQUIRE(total > 0);
  CHECK(static_cast<double>(inside) > 0.8 * static_cast<double>(total));
  // The tensile strength of rock is a fraction of its compressive strength (the paper's
  // basalt: 27.5 against 172.6 MPa). Bonded-disc models are known to give too low a ratio
  // (Potyondy & Cundall 2004: about 4 for a granite of 20); require between 2 and 30.
  bonded_scene c = strong_sample();
  const lab::test_summary u = compress(c, ucs_params());
  MESSAGE("UCS " << u.peak.stress / 1e6 << " MPa, ratio " << u.peak.stress / s.peak.stress);
  CHECK(u.peak.stress / s.peak.stress > 2.0);
  CHECK(u.peak.stress / s.peak.stress < 30.0);
}

TEST_CASE("compression of a sample copied into a fresh scene, whose detection domain was never "
          "set") {
  // A scene that never fixed or computed its domain has an empty one; the test's set-up
  // widens the domain from the walls (bench/tradeoff copies samples this way).
  using namespace lab_samples;
  bonded_scene src(basalt(), damping::local{0.7});
  prepare(src, 150);
  bonded_scene sim(basalt(), damping::local{0.7});
  copy_packing(src, sim, false);
  REQUIRE_FALSE(sim.domain().valid());
  CHECK(sim.install_bonds(0.01 * 0.65e-3) > src.particles().size());
  const sample::box_walls walls = lab::sample_walls(sim);
  const double xl = sim.wall(walls.left).point[0], xr = sim.wall(walls.right).point[0];
  const double yb = sim.wall(walls.bottom).point[1], yt = sim.wall(walls.top).point[1];
  lab::compression_params cp;
  cp.strain_rate = 10.0;
  lab::uniaxial_compression<bonded_scene> test(sim, walls, cp);
  // One sample width beyond each former side wall, half a height beyond each platen.
  const double W = xr - xl, H = yt - yb;
  CHECK(sim.domain().lo[0] == doctest::Approx(xl - W));
  CHECK(sim.domain().hi[0] == doctest::Approx(xr + W));
  CHECK(sim.domain().lo[1] == doctest::Approx(yb - 0.5 * H));
  CHECK(sim.domain().hi[1] == doctest::Approx(yt + 0.5 * H));
  test.advance();
  const lab::test_summary s = test.summary();
  CHECK(test.finished());
  CHECK(std::isfinite(s.peak.stress));
  CHECK(s.peak.stress > 1e6);  // a bonded basalt sample: tens of MPa
}

TEST_CASE("the platens reach the requested rate after the ramp, also when the ramp is shorter "
          "than a step") {
  // The speed ramps over ramp_strain and is then the full v = eps_dot H0 / 2 at each platen,
  // exactly: the last step inside the ramp must not leave the platens at a fraction of it.
  for (const double rate : {5.0, 1e5}) {
    CAPTURE(rate);
    bonded_scene sim = strong_sample();
    lab::compression_params p = ucs_params();
    p.strain_rate = rate;
    lab::uniaxial_compression<bonded_scene> t(sim, lab::sample_walls(sim), p);
    const double dt = t.setup().time_step;
    const double ramp_time = 2 * p.ramp_strain / rate;
    const double y0 = sim.wall(t.top_platen()).point.y();
    // Past the ramp (at 1e5 /s it is 4e-10 s, shorter than one step).
    const auto steps = static_cast<std::uint64_t>(ramp_time / dt) + 10;
    t.advance(steps);
    const double v = t.setup().end_velocity;
    CHECK(v == doctest::Approx(0.5 * rate * t.setup().length).epsilon(1e-15));
    // At 1e5 /s the test reaches its maximum strain within these steps and stops the platens.
    if (!t.finished()) {
      CHECK(sim.wall(t.top_platen()).velocity.y() == -v);
      CHECK(sim.wall(t.bottom_platen()).velocity.y() == v);
    }
    CHECK(sim.wall(t.top_platen()).point.y() < y0);  // the platen moved
    CHECK(t.records().back().axial_strain > 0);
  }
}
