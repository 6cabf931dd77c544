/// \file contact_store.hpp
/// \brief Persistent per-pair state keyed by stable particle ids.
///
/// The store holds the candidate pairs of the last detection rebuild, sorted by pair_key, in
/// parallel arrays (keys, slots, states). A rebuild merges the new sorted candidate list with
/// the old one in O(N): pairs present before keep their state (tangential spring, rolling
/// spring), new pairs start from a default state. A law whose state is an empty type stores
/// nothing at all.
#ifndef LITHODEM_CORE_CONTACT_STORE_HPP
#define LITHODEM_CORE_CONTACT_STORE_HPP

#include <lithodem/core/pair_key.hpp>

#include <algorithm>
#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

namespace lithodem {

/// One candidate pair of a detection rebuild: key by stable ids and the current slots of
/// key.lo (slot_i) and key.hi (slot_j).
struct pair_candidate {
  pair_key key;       ///< canonical key (i has the smaller id)
  slot_index slot_i;  ///< slot of key.lo (for wall contacts: the particle's slot)
  slot_index slot_j;  ///< slot of key.hi (for wall contacts: unused, equal to slot_i)
};

/// Sorts candidate pairs by key (lower id, then higher id), as a merge needs them. Keys are
/// unique, so every correct sort gives the same order; where the ids are dense (the largest
/// lower id at most four times the candidate count, as in every scene whose ids are numbered
/// from 0) a counting sort by the lower id followed by an insertion sort of each id's few
/// partners replaces the O(N log N) comparison sort (std::sort otherwise). The scratch
/// buffers keep their capacity, so a rebuild after the first allocates nothing.
class candidate_sorter {
 public:
  /// Sorts \p c in place.
  void operator()(std::vector<pair_candidate>& c) {
    const std::size_t m = c.size();
    particle_id top = 0;
    for (const pair_candidate& x : c) top = std::max(top, x.key.lo);
    if (m < 64 || static_cast<std::size_t>(top) > 4 * m + 1024) {
      std::sort(c.begin(), c.end(),
                [](const pair_candidate& a, const pair_candidate& b) { return a.key < b.key; });
      return;
    }
    // m_start[lo]: first position of the pairs whose lower id is lo.
    m_start.assign(static_cast<std::size_t>(top) + 2, 0);
    for (const pair_candidate& x : c) ++m_start[static_cast<std::size_t>(x.key.lo) + 1];
    for (std::size_t k = 1; k < m_start.size(); ++k) m_start[k] += m_start[k - 1];
    m_out.resize(m);
    m_fill.assign(m_start.begin(), m_start.end() - 1);
    for (const pair_candidate& x : c) m_out[m_fill[x.key.lo]++] = x;
    for (std::size_t lo = 0; lo + 1 < m_start.size(); ++lo) {
      // Each id has a handful of partners: insertion sort by the higher id.
      for (std::size_t k = m_start[lo] + 1; k < m_start[lo + 1]; ++k) {
        const pair_candidate x = m_out[k];
        std::size_t h = k;
        for (; h > m_start[lo] && m_out[h - 1].key.hi > x.key.hi; --h) m_out[h] = m_out[h - 1];
        m_out[h] = x;
      }
    }
    c.swap(m_out);
  }

 private:
  std::vector<std::size_t> m_start, m_fill;
  std::vector<pair_candidate> m_out;
};

/// Keyed per-pair states, sorted by key.
/// \tparam State the law's per-contact state (a regular value type; may be empty).
template <class State>
class contact_store {
 public:
  /// True when the state type carries data (false for history-free laws).
  static constexpr bool stores_state = !std::is_empty_v<State>;
  using state_type = State;

  /// Number of stored pairs.
  std::size_t size() const noexcept { return m_keys.size(); }
  /// Keys, sorted.
  const std::vector<pair_key>& keys() const noexcept { return m_keys; }
  /// Slot of key.lo for each pair.
  const std::vector<slot_index>& slots_i() const noexcept { return m_slot_i; }
  /// Slot of key.hi for each pair.
  const std::vector<slot_index>& slots_j() const noexcept { return m_slot_j; }

  /// State of pair c (a default-constructed value for empty states).
  State state(std::size_t c) const noexcept {
    if constexpr (stores_state) {
      return m_states[c];
    } else {
      (void)c;
      return State{};
    }
  }
  /// Commits the state of pair c.
  void set_state(std::size_t c, const State& s) noexcept {
    if constexpr (stores_state) {
      m_states[c] = s;
    } else {
      (void)c;
      (void)s;
    }
  }
  /// Direct access to the state array (empty for empty states).
  std::vector<State>& states() noexcept { return m_states; }
  const std::vector<State>& states() const noexcept { return m_states; }

  /// Index of the pair with this key, or npos32. O(log N).
  std::uint32_t find(pair_key key) const noexcept {
    auto it = std::lower_bound(m_keys.begin(), m_keys.end(), key);
    if (it == m_keys.end() || *it != key) return npos32;
    return static_cast<std::uint32_t>(it - m_keys.begin());
  }

  /// Replaces the pair list by \p sorted (sorted by key, no duplicates). Pairs present before
  /// keep their state; new pairs get State{}; vanished pairs are dropped.
  void merge(const std::vector<pair_candidate>& sorted) {
    std::vector<State> next_states;
    if constexpr (stores_state) next_states.resize(sorted.size());
    std::size_t old = 0;
    for (std::size_t c = 0; c < sorted.size(); ++c) {
      const auto k = sorted[c].key.packed();
      while (old < m_keys.size() && m_keys[old].packed() < k) ++old;
      if constexpr (stores_state) {
        if (old < m_keys.size() && m_keys[old].packed() == k) next_states[c] = m_states[old];
      }
    }
    m_keys.resize(sorted.size());
    m_slot_i.resize(sorted.size());
    m_slot_j.resize(sorted.size());
    for (std::size_t c = 0; c < sorted.size(); ++c) {
      m_keys[c] = sorted[c].key;
      m_slot_i[c] = sorted[c].slot_i;
      m_slot_j[c] = sorted[c].slot_j;
    }
    if constexpr (stores_state) m_states.swap(next_states);
  }

  /// Removes every pair.
  void clear() noexcept {
    m_keys.clear();
    m_slot_i.clear();
    m_slot_j.clear();
    m_states.clear();
  }

  /// Visits every stored array with its name (checkpointing).
  template <class Visitor>
  void visit_arrays(const char* prefix, Visitor&& visit) {
    const std::string p(prefix);
    visit((p + ".keys").c_str(), m_keys);
    visit((p + ".slot_i").c_str(), m_slot_i);
    visit((p + ".slot_j").c_str(), m_slot_j);
    if constexpr (stores_state) visit((p + ".states").c_str(), m_states);
  }

 private:
  std::vector<pair_key> m_keys;
  std::vector<slot_index> m_slot_i, m_slot_j;
  std::vector<State> m_states;
};

}  // namespace lithodem

#endif
