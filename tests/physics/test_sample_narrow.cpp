// Narrow samples (100-200 discs of the paper's PSD, 3.5-5 largest diameters wide) prepare for
// every seed, with sane quality (sample/undercompaction.hpp, lab/rock_sample.hpp;
// docs/samples.md, "Narrow samples"). Each seed is another realisation of the chaotic
// preparation; the seeds are the first ten, not chosen.
#include <doctest/doctest.h>
#include <lithodem/lithodem.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>

using namespace lithodem;

namespace {
// Generation uses soft contacts (k_n = 1e8 N/m) pressed to the paper's porosity: overlaps of
// 0.05-0.3 of the smaller radius on narrow samples (worst 0.30 over 40 seeds at each of 50,
// 80, 100, 120, 150, 180, 200 and 300 discs). The scene's overlap guard stops a run at 0.5;
// before the fix, 30-disc layers held 9 % too much solid area and layers 1.6 largest
// diameters thick reached 0.47-0.6 and tripped it.
constexpr double generation_overlap_bound = 0.4;
}  // namespace

TEST_CASE("narrow samples: the under-compaction finishes for seeds 1-10 with bounded overlaps") {
  for (std::size_t n : {100u, 150u, 200u}) {
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
      CAPTURE(n);
      CAPTURE(seed);
      const auto p = lab::paper_sample(n, seed);
      const auto r = sample::multilayer_undercompaction(p);
      REQUIRE(r.sample.size() == n);
      // Layers at least min_layer_thickness (3) largest diameters thick: 2 layers at 100 and
      // 150 discs, 3 at 200 (sample height 6.9, 8.5 and 9.8 largest diameters).
      REQUIRE(r.layer_heights.size() == p.layer_count());
      CHECK(p.height / static_cast<double>(p.layer_count()) >=
            p.min_layer_thickness * p.size_distribution.d_max());
      CHECK(r.layer_heights.back() == doctest::Approx(p.height).epsilon(1e-12));
      double worst = 0;
      for (double w : r.layer_max_overlap) worst = std::max(worst, w);
      CHECK(worst < generation_overlap_bound);
      CHECK(sample::max_overlap_ratio(r.sample) < generation_overlap_bound);
      // The sizes are stratified over the whole sample: its porosity is the PSD's 0.16 within
      // the rounding of 15 sizes to n discs (0.177 at 100, 0.164 at 150, 0.157 at 200 discs).
      CHECK(r.sample.porosity() > 0.14);
      CHECK(r.sample.porosity() < 0.19);
    }
  }
}

TEST_CASE("narrow samples: a 150-disc bonded rock sample for seeds 1-10") {
  // The size of the laboratory programs' and weathering series' smoke tests.
  using scene = simulation<dim2, detect::cell_grid, contact::jiang_bond<>,
                           integrate::velocity_verlet, damping::local>;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    CAPTURE(seed);
    scene sim(lab::jiang_bond_params_from(lab::paper_basalt_micro(0.0)), damping::local{0.7});
    lab::rock_sample_params rp;
    rp.generation = lab::paper_sample(150, seed);
    const sample::consolidation_result c = lab::prepare_rock_sample(sim, rp);
    CHECK(c.top_stress == doctest::Approx(529e3).epsilon(0.01));
    CHECK(c.mechanical_ratio < 1e-3);
    const auto pk =
        sample::packing_of(sim, lab::sample_region(sim, c.walls), rp.generation.density);
    // Under the real stiffness the overlaps are those of 529 kPa (sigma d / k_n ~ 1e-5 of d;
    // measured 5e-5 to 9e-5 of the smaller radius).
    CHECK(sample::max_overlap_ratio(pk) < 1e-3);
    // Bonds per disc x 2: measured 2.75-3.01 over these seeds (3.2 at 300 discs and more:
    // the wall strips of a sample 4 discs wide hold fewer bonds); a disc without bonds on
    // average or a dense lattice's 4 would be broken samples.
    const double zb =
        2.0 * static_cast<double>(sim.bond_count()) / static_cast<double>(sim.particles().size());
    CHECK(zb > 2.5);
    CHECK(zb < 4.0);
    // Porosity: measured 0.188-0.203 (looser than the generated 0.164: consolidation
    // relieves the generation's overlaps, and the walls loosen a narrow sample).
    CHECK(pk.porosity() > 0.15);
    CHECK(pk.porosity() < 0.24);
  }
}
