/// \file packing.hpp
/// \brief A packing: particle centres and radii inside a rectangular sample region.
///
/// The plain data a preparation method produces and a laboratory test starts from. It holds
/// no contact or bond state; a prepared, consolidated and bonded sample is saved as a
/// simulation checkpoint (io/checkpoint.hpp) instead.
#ifndef LITHODEM_SAMPLE_PACKING_HPP
#define LITHODEM_SAMPLE_PACKING_HPP

#include <lithodem/core/box.hpp>
#include <lithodem/core/error.hpp>
#include <lithodem/core/space.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numbers>
#include <utility>
#include <vector>

namespace lithodem::sample {

/// Particle centres (m), radii (m) and the sample region they fill.
template <class Space>
struct packing {
  using vec = typename Space::vec;
  std::vector<vec> positions;  ///< centres (m)
  std::vector<double> radii;   ///< radii (m)
  box<Space> region;           ///< the sample's rectangle (2D) or box (3D) (m)
  double density = 2700;       ///< particle density (kg/m^3)

  /// Number of particles.
  std::size_t size() const noexcept { return radii.size(); }

  /// Total solid area (2D) or volume (3D) (m^2 or m^3).
  double solid_measure() const noexcept {
    double a = 0;
    for (double r : radii)
      a += Space::dim == 2 ? std::numbers::pi * r * r : 4.0 / 3.0 * std::numbers::pi * r * r * r;
    return a;
  }
  /// Porosity of the region: 1 - solid / region measure.
  double porosity() const noexcept {
    const auto e = region.extent();
    double m = 1;
    for (int d = 0; d < Space::dim; ++d) m *= static_cast<double>(e[d]);
    return 1.0 - solid_measure() / m;
  }
  /// Void ratio of the region: voids / solids.
  double void_ratio() const noexcept {
    const double n = porosity();
    return n / (1.0 - n);
  }
};

/// Adds every particle of a packing to a simulation (at rest, with the packing's density).
template <class Sim, class Space = typename Sim::space_type>
void add_to(Sim& sim, const packing<Space>& p) {
  using scalar = typename Space::scalar;
  for (std::size_t k = 0; k < p.size(); ++k)
    sim.add_particle(p.positions[k], static_cast<scalar>(p.radii[k]),
                     static_cast<scalar>(p.density));
}

/// The packing of a simulation's current particles within a region.
template <class Sim, class Space = typename Sim::space_type>
packing<Space> packing_of(const Sim& sim, const box<Space>& region, double density) {
  packing<Space> p;
  p.region = region;
  p.density = density;
  const auto& x = sim.particles().positions();
  const auto& r = sim.particles().radii();
  p.positions.assign(x.begin(), x.end());
  p.radii.assign(r.begin(), r.end());
  return p;
}

/// The largest overlap of a 2D packing, as a fraction of the smaller radius of the pair: over
/// every two discs (r_a + r_b - distance) / min(r_a, r_b), and over every disc and each side
/// of the region (r - distance to the side) / r; 0 when nothing overlaps. A measure of how
/// far a soft packing is pressed beyond touching (the scene's overlap guard stops a run at
/// 0.5 by default). Discs are bucketed in cells of the largest diameter, so the cost is
/// linear in the number of discs.
inline double max_overlap_ratio(const packing<dim2>& p) {
  if (p.size() == 0) return 0;
  const double r_max = *std::max_element(p.radii.begin(), p.radii.end());
  const auto lo = p.region.lo;
  const auto ext = p.region.extent();
  double worst = 0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const double r = p.radii[k];
    for (int d = 0; d < 2; ++d) {
      const double x = static_cast<double>(p.positions[k][d]);
      worst = std::max(worst, (r - (x - static_cast<double>(lo[d]))) / r);
      worst = std::max(worst, (r - (static_cast<double>(lo[d] + ext[d]) - x)) / r);
    }
  }
  const double cell = 2 * r_max;
  double x_min = static_cast<double>(p.positions[0][0]),
         y_min = static_cast<double>(p.positions[0][1]);
  double x_max = x_min, y_max = y_min;
  for (const auto& x : p.positions) {
    x_min = std::min(x_min, static_cast<double>(x[0]));
    x_max = std::max(x_max, static_cast<double>(x[0]));
    y_min = std::min(y_min, static_cast<double>(x[1]));
    y_max = std::max(y_max, static_cast<double>(x[1]));
  }
  const std::size_t nx = static_cast<std::size_t>((x_max - x_min) / cell) + 1;
  const std::size_t ny = static_cast<std::size_t>((y_max - y_min) / cell) + 1;
  std::vector<std::vector<std::size_t>> grid(nx * ny);
  auto cell_of = [&](std::size_t k) {
    const auto i =
        static_cast<std::size_t>((static_cast<double>(p.positions[k][0]) - x_min) / cell);
    const auto j =
        static_cast<std::size_t>((static_cast<double>(p.positions[k][1]) - y_min) / cell);
    return std::pair<std::size_t, std::size_t>{std::min(i, nx - 1), std::min(j, ny - 1)};
  };
  for (std::size_t k = 0; k < p.size(); ++k) {
    const auto [i, j] = cell_of(k);
    grid[j * nx + i].push_back(k);
  }
  for (std::size_t a = 0; a < p.size(); ++a) {
    const auto [i, j] = cell_of(a);
    for (std::size_t jj = j > 0 ? j - 1 : 0; jj <= std::min(ny - 1, j + 1); ++jj)
      for (std::size_t ii = i > 0 ? i - 1 : 0; ii <= std::min(nx - 1, i + 1); ++ii)
        for (std::size_t b : grid[jj * nx + ii]) {
          if (b <= a) continue;
          const double d = static_cast<double>((p.positions[a] - p.positions[b]).norm());
          const double ov = p.radii[a] + p.radii[b] - d;
          if (ov > 0) worst = std::max(worst, ov / std::min(p.radii[a], p.radii[b]));
        }
  }
  return worst;
}

}  // namespace lithodem::sample

#endif
