/// \file specimen.hpp
/// \brief The direct-tension specimen: a rectangular bonded sample with particles removed
/// from notch polygons (Boost.Geometry) so that its middle is narrowed (the weathering paper's
/// Fig. 8b), and grip bands at both ends through which tension is applied.
///
/// The paper: "the sample for direct tension tests is processed by partially removing
/// particles (Fig. 8b)". make_tension_specimen() removes every wall (a tension specimen is
/// held by its grips), removes the particles whose centre lies in or on one of the notch
/// polygons, then the particles left without any bond (debris of the cut, which no grip
/// could pull), and chooses the grips: the particles whose centre lies in the bottom and top
/// bands of height grip_length x H. The direct_tension test fixes the grips (fix_all) and
/// moves them apart at a prescribed velocity; their reaction is the grip force.
///
/// The default geometry, dog_bone_params{}, is a dog-bone: two symmetric trapezoidal notches
/// cut from the sides leave a straight neck of width neck_width x W over neck_length x H in
/// the middle, joined to the full-width ends by tapers of taper_length x H. Any other cut is a
/// list of polygons passed to cut_particles().
#ifndef LITHODEM_LAB_SPECIMEN_HPP
#define LITHODEM_LAB_SPECIMEN_HPP

#include <lithodem/core/box.hpp>
#include <lithodem/core/error.hpp>
#include <lithodem/core/pair_key.hpp>
#include <lithodem/core/space.hpp>

// Only the parts of Boost.Geometry the cut needs (the whole library costs seconds of
// compile time in every translation unit).
#include <boost/geometry/algorithms/area.hpp>
#include <boost/geometry/algorithms/correct.hpp>
#include <boost/geometry/algorithms/covered_by.hpp>
#include <boost/geometry/geometries/point_xy.hpp>
#include <boost/geometry/geometries/polygon.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

namespace lithodem::lab {

/// A point of the specimen plane (m).
using point2 = boost::geometry::model::d2::point_xy<double>;
/// A polygon of the specimen plane (m); closed, clockwise once boost::geometry::correct() ran.
using polygon2 = boost::geometry::model::polygon<point2>;

/// A polygon through the given corners (in any order of traversal; corrected here).
/// \throws invalid_parameter for fewer than three corners or a polygon of zero area.
inline polygon2 make_polygon(const std::vector<point2>& corners) {
  if (corners.size() < 3)
    throw invalid_parameter("polygon corners", static_cast<double>(corners.size()), ">= 3");
  polygon2 p;
  for (const auto& c : corners) {
    check::finite("polygon corner x", c.x());
    check::finite("polygon corner y", c.y());
    boost::geometry::append(p.outer(), c);
  }
  boost::geometry::correct(p);
  const double a = boost::geometry::area(p);
  if (!(a > 0)) throw invalid_parameter("polygon area", a, "> 0 (corners not all on one line)");
  return p;
}

/// Geometry of the default direct-tension specimen, as fractions of the sample's width W and
/// height H.
struct dog_bone_params {
  double neck_width =
      0.5;  ///< width of the narrow middle / W, (0, 1]; 1: no notch (a rectangular specimen)
  double neck_length = 0.2;    ///< length of the straight narrow part / H, >= 0
  double taper_length = 0.15;  ///< length of each taper between neck and full width / H, >= 0
  double grip_length = 0.15;   ///< height of each gripped end band / H, (0, 0.5)

  /// \throws invalid_parameter naming the bad fraction; the notch must leave the grips whole.
  void validate() const {
    check::in_closed("dog_bone.neck_width", neck_width, 1e-6, 1.0);
    check::non_negative("dog_bone.neck_length", neck_length);
    check::non_negative("dog_bone.taper_length", taper_length);
    check::in_open("dog_bone.grip_length", grip_length, 0.0, 0.5);
    if (neck_width < 1.0) {
      const double cut = neck_length + 2 * taper_length;
      if (!(cut > 0))
        throw invalid_parameter("dog_bone.neck_length + 2 taper_length", cut,
                                "> 0 when neck_width < 1");
      if (cut > 1.0 - 2 * grip_length)
        throw invalid_parameter("dog_bone.neck_length + 2 taper_length", cut,
                                "<= 1 - 2 grip_length (= " + std::to_string(1.0 - 2 * grip_length) +
                                    "): the notches may not reach the grips");
    }
  }
};

/// The two notch polygons of a dog-bone cut from the rectangle \p region (empty for
/// neck_width = 1). Each notch reaches a little beyond the side of the region so that the
/// particles touching the side are removed too.
inline std::vector<polygon2> dog_bone_notches(const box<dim2>& region, const dog_bone_params& p) {
  p.validate();
  std::vector<polygon2> out;
  if (p.neck_width >= 1.0) return out;
  const double x0 = region.lo[0], x1 = region.hi[0], y0 = region.lo[1], y1 = region.hi[1];
  const double W = x1 - x0, H = y1 - y0;
  check::positive("tension specimen region width", W);
  check::positive("tension specimen region height", H);
  const double depth = 0.5 * (1.0 - p.neck_width) * W;  // per side
  const double ym = 0.5 * (y0 + y1);
  const double a = 0.5 * p.neck_length * H, t = p.taper_length * H;
  const double beyond = 0.25 * W;  // outside the region: catches particles on its side
  for (int side = 0; side < 2; ++side) {
    const double edge = side == 0 ? x0 : x1, dir = side == 0 ? 1.0 : -1.0;
    const double out_x = edge - dir * beyond, tip_x = edge + dir * depth;
    std::vector<point2> c{{out_x, ym - a - t}, {edge, ym - a - t}, {tip_x, ym - a},
                          {tip_x, ym + a},     {edge, ym + a + t}, {out_x, ym + a + t}};
    out.push_back(make_polygon(c));
  }
  return out;
}

/// Removes the particles whose centre lies in or on one of the polygons; returns how many.
template <class Sim>
std::size_t cut_particles(Sim& sim, const std::vector<polygon2>& polygons) {
  static_assert(Sim::dim == 2, "cut_particles: 2D samples");
  if (polygons.empty()) return 0;
  const auto& x = sim.particles().positions();
  return sim.remove_particles([&](slot_index s) {
    const point2 c(static_cast<double>(x[s][0]), static_cast<double>(x[s][1]));
    for (const auto& poly : polygons)
      if (boost::geometry::covered_by(c, poly)) return true;
    return false;
  });
}

/// Removes the particles that carry no bond (bonded laws only; returns 0 otherwise).
template <class Sim>
std::size_t remove_unbonded_particles(Sim& sim) {
  if constexpr (Sim::has_bonds) {
    const std::size_t n = sim.particles().size();
    std::vector<char> bonded(n, 0);
    // Bond keys are particle ids, valid whatever the state of the bond store's slot cache.
    for (const auto& key : sim.bonds().keys()) {
      const slot_index a = sim.particles().slot_of(key.lo), c = sim.particles().slot_of(key.hi);
      if (a != npos32) bonded[a] = 1;
      if (c != npos32) bonded[c] = 1;
    }
    return sim.remove_particles([&](slot_index s) { return bonded[s] == 0; });
  } else {
    (void)sim;
    return 0;
  }
}

/// A direct-tension specimen in a scene.
struct tension_specimen {
  box<dim2> region;                      ///< the sample rectangle before the cut (m)
  dog_bone_params shape;                 ///< the geometry it was cut with
  std::vector<polygon2> notches;         ///< the notch polygons (m)
  std::vector<particle_id> bottom_grip;  ///< ids of the bottom grip band
  std::vector<particle_id> top_grip;     ///< ids of the top grip band
  double neck_width = 0;             ///< narrowest width (m): the stress is the grip force over it
  double neck_lo = 0;                ///< bottom of the straight neck (m)
  double neck_hi = 0;                ///< top of the straight neck (m)
  double free_length = 0;            ///< distance between the grip bands' inner edges (m)
  std::size_t removed_by_cut = 0;    ///< particles inside the notches
  std::size_t removed_unbonded = 0;  ///< particles left without a bond by the cut

  /// Height of the middle of the specimen (m).
  double mid_height() const noexcept { return 0.5 * (region.lo[1] + region.hi[1]); }
};

/// Makes a direct-tension specimen from the bonded sample filling \p region: removes the
/// walls, cuts the notches of \p shape, removes particles left without a bond and chooses
/// the grip bands (without fixing them: the test does that when loading starts).
/// \throws invalid_parameter for a bad shape, or a grip band without particles.
template <class Sim>
tension_specimen make_tension_specimen(Sim& sim, const box<dim2>& region,
                                       const dog_bone_params& shape = {}) {
  static_assert(Sim::dim == 2, "make_tension_specimen: 2D samples");
  shape.validate();
  tension_specimen sp;
  sp.region = region;
  sp.shape = shape;
  if constexpr (Sim::has_walls) {
    while (!sim.walls().empty()) sim.remove_wall(sim.walls().size() - 1);
  }
  sp.notches = dog_bone_notches(region, shape);
  sp.removed_by_cut = cut_particles(sim, sp.notches);
  if (sp.removed_by_cut > 0) sp.removed_unbonded = remove_unbonded_particles(sim);
  const double W = region.hi[0] - region.lo[0], H = region.hi[1] - region.lo[1];
  const double g = shape.grip_length * H;
  const double ym = sp.mid_height();
  sp.neck_width = shape.neck_width * W;
  if (shape.neck_width < 1.0) {
    sp.neck_lo = ym - 0.5 * shape.neck_length * H;
    sp.neck_hi = ym + 0.5 * shape.neck_length * H;
  } else {
    // A rectangular specimen: the "neck" is the middle half of the free length.
    sp.neck_lo = ym - 0.25 * (H - 2 * g);
    sp.neck_hi = ym + 0.25 * (H - 2 * g);
  }
  sp.free_length = H - 2 * g;
  const auto& x = sim.particles().positions();
  const auto& ids = sim.particles().ids();
  for (std::size_t s = 0; s < x.size(); ++s) {
    const double y = static_cast<double>(x[s][1]);
    if (y < region.lo[1] + g) sp.bottom_grip.push_back(ids[s]);
    if (y > region.hi[1] - g) sp.top_grip.push_back(ids[s]);
  }
  if (sp.bottom_grip.empty())
    throw invalid_parameter("tension specimen: particles in the bottom grip", 0, ">= 1");
  if (sp.top_grip.empty())
    throw invalid_parameter("tension specimen: particles in the top grip", 0, ">= 1");
  sim.invalidate();
  return sp;
}

}  // namespace lithodem::lab

#endif
