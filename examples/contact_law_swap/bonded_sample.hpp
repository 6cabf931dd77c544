// A small dense random packing of discs for the contact_law_swap example, made with what the
// engine offers: random sequential placement in a box, compaction by four servo-controlled
// walls with frictionless discs, then release of most of the confining stress (Potyondy &
// Cundall 2004's "reduce the locked-in stress" step; docs/reconstructions.md, 'Locked-in
// stress'). The proper
// sample-preparation module (multilayer under-compaction) lives elsewhere; this helper only
// feeds the example.
#ifndef LITHODEM_EXAMPLES_CONTACT_LAW_SWAP_BONDED_SAMPLE_HPP
#define LITHODEM_EXAMPLES_CONTACT_LAW_SWAP_BONDED_SAMPLE_HPP

#include "lithodem_include.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

namespace swap_example {

using vec = lithodem::dim2::vec;

/// The discs of a packing.
struct packing {
  std::vector<vec> centres;   ///< centres (m)
  std::vector<double> radii;  ///< radii (m)
  double density = 2700.0;    ///< particle density (kg/m^3)
  double solid_fraction = 0;  ///< disc area / box area after compaction
};

/// Settings of the sample generation.
struct sample_settings {
  std::size_t particles = 300;      ///< number of discs
  double r_min = 0.4e-3;            ///< smallest radius (m)
  double r_max = 0.8e-3;            ///< largest radius (m)
  double aspect = 2.0;              ///< box height / width
  double initial_fraction = 0.5;    ///< solid fraction of the random placement
  double kn = 1.0e9;                ///< contact stiffness during compaction (N/m)
  double confining_stress = 1.0e6;  ///< compaction stress (Pa)
  double residual_stress = 5.0e4;   ///< stress left on the walls before bonding (Pa)
  std::uint64_t seed = 42;          ///< random seed
};

namespace detail {

using compaction_scene =
    lithodem::simulation<lithodem::dim2, lithodem::detect::cell_grid, lithodem::contact::linear,
                         lithodem::integrate::velocity_verlet, lithodem::damping::local>;

// Servo all four walls to the given stress until every wall has been within 1 % of it for
// three checks in a row (500 steps apart). Walls 0..3: bottom, top, left, right. (Rattlers
// keep drifting under local damping, which damps forces, not velocities: a velocity criterion
// would never be met.)
inline void servo_to(compaction_scene& sim, double stress, std::uint64_t max_steps) {
  for (auto& w : sim.walls()) w.target_stress = stress;
  int good = 0;
  for (std::uint64_t s = 0; s < max_steps && good < 3; s += 500) {
    // Wall "area" = the current length of the side (per unit thickness).
    const double width = sim.wall(3).point[0] - sim.wall(2).point[0];
    const double height = sim.wall(1).point[1] - sim.wall(0).point[1];
    sim.wall(0).area = sim.wall(1).area = width;
    sim.wall(2).area = sim.wall(3).area = height;
    sim.run(500);
    bool ok = true;
    for (const auto& w : sim.walls()) ok = ok && std::abs(w.stress() - stress) < 0.01 * stress;
    good = ok ? good + 1 : 0;
  }
}

}  // namespace detail

/// Generates, compacts and relaxes a packing.
inline packing make_packing(const sample_settings& st) {
  std::mt19937_64 rng(st.seed);
  std::uniform_real_distribution<double> ur(st.r_min, st.r_max);
  std::vector<double> radii(st.particles);
  double area = 0;
  for (auto& r : radii) {
    r = ur(rng);
    area += std::numbers::pi * r * r;
  }
  std::sort(radii.begin(), radii.end(), std::greater<>());  // large first: placement succeeds
  const double box_area = area / st.initial_fraction;
  const double w = std::sqrt(box_area / st.aspect), h = st.aspect * w;
  std::uniform_real_distribution<double> ux(0, 1);
  std::vector<vec> centres;
  for (double r : radii) {
    bool placed = false;
    for (int attempt = 0; attempt < 100000 && !placed; ++attempt) {
      const double uy = ux(rng);  // y before x: one draw per statement, any compiler
      const double uxx = ux(rng);
      const vec c(r + (w - 2 * r) * uxx, r + (h - 2 * r) * uy);
      placed = std::none_of(centres.begin(), centres.end(), [&](const vec& o) {
        const std::size_t k = static_cast<std::size_t>(&o - centres.data());
        return (o - c).norm() < r + radii[k];
      });
      if (placed) centres.push_back(c);
    }
    if (!placed)
      throw std::runtime_error("bonded_sample: random placement failed; lower initial_fraction");
  }

  lithodem::contact::linear_params lp;
  lp.kn = st.kn;
  lp.ks = 0.4 * st.kn;
  lp.friction = 0.0;  // frictionless compaction gives a dense packing
  detail::compaction_scene sim(lp, lithodem::damping::local{0.7});
  for (std::size_t k = 0; k < centres.size(); ++k) sim.add_particle(centres[k], radii[k], 2700.0);
  using wall = lithodem::boundary::wall<lithodem::dim2>;
  const double max_speed = 0.5;  // m/s
  auto servo_wall = [&](const vec& p, const vec& n) {
    wall wl = wall::plane(p, n);
    wl.control = lithodem::boundary::wall_control::servo;
    wl.relaxation = 0.2;
    wl.max_speed = max_speed;
    return wl;
  };
  sim.add_wall(servo_wall(vec(0, 0), vec(0, 1)));
  sim.add_wall(servo_wall(vec(0, h), vec(0, -1)));
  sim.add_wall(servo_wall(vec(0, 0), vec(1, 0)));
  sim.add_wall(servo_wall(vec(w, 0), vec(-1, 0)));
  sim.set_density_scaling(1000.0);  // quasi-static: only the final state matters
  sim.set_time_step_from_critical(0.5);
  detail::servo_to(sim, st.confining_stress, 400000);
  detail::servo_to(sim, st.residual_stress, 200000);

  packing out;
  out.centres = sim.particles().positions();
  out.radii = sim.particles().radii();
  const double width = sim.wall(3).point[0] - sim.wall(2).point[0];
  const double height = sim.wall(1).point[1] - sim.wall(0).point[1];
  out.solid_fraction = area / (width * height);
  return out;
}

}  // namespace swap_example

#endif
