/// \file rtree.hpp
/// \brief Detection with a Boost.Geometry R-tree of particle bounding boxes.
///
/// The tree is bulk-loaded (packing algorithm) at each rebuild; each particle queries the
/// boxes intersecting its own box grown by its radius plus the skin, and the exact distance
/// test keeps pairs closer than r_a + r_b + skin. Robust to very wide size distributions,
/// where a uniform grid is a poor fit. This is the only header that includes
/// boost/geometry/index.
#ifndef LITHODEM_DETECT_RTREE_HPP
#define LITHODEM_DETECT_RTREE_HPP

#include <lithodem/detect/concepts.hpp>

// Only what the tree needs: the whole <boost/geometry.hpp> triples the compile time of every
// translation unit that includes lithodem.hpp.
//
// Boost 1.74's <boost/math/tools/cxx03_warn.hpp>, which box.hpp reaches, includes the deprecated
// forwarding header <boost/detail/no_exceptions_support.hpp>; that header prints a 14-line
// #pragma message note in every translation unit and then only includes
// <boost/core/no_exceptions_support.hpp>. Including the core header here and marking the
// forwarding one as already seen (its include guard) removes the note and nothing else. The
// documented switch, BOOST_ALLOW_DEPRECATED_HEADERS, would silence the user's own deprecated
// Boost includes too: it fixes the note macro for the whole translation unit once read.
#include <boost/core/no_exceptions_support.hpp>
#ifndef BOOST_DETAIL_NO_EXCEPTIONS_SUPPORT_HPP
#define BOOST_DETAIL_NO_EXCEPTIONS_SUPPORT_HPP
#endif
#include <boost/geometry/core/cs.hpp>
#include <boost/geometry/geometries/box.hpp>
#include <boost/geometry/geometries/point.hpp>
#include <boost/geometry/index/rtree.hpp>

#include <iterator>
#include <utility>
#include <vector>

namespace lithodem::detect {

/// R-tree detector.
template <class Space>
class rtree_detector {
 public:
  using scalar = typename Space::scalar;
  static constexpr int D = Space::dim;
  using point = boost::geometry::model::point<scalar, D, boost::geometry::cs::cartesian>;
  using bbox = boost::geometry::model::box<point>;
  using value = std::pair<bbox, slot_index>;

  /// Appends every pair closer than r_a + r_b + skin.
  void find_pairs(const particle_store<Space>& p, const box<Space>& /*domain*/, scalar skin,
                  std::vector<slot_pair>& out) {
    namespace bgi = boost::geometry::index;
    const auto& x = p.positions();
    const auto& r = p.radii();
    const std::size_t n = p.size();
    m_values.clear();
    m_values.reserve(n);
    for (std::size_t s = 0; s < n; ++s)
      m_values.emplace_back(box_of(x[s], r[s]), static_cast<slot_index>(s));
    bgi::rtree<value, bgi::quadratic<16>> tree(m_values.begin(), m_values.end());
    for (std::size_t s = 0; s < n; ++s) {
      m_hits.clear();
      tree.query(bgi::intersects(box_of(x[s], r[s] + skin)), std::back_inserter(m_hits));
      for (const auto& h : m_hits) {
        const slot_index b = h.second;
        if (b <= s) continue;
        const scalar cut = r[s] + r[b] + skin;
        if ((x[b] - x[s]).squaredNorm() < cut * cut) out.push_back({static_cast<slot_index>(s), b});
      }
    }
  }

 private:
  static bbox box_of(const typename Space::vec& c, scalar half) {
    point lo, hi;
    lo.template set<0>(c[0] - half);
    hi.template set<0>(c[0] + half);
    lo.template set<1>(c[1] - half);
    hi.template set<1>(c[1] + half);
    if constexpr (D == 3) {
      lo.template set<2>(c[2] - half);
      hi.template set<2>(c[2] + half);
    }
    return bbox(lo, hi);
  }
  std::vector<value> m_values;
  std::vector<value> m_hits;
};

/// Policy: Boost.Geometry R-tree detection.
struct rtree {
  template <class Space>
  using bind = rtree_detector<Space>;
};

}  // namespace lithodem::detect

#endif
