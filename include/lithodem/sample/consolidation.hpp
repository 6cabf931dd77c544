/// \file consolidation.hpp
/// \brief Vertical consolidation of a 2D packing between servo-controlled top and bottom
/// walls, with fixed lateral walls, followed by bond installation at the contacts.
///
/// The paper (section 3.2): "Bonds were subsequently assigned to the contacts during the
/// vertical consolidation process, in which a vertical stress of 529 kPa was applied by moving
/// top and bottom rigid walls towards each other." consolidate() loads the packing into a
/// scene of the test's own contact law (so the overlaps correspond to the real stiffness),
/// servo-controls both walls to the target stress until the stress is within tolerance and
/// the sample is at rest, then installs stress-free bonds at every contact (gap <= tolerance)
/// when the law carries bonds. The walls stay in place; a laboratory test decides what to do
/// with them next.
#ifndef LITHODEM_SAMPLE_CONSOLIDATION_HPP
#define LITHODEM_SAMPLE_CONSOLIDATION_HPP

#include <lithodem/boundary/wall.hpp>
#include <lithodem/contact/pair.hpp>
#include <lithodem/core/error.hpp>
#include <lithodem/core/units.hpp>
#include <lithodem/sample/equilibrate.hpp>
#include <lithodem/sample/packing.hpp>
#include <lithodem/sample/undercompaction.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace lithodem::sample {

/// Parameters of the vertical consolidation.
struct consolidation_params {
  double vertical_stress =
      529.0 * units::kPa;           ///< target vertical stress (Pa), the paper's 529 kPa
  double tolerance = 0.005;         ///< relative stress tolerance of top and bottom walls
  double relaxation = 0.2;          ///< servo relaxation factor (0, 1]
  double max_wall_step = 1e-5;      ///< servo speed limit: wall advance per step / smallest radius
  double isotropic_fraction = 0.1;  ///< stage 1 isotropic stress / vertical_stress, (0, 1]
  bool match_pressure = true;  ///< first bring the packing to stress/k_n in its generation scene
  /// Relative stress tolerance of that pressure matching, (0, 1). The consolidation stages
  /// set the final stress to `tolerance` anyway; a looser match (0.1) is many times faster
  /// near jamming (stress/k_n ~ 1e-6), where the walls creep to their target.
  double match_tolerance = 0.01;
  /// The matched stress over stage 1's target, in [1, 1e4]: the packing is handed over at
  /// this multiple of stage 1's stress and stage 1 unloads the rest with the real contacts.
  /// Near jamming the generation's low-friction packing rearranges under its walls, and
  /// matching it at stage 1's own stress (1) takes 5-10 times the steps of matching at 10 x
  /// (docs/samples.md, "Preparation time").
  double match_fraction = 10.0;
  /// Mechanical ratio below which the matched packing counts as at rest, (0, 1). Stage 1
  /// brings the handed-over packing to rest with the real contacts anyway (below
  /// `mechanical_ratio`), so the match may end earlier (lab::rock_sample_params: 1e-2).
  double match_mechanical_ratio = 1e-3;
  undercompaction_params generation;  ///< the generation scene (stiffness, friction, damping)
  double time_step_safety = 0.5;      ///< time step / critical-step estimate
  double bond_gap_tolerance = 0.0;    ///< bonds at pairs with gap <= this (m)
  std::uint64_t check_every = 200;    ///< steps between convergence checks
  std::uint64_t max_steps = 3000000;  ///< give up (throw) after this many steps
  double mechanical_ratio = 1e-3;     ///< at rest: mean resultant / mean contact force below this

  /// Throws invalid_parameter naming the first bad parameter.
  void validate() const {
    check::positive("consolidation.vertical_stress", vertical_stress);
    check::in_open("consolidation.tolerance", tolerance, 0.0, 1.0);
    check::in_closed("consolidation.relaxation", relaxation, 1e-6, 1.0);
    check::positive("consolidation.max_wall_step", max_wall_step);
    check::in_closed("consolidation.time_step_safety", time_step_safety, 1e-6, 1.0);
    check::non_negative("consolidation.bond_gap_tolerance", bond_gap_tolerance);
    if (check_every == 0) throw invalid_parameter("consolidation.check_every", 0, ">= 1");
    check::positive("consolidation.mechanical_ratio", mechanical_ratio);
    check::in_closed("consolidation.isotropic_fraction", isotropic_fraction, 1e-6, 1.0);
    check::in_open("consolidation.match_tolerance", match_tolerance, 0.0, 1.0);
    check::in_closed("consolidation.match_fraction", match_fraction, 1.0, 1e4);
    check::in_open("consolidation.match_mechanical_ratio", match_mechanical_ratio, 0.0, 1.0);
  }
};

/// Indices of the four walls consolidate() creates.
struct box_walls {
  std::size_t bottom = 0;  ///< floor, normal +y
  std::size_t top = 1;     ///< top wall, normal -y
  std::size_t left = 2;    ///< left wall, normal +x
  std::size_t right = 3;   ///< right wall, normal -x
};

/// Result of consolidate().
struct consolidation_result {
  box_walls walls;              ///< wall indices
  double top_stress = 0;        ///< final stress on the top wall (Pa)
  double bottom_stress = 0;     ///< final stress on the bottom wall (Pa)
  double lateral_stress = 0;    ///< mean final stress on the lateral walls (Pa)
  double width = 0;             ///< sample width between the lateral walls (m)
  double height = 0;            ///< sample height between the walls (m)
  std::size_t bonds = 0;        ///< bonds installed
  std::uint64_t steps = 0;      ///< time steps taken
  double mechanical_ratio = 0;  ///< mechanical ratio at the end
};

/// Consolidates \p p in the (empty) scene \p sim, then installs bonds if the law has them.
/// \throws lithodem::error if the stress does not converge within max_steps.
template <class Sim>
consolidation_result consolidate(Sim& sim, const packing<typename Sim::space_type>& p,
                                 const consolidation_params& c = {},
                                 const std::function<void(const std::string&)>& report = {}) {
  static_assert(Sim::dim == 2, "consolidate: 2D samples");
  static_assert(Sim::has_walls, "consolidate: the scene needs walls (boundary::rigid_walls)");
  c.validate();
  if (sim.particles().size() != 0)
    throw invalid_parameter("consolidate: particles already in the scene",
                            static_cast<double>(sim.particles().size()), "0 (an empty scene)");
  using vec = typename Sim::vec;
  using wall = typename Sim::wall_type;
  // The packing comes from a generation with softer contacts. Bring it, in that soft scene,
  // to the same dimensionless pressure stress / k_n as the target state, so that the real
  // stiffness turns it into (nearly) the target stress with the same contact network.
  // Without this step the hand-over starts tens of times above the target, and unloading
  // opens all but the strongest force chains, leaving floating particles.
  double kn_real = 0;
  {
    contact::pair_geometry<typename Sim::space_type> g{};
    const double r = 0.5 * (*std::min_element(p.radii.begin(), p.radii.end()) +
                            *std::max_element(p.radii.begin(), p.radii.end()));
    g.normal = vec::UnitX();
    g.distance = 2 * r;
    g.radius_i = g.radius_j = g.radius_common = g.radius_min = g.lever_i = g.lever_j = r;
    g.mass_eff = 1;
    kn_real = static_cast<double>(sim.law().stiffness(g).normal);
  }
  const packing<typename Sim::space_type> q =
      c.match_pressure
          ? compress_isotropic(p,
                               c.match_fraction * c.isotropic_fraction * c.vertical_stress *
                                   c.generation.stiffness / kn_real,
                               c.generation, c.match_mechanical_ratio, c.max_steps,
                               c.match_tolerance, report)
          : p;
  add_to(sim, q);
  const double W = q.region.extent()[0], H = q.region.extent()[1];
  const vec lo = q.region.lo;
  consolidation_result out;
  out.walls.bottom = sim.add_wall(wall::plane(lo, vec(0, 1)));
  out.walls.top = sim.add_wall(wall::plane(vec(lo[0], lo[1] + H), vec(0, -1)));
  out.walls.left = sim.add_wall(wall::plane(lo, vec(1, 0)));
  out.walls.right = sim.add_wall(wall::plane(vec(lo[0] + W, lo[1]), vec(-1, 0)));
  for (std::size_t k : {out.walls.bottom, out.walls.top}) {
    auto& w = sim.wall(k);
    w.control = boundary::wall_control::servo;
    w.relaxation = c.relaxation;
    w.area = W;
  }
  const double rmax = *std::max_element(q.radii.begin(), q.radii.end());
  sim.set_domain(box<typename Sim::space_type>{vec(lo[0] - 2 * rmax, lo[1] - 0.5 * H),
                                               vec(lo[0] + W + 2 * rmax, lo[1] + 1.5 * H)});
  sim.set_time_step_from_critical(c.time_step_safety);
  const double r_min = *std::min_element(q.radii.begin(), q.radii.end());
  auto limit_speed = [&] {
    for (auto& w : sim.walls()) w.max_speed = c.max_wall_step * r_min / sim.time_step();
  };
  limit_speed();
  // Stage 1: all four walls servo-controlled to isotropic_fraction x the target. The packing comes
  // from a generation with other (softer) contacts, so under the real stiffness it starts far
  // above the target stress; this stage lets the locked-in stresses relax instead of being
  // trapped by fixed lateral walls. The wall speed is capped (max_wall_step) so that the
  // unloading stays quasi-static: a fast release sends an unloading wave through the sample
  // that throws particles apart and leaves a loose network of a few force chains.
  // Stage 2: lateral walls fixed, top and bottom walls servo-controlled: the paper's vertical
  // consolidation, which builds the at-rest lateral stress.
  for (int stage = 1; stage <= 2; ++stage) {
    const double target = stage == 1 ? c.isotropic_fraction * c.vertical_stress : c.vertical_stress;
    for (std::size_t k : {out.walls.bottom, out.walls.top}) sim.wall(k).target_stress = target;
    for (std::size_t k : {out.walls.left, out.walls.right}) {
      auto& w = sim.wall(k);
      w.control = stage == 1 ? boundary::wall_control::servo : boundary::wall_control::velocity;
      w.velocity = vec::Zero();
      w.target_stress = target;
      w.relaxation = c.relaxation;
    }
    std::uint64_t checks = 0, stage_steps = 0;
    bool converged = false;
    while (!converged && stage_steps < c.max_steps) {
      sim.run(c.check_every);
      stage_steps += c.check_every;
      const double h = sim.wall(out.walls.top).point[1] - sim.wall(out.walls.bottom).point[1];
      const double w = sim.wall(out.walls.right).point[0] - sim.wall(out.walls.left).point[0];
      sim.wall(out.walls.left).area = h;
      sim.wall(out.walls.right).area = h;
      sim.wall(out.walls.top).area = w;
      sim.wall(out.walls.bottom).area = w;
      if (++checks % 10 == 0) {
        sim.set_time_step_from_critical(c.time_step_safety);
        limit_speed();
      }
      auto near = [&](std::size_t k) {
        return std::abs(sim.wall(k).stress() - target) <= c.tolerance * target;
      };
      // A progress line every 100,000 steps: at the paper's size a stage takes many of them.
      if (report && stage_steps / 100000 != (stage_steps - c.check_every) / 100000) {
        report("consolidation stage " + std::to_string(stage) + ": " + std::to_string(stage_steps) +
               " steps, top " + std::to_string(sim.wall(out.walls.top).stress()) + " Pa, bottom " +
               std::to_string(sim.wall(out.walls.bottom).stress()) + " Pa, target " +
               std::to_string(target) + " Pa");
      }
      bool stress_ok = near(out.walls.top) && near(out.walls.bottom);
      if (stage == 1) stress_ok = stress_ok && near(out.walls.left) && near(out.walls.right);
      if (!stress_ok) continue;
      out.mechanical_ratio = sim.mechanical_ratio();
      converged = out.mechanical_ratio < c.mechanical_ratio;
    }
    out.steps += stage_steps;
    if (!converged) {
      throw error("lithodem: consolidation stage " + std::to_string(stage) + " did not reach " +
                  std::to_string(target) + " Pa at rest within " + std::to_string(c.max_steps) +
                  " steps (top " + std::to_string(sim.wall(out.walls.top).stress()) +
                  " Pa, bottom " + std::to_string(sim.wall(out.walls.bottom).stress()) +
                  " Pa): raise consolidation.max_steps or the servo relaxation");
    }
    if (report) {
      report("consolidation stage " + std::to_string(stage) + ": " + std::to_string(stage_steps) +
             " steps, top " + std::to_string(sim.wall(out.walls.top).stress()) + " Pa, lateral " +
             std::to_string(sim.wall(out.walls.left).stress()) + " Pa");
    }
  }
  out.top_stress = sim.wall(out.walls.top).stress();
  out.bottom_stress = sim.wall(out.walls.bottom).stress();
  out.lateral_stress =
      0.5 * (sim.wall(out.walls.left).stress() + sim.wall(out.walls.right).stress());
  out.width = sim.wall(out.walls.right).point[0] - sim.wall(out.walls.left).point[0];
  out.height = sim.wall(out.walls.top).point[1] - sim.wall(out.walls.bottom).point[1];
  // Hold the walls where they are while the bonds form.
  for (std::size_t k : {out.walls.bottom, out.walls.top}) {
    sim.wall(k).control = boundary::wall_control::velocity;
    sim.wall(k).velocity = vec::Zero();
  }
  if constexpr (Sim::has_bonds) out.bonds = sim.install_bonds(c.bond_gap_tolerance);
  if (report) {
    report("consolidation: " + std::to_string(out.steps) + " steps, top " +
           std::to_string(out.top_stress) + " Pa, bottom " + std::to_string(out.bottom_stress) +
           " Pa, lateral " + std::to_string(out.lateral_stress) + " Pa, " +
           std::to_string(out.bonds) + " bonds");
  }
  return out;
}

}  // namespace lithodem::sample

#endif
