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

#include <cmath>
#include <cstddef>
#include <numbers>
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

}  // namespace lithodem::sample

#endif
