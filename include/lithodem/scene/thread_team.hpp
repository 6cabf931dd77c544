/// \file thread_team.hpp
/// \brief How a thread team shares a scene's force pass: the split of the pair stores and of
/// the particles, the shared particles, their pair records and gather lists, and the shares
/// that follow the threads' measured speeds. Used by lithodem::simulation.
///
/// Thread t evaluates the contacts [c0, c1) and bonds [b0, b1), one contiguous range of each
/// in list order, and integrates the particles [p0, p1). A particle all of whose pairs lie in
/// one thread's ranges (nearly all when ids follow space, as sample preparation numbers them)
/// gets its pair forces straight from that thread, in pair order. A shared particle (pairs in
/// two threads' ranges: a band at each boundary) gets nothing straight: the pairs write their
/// records (contact/kernel.hpp, pair_record), and after a barrier the thread that integrates
/// it adds them in pair order (gather). Either way every particle sees the one-thread order
/// (pairs, contacts before bonds, then its wall contacts in store order), so the forces do not
/// depend on the split nor on the team size, and the split may follow the threads' speeds.
#ifndef LITHODEM_SCENE_THREAD_TEAM_HPP
#define LITHODEM_SCENE_THREAD_TEAM_HPP

#include <lithodem/contact/kernel.hpp>
#include <lithodem/core/pair_key.hpp>
#include <lithodem/core/space.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace lithodem {

/// The plan of a thread team's force pass (see the file comment).
template <class Space>
class thread_team {
 public:
  using scalar = typename Space::scalar;
  using vec = typename Space::vec;
  using angvel = typename Space::angvel;
  static constexpr int dim = Space::dim;
  static constexpr std::size_t ang_dim = contact::kernel::pair_record<Space>::ang_dim;
  static constexpr std::size_t record_stride = contact::kernel::pair_record<Space>::stride;

  /// One thread's ranges: contacts [c0, c1), bonds [b0, b1), particles [p0, p1).
  struct range {
    std::size_t c0 = 0, c1 = 0, b0 = 0, b1 = 0, p0 = 0, p1 = 0;
  };

  /// Each thread's share of the last plan (fractions summing to 1; empty before one).
  std::vector<double> shares() const {
    std::vector<double> out;
    for (std::size_t t = 0; t + 1 < m_cum.size(); ++t) out.push_back(m_cum[t + 1] - m_cum[t]);
    return out;
  }
  /// Fixes the shares (one positive weight per thread, checked by the caller), or, given an
  /// empty vector, returns to shares that follow the measured speeds; replans at the next
  /// pass.
  void fix_shares(std::vector<double> shares) {
    m_fixed_shares = std::move(shares);
    m_share.clear();
    m_cum.clear();
  }
  /// True when the last plan was made for a team of nteam threads.
  bool planned_for(std::size_t nteam) const noexcept { return m_cum.size() == nteam + 1; }
  /// First slot of block t of n slots under the current split.
  std::size_t share_bound(std::size_t t, std::size_t n) const noexcept {
    const std::size_t team = m_cum.size() - 1;
    if (t >= team) return n;
    return std::min(n, static_cast<std::size_t>(m_cum[t] * static_cast<double>(n)));
  }

  /// Plans a pass of `team` threads over n particles, nc contacts and nb bonds. The split:
  /// fixed shares (fix_shares), even ones while `even` (the energy ledger's sums are per
  /// thread: a fixed split keeps them reproducible), or the measured ones (update_shares).
  /// It is replanned when the pair stores changed (`topology` counts the scene's changes of
  /// the stores' slots; the sizes guard the rest) or a bound would move by more than
  /// replan_tolerance. each_pair(f) calls f(k, i, j) for every pair the pass evaluates, in
  /// pair order: contacts k < nc (those evaluated with a bond left out), then bonds at
  /// k = nc + b.
  template <class EachPair>
  void plan(int team, bool even, std::size_t n, std::size_t nc, std::size_t nb,
            std::uint64_t topology, EachPair&& each_pair) {
    plan_gather(n, nc, nb, topology, each_pair);
    const std::size_t nteam = static_cast<std::size_t>(team);
    const bool adaptive = m_fixed_shares.size() != nteam && !even;
    if (!adaptive && m_fixed_shares.size() == nteam) {
      m_share = m_fixed_shares;
    } else if (!adaptive || m_share.size() != nteam) {
      m_share.assign(nteam, 1.0 / static_cast<double>(team));
    }
    double sum = 0;
    for (double x : m_share) sum += x;
    m_want.resize(nteam + 1);
    double acc = 0;
    m_want[0] = 0;
    for (std::size_t t = 0; t < nteam; ++t) {
      acc += m_share[t];
      m_want[t + 1] = acc / sum;
    }
    m_want[nteam] = 1;
    bool replan = m_plan_topology != m_gather_topology || m_cum.size() != nteam + 1;
    const double tolerance = adaptive ? replan_tolerance : 0.0;
    for (std::size_t t = 0; !replan && t <= nteam; ++t) {
      replan = std::abs(m_want[t] - m_cum[t]) > tolerance;
    }
    if (!replan) return;
    m_cum = m_want;
    m_plan_topology = m_gather_topology;
    m_ranges.resize(nteam);
    for (std::size_t t = 0; t < nteam; ++t) {
      range& rg = m_ranges[t];
      rg.c0 = share_bound(t, nc), rg.c1 = share_bound(t + 1, nc);
      rg.b0 = share_bound(t, nb), rg.b1 = share_bound(t + 1, nb);
      rg.p0 = share_bound(t, n), rg.p1 = share_bound(t + 1, n);
    }
    // The shared particles, listed by the block that integrates them (slot order).
    m_shared.assign(n, 0);
    m_shared_list.clear();
    m_shared_off.assign(nteam + 1, 0);
    auto thread_of = [&](std::size_t k, std::size_t range::*lo) {
      std::size_t t = 0;
      while (t + 1 < nteam && k >= m_ranges[t + 1].*lo) ++t;
      return t;
    };
    std::size_t block = 0;
    for (std::size_t s = 0; s < n; ++s) {
      while (block + 1 < nteam && s >= m_ranges[block + 1].p0) {
        m_shared_off[++block] = m_shared_list.size();
      }
      const pair_span& sp = m_span[s];
      if (sp.c_hi == 0 && sp.b_hi == 0) continue;  // no pairs
      const std::size_t t =
          sp.c_hi > 0 ? thread_of(sp.c_lo, &range::c0) : thread_of(sp.b_lo, &range::b0);
      const range& rg = m_ranges[t];
      const bool inside = (sp.c_hi == 0 || (sp.c_lo >= rg.c0 && sp.c_hi <= rg.c1)) &&
                          (sp.b_hi == 0 || (sp.b_lo >= rg.b0 && sp.b_hi <= rg.b1));
      if (!inside) {
        m_shared[s] = 1;
        m_shared_list.push_back(static_cast<std::uint32_t>(s));
      }
    }
    while (block + 1 <= nteam) m_shared_off[++block] = m_shared_list.size();
  }

  /// After a pass: moves each thread's share towards its measured speed (work share over
  /// busy time), a twentieth of the way per pass, so that a core that runs slower for a
  /// while (a shared machine, a busy sibling) gets less. Results do not depend on the shares.
  void update_shares(int team, bool even) {
    const std::size_t nteam = static_cast<std::size_t>(team);
    if (m_fixed_shares.size() == nteam || even || m_share.size() != nteam) return;
    double speed_sum = 0;
    for (std::size_t t = 0; t < nteam; ++t) speed_sum += m_share[t] / std::max(m_busy[t], 1e-9);
    const double floor = 0.1 / static_cast<double>(team);
    double sum = 0;
    for (std::size_t t = 0; t < nteam; ++t) {
      const double target = m_share[t] / std::max(m_busy[t], 1e-9) / speed_sum;
      m_share[t] = std::max(floor, m_share[t] + 0.05 * (target - m_share[t]));
      sum += m_share[t];
    }
    for (double& x : m_share) x /= sum;
  }

  /// Makes room for the busy times of nt threads.
  void reserve_threads(int nt) {
    if (static_cast<int>(m_busy.size()) < nt) m_busy.resize(static_cast<std::size_t>(nt));
  }
  /// Thread t's busy time in the last pass (s), written by thread t.
  double& busy(std::size_t t) noexcept { return m_busy[t]; }
  /// Thread t's ranges under the current plan.
  const range& range_of(std::size_t t) const noexcept { return m_ranges[t]; }
  /// The pair records (record_stride scalars per pair: contacts, then bonds at nc + b).
  scalar* records() noexcept { return m_records.data(); }
  /// Per particle slot: 1 where the forces are gathered from the records.
  const std::uint8_t* shared() const noexcept { return m_shared.data(); }
  /// Number of shared particles under the current plan.
  std::size_t shared_count() const noexcept { return m_shared_list.size(); }

  /// Adds the pair records of the shared particles that thread t integrates to F and T,
  /// each in its gather list's order.
  void gather(std::size_t t, vec* F, angvel* T) const {
    const std::size_t l0 = m_shared_off[t], l1 = m_shared_off[t + 1];
    const std::uint32_t* const off = m_gather_off.data();
    const std::uint32_t* const e = m_gather.data();
    const scalar* const rec = m_records.data();
    // The force on i is minus the force on j: -1 x f is exact, and x + (-f) is x - f.
    const scalar sign[2] = {scalar(-1), scalar(1)};
    for (std::size_t l = l0; l < l1; ++l) {
      const std::uint32_t p = m_shared_list[l];
      vec f = F[p];
      angvel tq = T[p];
      for (std::uint32_t k = off[p]; k < off[p + 1]; ++k) {
        const std::uint32_t role = e[k] & 1u;
        const scalar* const q = rec + record_stride * (e[k] >> 1);
        f += sign[role] * Eigen::Map<const vec>(q);
        if constexpr (dim == 2) {
          tq += q[dim + role];
        } else {
          tq += Eigen::Map<const angvel>(q + dim + ang_dim * role);
        }
      }
      F[p] = f;
      T[p] = tq;
    }
  }

 private:
  static constexpr double replan_tolerance = 0.02;

  // Each particle's pairs: contact indices [c_lo, c_hi) and bond indices [b_lo, b_hi) span
  // them (hi = 0: none), and its gather list holds them in pair order (contacts, then bonds
  // at nc + bond), each entry 2 k + 1 where the particle is j of pair k and 2 k where it is
  // i. Rebuilt when the stores change.
  struct pair_span {
    std::uint32_t c_lo = 0, c_hi = 0, b_lo = 0, b_hi = 0;
  };
  template <class EachPair>
  void plan_gather(std::size_t n, std::size_t nc, std::size_t nb, std::uint64_t topology,
                   EachPair& each_pair) {
    if (m_gather_seen == topology && m_gather_n == n && m_gather_nc == nc && m_gather_nb == nb)
      return;
    m_gather_off.assign(n + 1, 0);
    m_span.assign(n, pair_span{});
    auto cover = [&](slot_index s, std::size_t k) {
      pair_span& sp = m_span[s];
      const bool bond = k >= nc;
      std::uint32_t& lo = bond ? sp.b_lo : sp.c_lo;
      std::uint32_t& hi = bond ? sp.b_hi : sp.c_hi;
      const std::uint32_t local = static_cast<std::uint32_t>(bond ? k - nc : k);
      if (hi == 0) lo = local;  // pairs come in order: the first is the lowest
      hi = local + 1;
    };
    each_pair([&](std::size_t k, slot_index i, slot_index j) {
      ++m_gather_off[std::size_t(i) + 1];
      ++m_gather_off[std::size_t(j) + 1];
      cover(i, k);
      cover(j, k);
    });
    for (std::size_t s = 0; s < n; ++s) m_gather_off[s + 1] += m_gather_off[s];
    m_gather.resize(m_gather_off[n]);
    m_gather_cursor.assign(m_gather_off.begin(), m_gather_off.end() - 1);
    each_pair([&](std::size_t k, slot_index i, slot_index j) {
      m_gather[m_gather_cursor[i]++] = static_cast<std::uint32_t>(2 * k);
      m_gather[m_gather_cursor[j]++] = static_cast<std::uint32_t>(2 * k + 1);
    });
    m_records.resize(record_stride * (nc + nb));
    ++m_gather_topology;
    m_gather_seen = topology;
    m_gather_n = n;
    m_gather_nc = nc;
    m_gather_nb = nb;
  }

  std::vector<scalar> m_records;
  std::vector<std::uint32_t> m_gather_off, m_gather, m_gather_cursor;
  std::uint64_t m_gather_topology = 0;              // counts plan_gather's rebuilds
  std::uint64_t m_gather_seen = ~std::uint64_t(0);  // the scene's topology at the last one
  std::size_t m_gather_n = 0, m_gather_nc = 0, m_gather_nb = 0;
  std::vector<pair_span> m_span;
  std::vector<std::uint8_t> m_shared;
  std::vector<std::uint32_t> m_shared_list;
  std::vector<std::size_t> m_shared_off;
  std::uint64_t m_plan_topology = ~std::uint64_t(0);
  std::vector<double> m_share, m_fixed_shares, m_want, m_cum, m_busy;
  std::vector<range> m_ranges;
};

}  // namespace lithodem

#endif
