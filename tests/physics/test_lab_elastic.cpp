// Laboratory tests on a linear-elastic bonded sample (lab/uniaxial_compression.hpp,
// lab/direct_tension.hpp): the modulus from compression equals the one from tension, E and nu
// do not depend on the loading rate, and nothing breaks.
//
// The sample: 300 discs of the paper's PSD, prepared by the library (multilayer
// under-compaction, consolidation under 529 kPa, bonding) with the paper's basalt stiffness
// and unbreakable bonds, then made linear elastic (tests/support/lab_samples.hpp): the
// particle part of the Jiang contact, which carries no tension, is kept out of action by a
// 1 % gap, so that the bonds are the same springs in tension and compression. The Jiang bond
// itself is bimodular (in compression the particle spring works beside the bond, in tension
// only the bond), which is why the comparison needs this sample.
//
// The modulus compared is the gauge modulus (stress over the strain between two bands of
// particles inside the sample, lab/gauges.hpp), over the same heights in both tests: the
// platen strain of the compression test also contains the compliance of the platen contacts
// (unbonded, one layer of particles against a rigid wall), which belongs to the test set-up
// and not to the material; it is checked to lower the platen modulus, as it must.
#include <doctest/doctest.h>

#include "lab_samples.hpp"

#include <cmath>

using namespace lithodem;
using lab_samples::bonded_scene;

namespace {

// The prepared sample, made once per test program and copied for every test.
const bonded_scene& elastic_sample() {
  static const bonded_scene s = [] {
    bonded_scene sim(lab_samples::unbreakable(lab_samples::basalt()), damping::local{0.7});
    lab_samples::prepare(sim, 300);
    lab_samples::make_linear_elastic(sim);
    return sim;
  }();
  return s;
}

// Both tests measure over the middle 35 % of the sample height: compression gauge bands at
// (1 -/+ 0.35)/2 of the platen distance; a rectangular tension specimen with grips of
// 0.15 H, whose "neck" is the middle half of the 0.7 H between the grips.
constexpr double gauge_fraction = 0.35;
constexpr double max_strain = 1e-3;

lab::test_summary compress(double rate) {
  bonded_scene sim = elastic_sample();
  lab::compression_params p;
  p.strain_rate = rate;
  p.record_strain = 2.5e-5;
  p.stop.max_strain = max_strain;
  p.gauge_fraction = gauge_fraction;
  // The shrunk particles meet the platens with gaps of up to 1 % of a radius: seat them
  // under 1 MPa (2 % of the final stress) so that the platen contacts are closed.
  p.seating_stress = 1e6;
  lab::uniaxial_compression<bonded_scene> t(sim, lab::sample_walls(sim), p);
  t.advance();
  REQUIRE(t.stopped() == lab::stop_reason::max_strain);
  CHECK(sim.events().size() == 0);
  return t.summary();
}

lab::test_summary pull(double rate) {
  bonded_scene sim = elastic_sample();
  lab::dog_bone_params shape;
  shape.neck_width = 1.0;  // rectangular
  shape.grip_length = 0.15;
  const auto spec =
      lab::make_tension_specimen(sim, lab::sample_region(sim, lab::sample_walls(sim)), shape);
  CHECK(spec.removed_by_cut == 0);
  lab::tension_params p;
  p.strain_rate = rate;
  p.record_strain = 2.5e-5;
  p.stop.max_strain = max_strain;
  p.gauge_fraction = 1.0;
  lab::direct_tension<bonded_scene> t(sim, spec, p);
  t.advance();
  REQUIRE(t.stopped() == lab::stop_reason::max_strain);
  CHECK(sim.events().size() == 0);
  return t.summary();
}

}  // namespace

TEST_CASE("linear-elastic bonded sample: E from compression equals E from tension within 5 %") {
  // 2.5 /s: at 5 /s the end-force imbalance of some sample realisations (the preparation is
  // chaotic: a change of rounding anywhere gives another packing) reaches 0.096 and bends the
  // stress-strain line to r^2 = 0.99983; at 2.5 /s the same sample gives 0.018 and 0.99998.
  const lab::test_summary c = compress(2.5);
  const lab::test_summary t = pull(2.5);
  REQUIRE(c.elastic_ok);
  REQUIRE(t.elastic_ok);
  MESSAGE("compression: E_gauge " << c.elastic.E_gauge / 1e9 << " GPa, E_platen "
                                  << c.elastic.E / 1e9 << " GPa, nu_gauge " << c.elastic.nu_gauge
                                  << ", imbalance " << c.force_imbalance);
  MESSAGE("tension:     E_gauge " << t.elastic.E_gauge / 1e9 << " GPa, E_grip " << t.elastic.E / 1e9
                                  << " GPa, nu_gauge " << t.elastic.nu_gauge << ", imbalance "
                                  << t.force_imbalance);
  CHECK(c.elastic.E_gauge == doctest::Approx(t.elastic.E_gauge).epsilon(0.05));
  // Linear: the stress-gauge strain line fits to r^2 > 0.9999 in both (a bimodular or
  // breaking sample would bend it).
  CHECK(c.elastic.r_squared_gauge > 0.9999);
  CHECK(t.elastic.r_squared_gauge > 0.9999);
  // The platen contacts add compliance: the platen modulus is lower than the gauge modulus.
  CHECK(c.elastic.E < c.elastic.E_gauge);
  // Quasi-static: both ends carry the same force, the grips within 1 %; the platens within
  // 10 % (their contacts with the shrunk particles close during the first 1e-4 of strain,
  // unevenly at the two ends), and within 2 % at the peak.
  CHECK(t.force_imbalance < 0.01);
  CHECK(c.force_imbalance < 0.1);
  CHECK(c.force_imbalance_at_peak < 0.02);
  CHECK(c.inertial_number < 1e-3);
  // Poisson's ratio of a bonded 2D disc packing is positive and below the 2D bound of 1.
  CHECK(c.elastic.nu_gauge > 0.05);
  CHECK(c.elastic.nu_gauge < 0.5);
  CHECK(t.elastic.nu_gauge == doctest::Approx(c.elastic.nu_gauge).epsilon(0.3));
}

TEST_CASE("linear-elastic bonded sample: E and nu do not change when the loading rate is halved") {
  const lab::test_summary fast = compress(5.0);
  const lab::test_summary slow = compress(2.5);
  REQUIRE(fast.elastic_ok);
  REQUIRE(slow.elastic_ok);
  MESSAGE("E_platen " << fast.elastic.E / 1e9 << " / " << slow.elastic.E / 1e9 << " GPa, E_gauge "
                      << fast.elastic.E_gauge / 1e9 << " / " << slow.elastic.E_gauge / 1e9
                      << " GPa, nu " << fast.elastic.nu << " / " << slow.elastic.nu << ", nu_gauge "
                      << fast.elastic.nu_gauge << " / " << slow.elastic.nu_gauge);
  // Bounds: 1 % on the moduli; 0.02 on Poisson's ratio, whose lateral strain comes from the
  // few outermost particles of each side and is the noisiest measurement.
  CHECK(slow.elastic.E == doctest::Approx(fast.elastic.E).epsilon(0.01));
  CHECK(slow.elastic.E_gauge == doctest::Approx(fast.elastic.E_gauge).epsilon(0.01));
  CHECK(std::abs(slow.elastic.nu - fast.elastic.nu) < 0.02);
  CHECK(std::abs(slow.elastic.nu_gauge - fast.elastic.nu_gauge) < 0.02);
  // Halving the rate halves the inertial number.
  CHECK(slow.inertial_number == doctest::Approx(0.5 * fast.inertial_number).epsilon(0.05));
}
