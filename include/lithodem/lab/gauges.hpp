/// \file gauges.hpp
/// \brief Strain gauges made of particles: the sides of a 2D sample (lateral strain) and two
/// horizontal bands inside it (local axial strain).
///
/// A gauge chooses its particles once, by id, when the test starts, and then follows them
/// (Lagrangian markers, like the targets of a laboratory extensometer), so that it measures
/// the deformation of material points and not the motion of whichever particle happens to be
/// outermost.
/// - side_gauge: the height range is cut into horizontal slices; in each slice the particle
///   with the smallest x - r is a left marker and the one with the largest x + r a right
///   marker. The width is mean(x + r over the right markers) - mean(x - r over the left
///   markers), and the lateral strain is its change over its initial value.
/// - axial_gauge: two bands, the particles whose centre lies within half_band of the heights
///   y_a and y_b; the gauge length is the difference of the bands' mean heights.
#ifndef LITHODEM_LAB_GAUGES_HPP
#define LITHODEM_LAB_GAUGES_HPP

#include <lithodem/core/error.hpp>
#include <lithodem/core/pair_key.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace lithodem::lab {

namespace detail {

// Slot of a gauge particle; a gauge whose particle was removed cannot measure.
template <class Sim>
slot_index gauge_slot(const Sim& sim, particle_id id, const char* gauge) {
  const slot_index s = sim.particles().slot_of(id);
  if (s == npos32)
    throw invalid_parameter(std::string(gauge) + ": particle id", static_cast<double>(id),
                            "a particle still in the scene (a gauge particle was removed)");
  return s;
}

}  // namespace detail

/// The two sides of a 2D sample over a height range.
class side_gauge {
 public:
  side_gauge() = default;

  /// Chooses the markers among the particles with centres in [y_lo, y_hi], in \p slices
  /// equal horizontal slices (each slice with particles gives one left and one right
  /// marker). \throws invalid_parameter for an empty range, zero slices or no particle.
  template <class Sim>
  static side_gauge select(const Sim& sim, double y_lo, double y_hi, std::size_t slices) {
    check::finite("side_gauge.y_lo", y_lo);
    check::finite("side_gauge.y_hi", y_hi);
    check::less_than("side_gauge.y_lo", y_lo, "side_gauge.y_hi", y_hi);
    if (slices < 1) throw invalid_parameter("side_gauge.slices", 0, ">= 1");
    const auto& x = sim.particles().positions();
    const auto& r = sim.particles().radii();
    const auto& ids = sim.particles().ids();
    const double inf = std::numeric_limits<double>::infinity();
    std::vector<double> lo(slices, inf), hi(slices, -inf);
    std::vector<std::size_t> left(slices, 0), right(slices, 0);
    for (std::size_t s = 0; s < x.size(); ++s) {
      const double y = static_cast<double>(x[s][1]);
      if (y < y_lo || y > y_hi) continue;
      const auto k = std::min(slices - 1, static_cast<std::size_t>((y - y_lo) / (y_hi - y_lo) *
                                                                   static_cast<double>(slices)));
      const double a = static_cast<double>(x[s][0] - r[s]), b = static_cast<double>(x[s][0] + r[s]);
      if (a < lo[k]) {
        lo[k] = a;
        left[k] = s;
      }
      if (b > hi[k]) {
        hi[k] = b;
        right[k] = s;
      }
    }
    side_gauge g;
    for (std::size_t k = 0; k < slices; ++k) {
      if (lo[k] == inf) continue;
      g.m_left.push_back(ids[left[k]]);
      g.m_right.push_back(ids[right[k]]);
    }
    if (g.m_left.empty())
      throw invalid_parameter("side_gauge: particles with centres in [y_lo, y_hi]", 0, ">= 1");
    g.m_width0 = g.width(sim);
    return g;
  }

  /// Current width (m): mean right edge minus mean left edge of the markers.
  template <class Sim>
  double width(const Sim& sim) const {
    const auto& x = sim.particles().positions();
    const auto& r = sim.particles().radii();
    double a = 0, b = 0;
    for (particle_id id : m_left) {
      const slot_index s = detail::gauge_slot(sim, id, "side_gauge");
      a += static_cast<double>(x[s][0] - r[s]);
    }
    for (particle_id id : m_right) {
      const slot_index s = detail::gauge_slot(sim, id, "side_gauge");
      b += static_cast<double>(x[s][0] + r[s]);
    }
    return b / static_cast<double>(m_right.size()) - a / static_cast<double>(m_left.size());
  }
  /// Width when the markers were chosen (m).
  double initial_width() const noexcept { return m_width0; }
  /// Change of width over the initial width (-), extension positive.
  template <class Sim>
  double extension(const Sim& sim) const {
    return (width(sim) - m_width0) / m_width0;
  }
  /// Ids of the left markers, bottom to top.
  const std::vector<particle_id>& left() const noexcept { return m_left; }
  /// Ids of the right markers, bottom to top.
  const std::vector<particle_id>& right() const noexcept { return m_right; }

  /// Visits the state (lab/state_archive.hpp).
  template <class Visitor>
  void visit(Visitor& v, const std::string& prefix) {
    v.array(prefix + ".left", m_left);
    v.array(prefix + ".right", m_right);
    v.value(prefix + ".width0", m_width0);
  }

 private:
  std::vector<particle_id> m_left, m_right;
  double m_width0 = 0;
};

/// Two horizontal bands of particles whose distance is a gauge length.
class axial_gauge {
 public:
  axial_gauge() = default;

  /// Bands of the particles with |y - y_a| <= half_band and |y - y_b| <= half_band.
  /// \throws invalid_parameter for y_b <= y_a, a non-positive band or an empty band.
  template <class Sim>
  static axial_gauge select(const Sim& sim, double y_a, double y_b, double half_band) {
    check::finite("axial_gauge.y_a", y_a);
    check::less_than("axial_gauge.y_a", y_a, "axial_gauge.y_b", y_b);
    check::positive("axial_gauge.half_band", half_band);
    const auto& x = sim.particles().positions();
    const auto& ids = sim.particles().ids();
    axial_gauge g;
    for (std::size_t s = 0; s < x.size(); ++s) {
      const double y = static_cast<double>(x[s][1]);
      if (std::abs(y - y_a) <= half_band) g.m_lower.push_back(ids[s]);
      if (std::abs(y - y_b) <= half_band) g.m_upper.push_back(ids[s]);
    }
    if (g.m_lower.empty())
      throw invalid_parameter("axial_gauge: particles in the lower band", 0, ">= 1");
    if (g.m_upper.empty())
      throw invalid_parameter("axial_gauge: particles in the upper band", 0, ">= 1");
    g.m_length0 = g.length(sim);
    return g;
  }

  /// Current gauge length (m): mean height of the upper band minus that of the lower band.
  template <class Sim>
  double length(const Sim& sim) const {
    const auto& x = sim.particles().positions();
    double a = 0, b = 0;
    for (particle_id id : m_lower)
      a += static_cast<double>(x[detail::gauge_slot(sim, id, "axial_gauge")][1]);
    for (particle_id id : m_upper)
      b += static_cast<double>(x[detail::gauge_slot(sim, id, "axial_gauge")][1]);
    return b / static_cast<double>(m_upper.size()) - a / static_cast<double>(m_lower.size());
  }
  /// Gauge length when the bands were chosen (m).
  double initial_length() const noexcept { return m_length0; }
  /// Change of the gauge length over its initial value (-), extension positive.
  template <class Sim>
  double extension(const Sim& sim) const {
    return (length(sim) - m_length0) / m_length0;
  }
  /// Ids of the lower band.
  const std::vector<particle_id>& lower() const noexcept { return m_lower; }
  /// Ids of the upper band.
  const std::vector<particle_id>& upper() const noexcept { return m_upper; }

  /// Visits the state (lab/state_archive.hpp).
  template <class Visitor>
  void visit(Visitor& v, const std::string& prefix) {
    v.array(prefix + ".lower", m_lower);
    v.array(prefix + ".upper", m_upper);
    v.value(prefix + ".length0", m_length0);
  }

 private:
  std::vector<particle_id> m_lower, m_upper;
  double m_length0 = 0;
};

}  // namespace lithodem::lab

#endif
