/// \file cell_grid.hpp
/// \brief Linked-cell detection on a uniform grid over the domain.
///
/// Cell edge h >= 2 r_max + skin, so every candidate pair lies in the same or a neighbouring
/// cell. Particles are binned by a counting sort (no allocation once the buffers have grown),
/// and each cell is compared with itself and half of its neighbours, so each pair is found
/// once. Cost O(N) for roughly monodisperse packings; with a very wide size distribution the
/// cells follow the largest particle and the cost degrades gracefully (not wrongly). With
/// several threads (set_threads, from 4096 particles) each scans a contiguous block of cells
/// (equal numbers of particles) into its own list and the lists are joined in block order:
/// the pairs come out in the same order as on one thread.
#ifndef LITHODEM_DETECT_CELL_GRID_HPP
#define LITHODEM_DETECT_CELL_GRID_HPP

#include <lithodem/core/config.hpp>
#include <lithodem/detect/concepts.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace lithodem::detect {

// The pair search is threaded with OpenMP: its own inline namespace (core/config.hpp).
inline namespace LITHODEM_ABI_NAMESPACE {

/// Linked-cell detector.
template <class Space>
class cell_grid_detector {
 public:
  using scalar = typename Space::scalar;
  using vec = typename Space::vec;
  static constexpr int D = Space::dim;

  /// Threads of the pair search (the engine passes its own; 1 without OpenMP).
  void set_threads(int n) noexcept { m_threads = std::max(1, n); }

  /// Appends every pair closer than r_a + r_b + skin. Particles must lie inside the domain
  /// (the engine checks this before calling).
  void find_pairs(const particle_store<Space>& p, const box<Space>& domain, scalar skin,
                  std::vector<slot_pair>& out) {
    const std::size_t n = p.size();
    if (n < 2) return;
    const auto& x = p.positions();
    const auto& r = p.radii();
    scalar h = scalar(2) * p.max_radius() + skin;
    const vec ext = domain.extent();
    // Keep the number of cells at most ~2N (memory and the cost of empty cells).
    std::array<std::int64_t, 3> dims{1, 1, 1};
    for (;;) {
      std::int64_t total = 1;
      for (int d = 0; d < D; ++d) {
        dims[d] = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::floor(ext[d] / h)));
        total *= dims[d];
      }
      if (total <= static_cast<std::int64_t>(2 * n + 8)) break;
      h *= scalar(1.25);
    }
    std::int64_t ncell = 1;
    for (int d = 0; d < D; ++d) ncell *= dims[d];
    // A flat domain (zero extent along d: all centres in one plane) has one cell along d;
    // 0 instead of dims/0 keeps the cell index 0 * inf = NaN out of the integer conversion.
    vec inv_h;
    for (int d = 0; d < D; ++d)
      inv_h[d] = ext[d] > scalar(0) ? static_cast<scalar>(dims[d]) / ext[d] : scalar(0);

    m_cell_of.resize(n);
    m_start.assign(static_cast<std::size_t>(ncell) + 1, 0);
    for (std::size_t s = 0; s < n; ++s) {
      std::int64_t c = 0, stride = 1;
      for (int d = 0; d < D; ++d) {
        // Clamped in floating point before the conversion, so that a particle far outside
        // the domain lands in a border cell instead of overflowing the integer. Clamping keeps
        // neighbouring cells neighbouring, so outsiders still find all their pairs.
        const scalar u = (x[s][d] - domain.lo[d]) * inv_h[d];
        const std::int64_t k =
            !(u > scalar(0)) ? 0
            : u >= static_cast<scalar>(dims[d])
                ? dims[d] - 1
                : std::min<std::int64_t>(static_cast<std::int64_t>(u), dims[d] - 1);
        c += k * stride;
        stride *= dims[d];
      }
      m_cell_of[s] = static_cast<std::uint32_t>(c);
      ++m_start[static_cast<std::size_t>(c) + 1];
    }
    for (std::int64_t c = 0; c < ncell; ++c) m_start[c + 1] += m_start[c];
    m_sorted.resize(n);
    m_fill.assign(m_start.begin(), m_start.end() - 1);
    for (std::size_t s = 0; s < n; ++s)
      m_sorted[m_fill[m_cell_of[s]]++] = static_cast<slot_index>(s);

    // Half stencil: offsets whose first non-zero component is positive (plus the cell itself).
    std::vector<std::array<int, 3>>& stencil = m_stencil;
    stencil.clear();
    for (int dz = (D == 3 ? -1 : 0); dz <= (D == 3 ? 1 : 0); ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const std::array<int, 3> o{dx, dy, dz};
          int first = 0;
          for (int d = D - 1; d >= 0; --d)
            if (o[d] != 0) first = o[d];
          if (first > 0) stencil.push_back(o);
        }

    // The cells [c_begin, c_end), pairs appended to list in cell order.
    auto scan = [&](std::int64_t c_begin, std::int64_t c_end, std::vector<slot_pair>& list) {
      auto emit = [&](slot_index a, slot_index b) {
        const scalar cut = r[a] + r[b] + skin;
        if ((x[b] - x[a]).squaredNorm() < cut * cut) list.push_back({a, b});
      };
      std::array<std::int64_t, 3> k{0, 0, 0};
      for (std::int64_t c = c_begin; c < c_end; ++c) {
        {
          std::int64_t rem = c;
          for (int d = 0; d < D; ++d) {
            k[d] = rem % dims[d];
            rem /= dims[d];
          }
        }
        const auto b0 = m_start[c], b1 = m_start[c + 1];
        if (b0 == b1) continue;
        for (auto u = b0; u < b1; ++u)
          for (auto v = u + 1; v < b1; ++v) emit(m_sorted[u], m_sorted[v]);
        for (const auto& o : stencil) {
          std::int64_t cc = 0, stride = 1;
          bool inside = true;
          for (int d = 0; d < D; ++d) {
            const std::int64_t kk = k[d] + o[d];
            if (kk < 0 || kk >= dims[d]) {
              inside = false;
              break;
            }
            cc += kk * stride;
            stride *= dims[d];
          }
          if (!inside) continue;
          const auto e0 = m_start[cc], e1 = m_start[cc + 1];
          for (auto u = b0; u < b1; ++u)
            for (auto v = e0; v < e1; ++v) emit(m_sorted[u], m_sorted[v]);
        }
      }
    };
#if LITHODEM_HAS_OPENMP
    if (m_threads > 1 && n >= 4096) {
      m_part.resize(static_cast<std::size_t>(m_threads));
      for (auto& l : m_part) l.pairs.clear();
#pragma omp parallel num_threads(m_threads)
      {
        // The team may be smaller than asked for: split by the team that runs. Blocks of
        // cells holding equal numbers of particles (a settled packing fills only the lower
        // cells of its domain).
        const std::size_t t = static_cast<std::size_t>(omp_get_thread_num());
        const std::size_t team = static_cast<std::size_t>(omp_get_num_threads());
        auto first_cell = [&](std::size_t k) -> std::int64_t {
          if (k >= team) return ncell;
          return std::lower_bound(m_start.begin(), m_start.begin() + ncell,
                                  static_cast<std::uint32_t>(n * k / team)) -
                 m_start.begin();
        };
        scan(first_cell(t), first_cell(t + 1), m_part[t].pairs);
      }
      for (const auto& l : m_part) out.insert(out.end(), l.pairs.begin(), l.pairs.end());
      return;
    }
#endif
    scan(0, ncell, out);
  }

 private:
  std::vector<std::uint32_t> m_cell_of;
  std::vector<std::uint32_t> m_start, m_fill;
  std::vector<slot_index> m_sorted;
  std::vector<std::array<int, 3>> m_stencil;
  // Per-thread lists of the pair search, a cache line each: the vectors' end pointers change
  // at every pair found, and two of them in one line made two threads slower than one.
  struct alignas(64) thread_list {
    std::vector<slot_pair> pairs;
  };
  std::vector<thread_list> m_part;
  int m_threads = 1;
};

}  // namespace LITHODEM_ABI_NAMESPACE

/// Policy: linked-cell grid with a Verlet skin.
struct cell_grid {
  template <class Space>
  using bind = cell_grid_detector<Space>;
};

}  // namespace lithodem::detect

#endif
