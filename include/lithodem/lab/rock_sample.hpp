/// \file rock_sample.hpp
/// \brief The bonded rock sample of the weathering paper (section 3.2) in one call: the
/// multilayer under-compaction method, vertical consolidation under 529 kPa and bond
/// installation (sample/), at the paper's size or scaled to fewer particles; and the region
/// of a prepared (or loaded) sample.
///
/// A prepared sample is saved with io::save_checkpoint() right after prepare_rock_sample()
/// (particles, contacts, bonds and their states, walls) and loaded with
/// io::load_checkpoint() into a scene of the same type and law; sample_walls() and
/// sample_region() then recover what the tests need from the walls, which the checkpoint
/// holds.
#ifndef LITHODEM_LAB_ROCK_SAMPLE_HPP
#define LITHODEM_LAB_ROCK_SAMPLE_HPP

#include <lithodem/core/box.hpp>
#include <lithodem/core/error.hpp>
#include <lithodem/core/space.hpp>
#include <lithodem/sample/consolidation.hpp>
#include <lithodem/sample/undercompaction.hpp>

#include <cmath>
#include <cstdint>
#include <functional>
#include <string>

namespace lithodem::lab {

/// The paper's sample (10,000 discs in 6.9 cm x 13.8 cm, section 3.2) scaled to \p particles
/// discs: both sides scaled by sqrt(particles / 10000), so that aspect ratio, PSD and
/// porosity stay the paper's. \throws invalid_parameter for fewer than 50 particles (a
/// sample narrower than a few particle diameters is not a rock sample).
inline sample::undercompaction_params paper_sample(std::size_t particles, std::uint64_t seed = 1) {
  if (particles < 50)
    throw invalid_parameter("paper_sample.particles", static_cast<double>(particles), ">= 50");
  sample::undercompaction_params p;
  const double scale = std::sqrt(static_cast<double>(particles) / 10000.0);
  p.width *= scale;
  p.height *= scale;
  p.particles = particles;
  p.seed = seed;
  return p;
}

/// How a bonded rock sample is made: generation, consolidation and bond installation.
struct rock_sample_params {
  sample::undercompaction_params generation = paper_sample(10000);  ///< the packing (UCM)
  sample::consolidation_params consolidation = defaults();          ///< 529 kPa, bonding
  /// Bonds are installed at every pair whose gap is at most this fraction of the mean
  /// radius (the installation gap of PFC's bonded-particle models), >= 0. At 529 kPa the
  /// overlaps of the paper's stiffness are ~1e-5 of a radius, so a packing near jamming
  /// touches at few contacts (coordination ~2 in 2D); 0.01 bonds the near-contacts too
  /// (coordination ~3.2, docs/samples.md).
  double bond_gap_ratio = 0.01;

  /// The consolidation defaults of a lab sample: sample::consolidation_params with a 30 %
  /// pressure match at a mechanical ratio of 1e-2 (many times faster than 1 % at 1e-3 near
  /// jamming; the consolidation stages set the final state to their own 0.5 % and 1e-3
  /// anyway, docs/samples.md, "Preparation time").
  static sample::consolidation_params defaults() {
    sample::consolidation_params c;
    c.match_tolerance = 0.3;
    c.match_mechanical_ratio = 1e-2;
    return c;
  }
  /// \throws invalid_parameter naming the bad field.
  void validate() const {
    generation.validate();
    consolidation.validate();
    check::non_negative("rock_sample.bond_gap_ratio", bond_gap_ratio);
  }
};

/// Generates (multilayer under-compaction), consolidates and bonds a sample in the empty
/// scene \p sim (the consolidation's generation field is replaced by p.generation, which made
/// the packing, and its bond gap by p.bond_gap_ratio x the mean radius of the packing).
template <class Sim>
sample::consolidation_result prepare_rock_sample(
    Sim& sim, const rock_sample_params& p,
    const std::function<void(const std::string&)>& report = {}) {
  p.validate();
  const sample::undercompaction_result ucm =
      sample::multilayer_undercompaction(p.generation, report);
  sample::consolidation_params c = p.consolidation;
  c.generation = p.generation;
  double r_mean = 0;
  for (double r : ucm.sample.radii) r_mean += r;
  r_mean /= static_cast<double>(ucm.sample.size());
  c.bond_gap_tolerance = p.bond_gap_ratio * r_mean;
  return sample::consolidate(sim, ucm.sample, c, report);
}

/// The wall indices of a consolidated sample (sample::consolidate() adds bottom, top, left,
/// right in this order). \throws invalid_parameter if the scene does not have these four walls.
template <class Sim>
sample::box_walls sample_walls(const Sim& sim) {
  static_assert(Sim::has_walls, "sample_walls: a scene with walls");
  const sample::box_walls w;
  if (sim.walls().size() != 4)
    throw invalid_parameter("sample_walls: number of walls",
                            static_cast<double>(sim.walls().size()),
                            "4 (bottom, top, left, right of a consolidated sample)");
  auto expect = [&](std::size_t k, double nx, double ny, const char* name) {
    const auto& n = sim.wall(k).normal;
    if (std::abs(static_cast<double>(n[0]) - nx) > 1e-12 ||
        std::abs(static_cast<double>(n[1]) - ny) > 1e-12)
      throw invalid_parameter(std::string("sample_walls: wall ") + std::to_string(k) + " (" + name +
                                  ") normal x",
                              static_cast<double>(n[0]),
                              "the normal of a consolidated sample's " + std::string(name) +
                                  " wall");
  };
  expect(w.bottom, 0, 1, "bottom");
  expect(w.top, 0, -1, "top");
  expect(w.left, 1, 0, "left");
  expect(w.right, -1, 0, "right");
  return w;
}

/// The rectangle between the four walls of a consolidated sample (m).
template <class Sim>
box<dim2> sample_region(const Sim& sim, const sample::box_walls& w) {
  using vec = dim2::vec;
  return box<dim2>{vec(sim.wall(w.left).point[0], sim.wall(w.bottom).point[1]),
                   vec(sim.wall(w.right).point[0], sim.wall(w.top).point[1])};
}

}  // namespace lithodem::lab

#endif
