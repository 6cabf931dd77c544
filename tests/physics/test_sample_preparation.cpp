// Multilayer under-compaction and vertical consolidation (sample/undercompaction.hpp,
// sample/consolidation.hpp) on small samples of the paper's PSD, and the bonded sample of the
// laboratory tests (lab/rock_sample.hpp).
#include <doctest/doctest.h>
#include <lithodem/lithodem.hpp>
#include <lithodem/sample/consolidation.hpp>
#include <lithodem/sample/homogeneity.hpp>
#include <lithodem/sample/undercompaction.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>

using namespace lithodem;

namespace {
// The paper's sample scaled down to n particles at the same aspect ratio and density.
sample::undercompaction_params small_sample(std::size_t n) {
  sample::undercompaction_params p;
  const double scale = std::sqrt(static_cast<double>(n) / 10000.0);
  p.width *= scale;
  p.height *= scale;
  p.particles = n;
  return p;
}
const sample::undercompaction_result& shared_sample() {
  static const auto r = sample::multilayer_undercompaction(small_sample(600));
  return r;
}
}  // namespace

TEST_CASE("under-compaction fills the sample uniformly and jammed") {
  const auto p = small_sample(600);
  const auto& r = shared_sample();
  REQUIRE(r.sample.size() == 600);
  CHECK(r.layer_heights.size() == p.layer_count());
  CHECK(r.layer_heights.back() == doctest::Approx(p.height).epsilon(1e-12));
  // Every centre inside the sample. The generation's soft contacts (k_n = 1e8 N/m) let the
  // platen press the lower layers to the paper's porosity with overlaps of a few per cent of
  // the radius; consolidate() removes them at hand-over (checked below), so only the
  // centres are bounded here.
  for (std::size_t k = 0; k < r.sample.size(); ++k) {
    const auto& x = r.sample.positions[k];
    CHECK(x[0] > 0);
    CHECK(x[0] < p.width);
    CHECK(x[1] > 0);
    CHECK(x[1] < p.height);
  }
  const auto h = sample::measure_homogeneity(r.sample, p.layer_count(), 3, 6);
  MESSAGE("porosity " << h.porosity << ", layer void ratio cov " << h.layers.cov()
                      << ", sub-region cov " << h.cells.cov());
  // The region's porosity from exact areas equals the one from the particle count.
  CHECK(h.porosity == doctest::Approx(r.sample.porosity()).epsilon(2e-3));
  // Bounds: layers of ~120 discs differ by sampling noise and the wall effect at the top
  // and bottom strips, 0.02-0.12 from seed to seed (docs/samples.md, "Preparation time"), so
  // the uniformity bound is on the mean over seeds 1-4: 8 % on the void ratio is a loose but
  // meaningful bound (a gravity-deposited column without under-compaction shows a clear
  // trend above it); each seed within 12 %.
  CHECK(h.cells.cov() < 0.25);
  double mean_layer_cov = 0;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    auto ps = p;
    ps.seed = seed;
    const auto rs = seed == 1 ? r : sample::multilayer_undercompaction(ps);
    const double cov = sample::measure_homogeneity(rs.sample, p.layer_count(), 3, 6).layers.cov();
    MESSAGE("seed " << seed << ": layer void ratio cov " << cov);
    CHECK(cov < 0.12);
    mean_layer_cov += 0.25 * cov;
  }
  CHECK(mean_layer_cov < 0.08);
  // Jammed: mean coordination of the generated packing above 3 (isostatic for frictional
  // discs is between 3 and 4).
  std::size_t contacts = 0;
  for (std::size_t a = 0; a < r.sample.size(); ++a)
    for (std::size_t b = a + 1; b < r.sample.size(); ++b)
      if ((r.sample.positions[a] - r.sample.positions[b]).norm() <
          r.sample.radii[a] + r.sample.radii[b])
        ++contacts;
  CHECK(2.0 * static_cast<double>(contacts) / 600.0 > 3.0);
}

TEST_CASE("under-compaction numbers the discs along space (rows of a layer), not in placement "
          "order") {
  // The engine visits pairs in id order: ids that follow space keep a pair's two particles
  // close in memory (docs/performance.md, "Particle order"). Measured on this 600-disc sample
  // (width 8.5 d_max): a mean step between consecutive ids of 1.16 d_max and a mean id
  // distance of 14.9 between touching discs (0.025 N); the random placement order gave 3.40 d_max
  // and 48.1 (0.080 N) on an earlier realisation. The bounds sit between the two.
  const auto p = small_sample(600);
  const auto& r = shared_sample();
  const auto& x = r.sample.positions;
  double step = 0;
  for (std::size_t k = 1; k < x.size(); ++k) step += (x[k] - x[k - 1]).norm();
  step /= static_cast<double>(x.size() - 1);
  double id_distance = 0;
  std::size_t touching = 0;
  for (std::size_t a = 0; a < x.size(); ++a)
    for (std::size_t b = a + 1; b < x.size(); ++b)
      if ((x[a] - x[b]).norm() < r.sample.radii[a] + r.sample.radii[b]) {
        id_distance += static_cast<double>(b - a);
        ++touching;
      }
  id_distance /= static_cast<double>(touching);
  const double d_max = p.size_distribution.d_max();
  MESSAGE("mean step " << step / d_max << " d_max, mean id distance of touching discs "
                       << id_distance);
  CHECK(step < 2 * d_max);
  CHECK(id_distance < 0.05 * static_cast<double>(x.size()));
}

TEST_CASE("consolidation reaches 529 kPa within 1 % and keeps the contact network") {
  using scene = simulation<dim2, detect::cell_grid, contact::linear_rolling,
                           integrate::velocity_verlet, damping::local>;
  contact::linear_rolling_params lp;
  lp.kn = 1e11;  // of the order of the paper's basalt contact stiffness (docs/weathering.md)
  lp.ks = 0.7e11;
  lp.friction = 1.0;
  lp.rolling_coefficient = 1.5;
  scene sim(lp, integrate::local_damping{0.7});
  const auto c = sample::consolidate(sim, shared_sample().sample);
  CHECK(c.top_stress == doctest::Approx(529e3).epsilon(0.01));
  CHECK(c.bottom_stress == doctest::Approx(529e3).epsilon(0.01));
  CHECK(sim.wall(c.walls.top).stress() == doctest::Approx(529e3).epsilon(0.01));
  // One-dimensional (fixed lateral walls) loading of a dense frictional packing: at-rest
  // coefficient K0 well below 1 (Jaky: 1 - sin(phi) ~ 0.3-0.5 for phi of 30-45 degrees).
  const double k0 = c.lateral_stress / c.top_stress;
  MESSAGE("K0 = " << k0 << ", coordination " << 2.0 * sim.touching_contacts() / 600.0);
  CHECK(k0 > 0.2);
  CHECK(k0 < 0.8);
  CHECK(2.0 * static_cast<double>(sim.touching_contacts()) / 600.0 > 2.0);
  CHECK(c.mechanical_ratio < 1e-3);
  // Under the real stiffness the overlaps are those of 529 kPa: sigma d / k_n ~ 1e-5 of d.
  double max_overlap = 0;
  const auto& x = sim.particles().positions();
  const auto& rad = sim.particles().radii();
  for (std::size_t a = 0; a < x.size(); ++a)
    for (std::size_t b = a + 1; b < x.size(); ++b)
      max_overlap = std::max(max_overlap,
                             (rad[a] + rad[b] - (x[a] - x[b]).norm()) / std::min(rad[a], rad[b]));
  CHECK(max_overlap < 1e-3);
  CHECK_THROWS_AS(sample::consolidate(sim, shared_sample().sample),
                  invalid_parameter);  // not empty
}

TEST_CASE("the lab rock sample is consolidated to 529 kPa within 1 %, bonded, and its porosity is "
          "bounded") {
  // The sample of the laboratory tests (lab::prepare_rock_sample: its 10 % pressure match,
  // the Jiang bond with the paper's basalt, bonds at gaps up to 1 % of the mean radius).
  using scene = simulation<dim2, detect::cell_grid, contact::jiang_bond<>,
                           integrate::velocity_verlet, damping::local>;
  scene sim(lab::jiang_bond_params_from(lab::paper_basalt_micro(0.0)), damping::local{0.7});
  lab::rock_sample_params rp;
  rp.generation = lab::paper_sample(300);
  const sample::consolidation_result c = lab::prepare_rock_sample(sim, rp);
  CHECK(c.top_stress == doctest::Approx(529e3).epsilon(0.01));
  CHECK(c.bottom_stress == doctest::Approx(529e3).epsilon(0.01));
  CHECK(sim.wall(c.walls.top).stress() == doctest::Approx(529e3).epsilon(0.01));
  CHECK(sim.wall(c.walls.bottom).stress() == doctest::Approx(529e3).epsilon(0.01));
  CHECK(c.mechanical_ratio < 1e-3);
  // Bonded coordination: 3.2 at the 1 % installation gap (docs/samples.md); between the
  // touching pairs alone (about 1.8 per disc at 529 kPa) and the 4 of a dense 2D packing.
  const double zb =
      2.0 * static_cast<double>(sim.bond_count()) / static_cast<double>(sim.particles().size());
  const auto h = sample::measure_homogeneity(
      sample::packing_of(sim, lab::sample_region(sim, c.walls), rp.generation.density), 5, 3, 6);
  MESSAGE("stress top/bottom " << c.top_stress << " / " << c.bottom_stress << " Pa, lateral "
                               << c.lateral_stress << " Pa, bonds per disc x 2: " << zb
                               << ", porosity " << h.porosity << ", layer void ratio cov "
                               << h.layers.cov() << ", sub-region cov " << h.cells.cov());
  CHECK(zb > 2.5);
  CHECK(zb < 4.0);
  // Porosity near the 0.16 at which the paper's PSD fills the paper's sample
  // (psd::paper_porosity); a 300-disc sample is looser by its wall strips (about one
  // diameter of a rigid wall in a sample 12 discs wide), so the bound is 0.12-0.22.
  CHECK(h.porosity > 0.12);
  CHECK(h.porosity < 0.22);
  // Spread: strips 5 discs high and 18 cells of about 17 discs, the top and bottom strips
  // also loosened by the walls (docs/samples.md: layer cov 0.105 at 300 discs, 0.021 at
  // 2000): looser bounds than for the 600-disc generated packing above.
  CHECK(h.layers.cov() < 0.15);
  CHECK(h.cells.cov() < 0.25);
}

TEST_CASE("the fast preparation keeps the quality of the slow one (docs/samples.md, 'Preparation "
          "time')") {
  // The defaults (100 g deposition, platen at 0.01 r_min per step, pressure matching at 10 x
  // stage 1's stress to 30 % and a mechanical ratio of 1e-2) against the slow path they
  // replaced (1 g, 0.005, 1 x, 10 % and 1e-3): the same
  // consolidation target and at-rest criterion, and the bounds of the issue that asked for
  // the speed-up: porosity within 0.01, bonds per disc within 5 %, layer CoV <= 0.15, cell
  // CoV <= 0.25, both platens within 1 % of 529 kPa. 1000 discs, seeds 1 and 2.
  using scene = simulation<dim2, detect::cell_grid, contact::jiang_bond<>,
                           integrate::velocity_verlet, damping::local>;
  struct quality {
    double top, bottom, ratio, porosity, layer_cov, cell_cov, bonds_per_disc;
  };
  auto prepare = [](const lab::rock_sample_params& rp) {
    scene sim(lab::jiang_bond_params_from(lab::paper_basalt_micro(0.0)), damping::local{0.7});
    const sample::consolidation_result c = lab::prepare_rock_sample(sim, rp);
    const auto h = sample::measure_homogeneity(
        sample::packing_of(sim, lab::sample_region(sim, c.walls), rp.generation.density), 5, 3, 6);
    return quality{c.top_stress,
                   c.bottom_stress,
                   c.mechanical_ratio,
                   h.porosity,
                   h.layers.cov(),
                   h.cells.cov(),
                   2.0 * static_cast<double>(c.bonds) /
                       static_cast<double>(sim.particles().size())};
  };
  for (std::uint64_t seed : {1u, 2u}) {
    lab::rock_sample_params fast;
    fast.generation = lab::paper_sample(1000, seed);
    lab::rock_sample_params slow = fast;
    slow.generation.gravity = 9.81;
    slow.generation.platen_step = 0.005;
    slow.consolidation.match_fraction = 1.0;
    slow.consolidation.match_tolerance = 0.1;
    slow.consolidation.match_mechanical_ratio = 1e-3;
    const quality f = prepare(fast), s = prepare(slow);
    MESSAGE("seed " << seed << ": porosity " << f.porosity << " / " << s.porosity
                    << " (fast / slow), bonds per disc " << f.bonds_per_disc << " / "
                    << s.bonds_per_disc << ", layer cov " << f.layer_cov << " / " << s.layer_cov
                    << ", cell cov " << f.cell_cov << " / " << s.cell_cov);
    for (const quality& q : {f, s}) {
      CHECK(q.top == doctest::Approx(529e3).epsilon(0.01));
      CHECK(q.bottom == doctest::Approx(529e3).epsilon(0.01));
      CHECK(q.ratio < 1e-3);
      CHECK(q.layer_cov <= 0.15);
      CHECK(q.cell_cov <= 0.25);
    }
    CHECK(std::abs(f.porosity - s.porosity) <= 0.01);
    CHECK(f.bonds_per_disc == doctest::Approx(s.bonds_per_disc).epsilon(0.05));
  }
}
