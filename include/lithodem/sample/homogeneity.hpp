/// \file homogeneity.hpp
/// \brief Local void ratios of a 2D packing: per horizontal layer and per sub-region, with
/// their spread. Solid areas are exact disc-rectangle intersection areas.
#ifndef LITHODEM_SAMPLE_HOMOGENEITY_HPP
#define LITHODEM_SAMPLE_HOMOGENEITY_HPP

#include <lithodem/core/error.hpp>
#include <lithodem/sample/packing.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <utility>
#include <vector>

namespace lithodem::sample {

/// Exact area (m^2) of the intersection of the disc (cx, cy, r) with the rectangle
/// [x0, x1] x [y0, y1]: the vertical chord length min(y1, s) - max(y0, -s), s = sqrt(r^2 - x^2),
/// is integrated piecewise with the antiderivative of s, G(x) = (x s + r^2 asin(x/r)) / 2.
inline double disc_rectangle_area(double cx, double cy, double r, double x0, double x1, double y0,
                                  double y1) {
  const double a = y0 - cy, b = y1 - cy;
  const double xl = std::max(x0 - cx, -r), xr = std::min(x1 - cx, r);
  if (!(xr > xl) || !(b > a) || b <= -r || a >= r) return 0.0;
  auto s = [r](double x) { return std::sqrt(std::max(0.0, r * r - x * x)); };
  auto G = [r, &s](double x) {
    const double t = std::clamp(x / r, -1.0, 1.0);
    return 0.5 * (x * s(x) + r * r * std::asin(t));
  };
  double cuts[6] = {xl, xr, 0, 0, 0, 0};
  int nc = 2;
  for (double y : {a, b}) {
    if (std::abs(y) < r) {
      const double c = std::sqrt(r * r - y * y);
      for (double x : {-c, c})
        if (x > xl && x < xr) cuts[nc++] = x;
    }
  }
  for (int k = 1; k < nc; ++k)  // insertion sort of at most 6 breakpoints
    for (int m = k; m > 0 && cuts[m - 1] > cuts[m]; --m) std::swap(cuts[m - 1], cuts[m]);
  double area = 0;
  for (int k = 0; k + 1 < nc; ++k) {
    const double u = cuts[k], v = cuts[k + 1];
    if (!(v > u)) continue;
    const double m = 0.5 * (u + v), sm = s(m);
    const bool top_is_b = b<sm, bottom_is_a = a> - sm;
    const double top = top_is_b ? b : sm, bottom = bottom_is_a ? a : -sm;
    if (!(top > bottom)) continue;
    const double int_top = top_is_b ? b * (v - u) : G(v) - G(u);
    const double int_bottom = bottom_is_a ? a * (v - u) : -(G(v) - G(u));
    area += int_top - int_bottom;
  }
  return area;
}

/// Statistics of a set of local void ratios.
struct spread {
  double mean = 0;     ///< mean void ratio
  double std_dev = 0;  ///< standard deviation
  double min = 0;      ///< smallest value
  double max = 0;      ///< largest value
  /// Coefficient of variation std/mean.
  double cov() const noexcept { return mean != 0 ? std_dev / mean : 0.0; }
};

/// Local void ratios of a packing.
struct homogeneity_report {
  double void_ratio = 0;                 ///< void ratio of the whole region
  double porosity = 0;                   ///< porosity of the whole region
  std::vector<double> layer_void_ratio;  ///< bottom to top, equal-height strips
  spread layers;                         ///< spread of the layer values
  std::size_t nx = 0, ny = 0;            ///< sub-region grid
  std::vector<double> cell_void_ratio;   ///< row-major (x fastest), bottom row first
  spread cells;                          ///< spread of the sub-region values
};

namespace detail {
inline spread spread_of(const std::vector<double>& v) {
  spread s;
  if (v.empty()) return s;
  s.min = *std::min_element(v.begin(), v.end());
  s.max = *std::max_element(v.begin(), v.end());
  for (double x : v) s.mean += x;
  s.mean /= static_cast<double>(v.size());
  for (double x : v) s.std_dev += (x - s.mean) * (x - s.mean);
  s.std_dev = std::sqrt(s.std_dev / static_cast<double>(v.size()));
  return s;
}
}  // namespace detail

/// Void ratio (voids / solids) of the rectangle [x0, x1] x [y0, y1] of a 2D packing.
template <class Space>
double rectangle_void_ratio(const packing<Space>& p, double x0, double x1, double y0, double y1) {
  static_assert(Space::dim == 2, "rectangle_void_ratio: 2D packings only");
  double solid = 0;
  for (std::size_t k = 0; k < p.size(); ++k)
    solid += disc_rectangle_area(p.positions[k][0], p.positions[k][1], p.radii[k], x0, x1, y0, y1);
  const double total = (x1 - x0) * (y1 - y0);
  return solid > 0 ? (total - solid) / solid : std::numeric_limits<double>::infinity();
}

/// Void ratio per layer (n_layers horizontal strips) and per sub-region (nx x ny grid).
template <class Space>
homogeneity_report measure_homogeneity(const packing<Space>& p, std::size_t n_layers,
                                       std::size_t nx, std::size_t ny) {
  static_assert(Space::dim == 2, "measure_homogeneity: 2D packings only");
  if (n_layers < 1) throw invalid_parameter("homogeneity.n_layers", 0, ">= 1");
  if (nx < 1) throw invalid_parameter("homogeneity.nx", 0, ">= 1");
  if (ny < 1) throw invalid_parameter("homogeneity.ny", 0, ">= 1");
  homogeneity_report h;
  const double x0 = p.region.lo[0], x1 = p.region.hi[0];
  const double y0 = p.region.lo[1], y1 = p.region.hi[1];
  h.void_ratio = rectangle_void_ratio(p, x0, x1, y0, y1);
  h.porosity = h.void_ratio / (1.0 + h.void_ratio);
  for (std::size_t l = 0; l < n_layers; ++l) {
    const double a = y0 + (y1 - y0) * static_cast<double>(l) / static_cast<double>(n_layers);
    const double b = y0 + (y1 - y0) * static_cast<double>(l + 1) / static_cast<double>(n_layers);
    h.layer_void_ratio.push_back(rectangle_void_ratio(p, x0, x1, a, b));
  }
  h.layers = detail::spread_of(h.layer_void_ratio);
  h.nx = nx;
  h.ny = ny;
  for (std::size_t j = 0; j < ny; ++j) {
    for (std::size_t i = 0; i < nx; ++i) {
      const double xa = x0 + (x1 - x0) * static_cast<double>(i) / static_cast<double>(nx);
      const double xb = x0 + (x1 - x0) * static_cast<double>(i + 1) / static_cast<double>(nx);
      const double ya = y0 + (y1 - y0) * static_cast<double>(j) / static_cast<double>(ny);
      const double yb = y0 + (y1 - y0) * static_cast<double>(j + 1) / static_cast<double>(ny);
      h.cell_void_ratio.push_back(rectangle_void_ratio(p, xa, xb, ya, yb));
    }
  }
  h.cells = detail::spread_of(h.cell_void_ratio);
  return h;
}

}  // namespace lithodem::sample

#endif
