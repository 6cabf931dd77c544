/// \file bond_store.hpp
/// \brief Persistent store of bonds, independent of the detection range.
///
/// Bonds are topology, contacts are proximity: a bond is created by bond installation and
/// lives until it breaks, however far its particles move apart (LAMMPS PR #4685 shows what
/// goes wrong when bonds are kept alive by neighbour-list reach). Bonds are sorted by
/// pair_key, so the bond loop and the order of breakage events are deterministic.
#ifndef LITHODEM_CORE_BOND_STORE_HPP
#define LITHODEM_CORE_BOND_STORE_HPP

#include <lithodem/core/contact_store.hpp>
#include <lithodem/core/pair_key.hpp>

#include <algorithm>
#include <numeric>
#include <string>
#include <vector>

namespace lithodem {

/// Sorted store of intact bonds and their states.
/// \tparam BondState the bonded law's per-bond state.
template <class BondState>
class bond_store {
 public:
  using state_type = BondState;

  /// Number of intact bonds.
  std::size_t size() const noexcept { return m_keys.size(); }
  /// Keys, sorted.
  const std::vector<pair_key>& keys() const noexcept { return m_keys; }
  /// Slot of key.lo.
  const std::vector<slot_index>& slots_i() const noexcept { return m_slot_i; }
  /// Slot of key.hi.
  const std::vector<slot_index>& slots_j() const noexcept { return m_slot_j; }
  /// Bond states.
  std::vector<BondState>& states() noexcept { return m_states; }
  const std::vector<BondState>& states() const noexcept { return m_states; }

  /// Index of the bond with this key, or npos32.
  std::uint32_t find(pair_key key) const noexcept {
    auto it = std::lower_bound(m_keys.begin(), m_keys.end(), key);
    if (it == m_keys.end() || *it != key) return npos32;
    return static_cast<std::uint32_t>(it - m_keys.begin());
  }

  /// Inserts bonds (any order). Existing keys are kept unchanged (a pair is bonded at most
  /// once). Returns the number of bonds actually added.
  std::size_t insert(const std::vector<pair_candidate>& pairs,
                     const std::vector<BondState>& states) {
    std::size_t added = 0;
    std::vector<std::size_t> order(pairs.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::sort(order.begin(), order.end(),
              [&](std::size_t a, std::size_t b) { return pairs[a].key < pairs[b].key; });
    std::vector<pair_key> keys;
    std::vector<slot_index> si, sj;
    std::vector<BondState> st;
    keys.reserve(m_keys.size() + pairs.size());
    std::size_t a = 0, b = 0;
    while (a < m_keys.size() || b < order.size()) {
      const bool take_old =
          b == order.size() || (a < m_keys.size() && m_keys[a] <= pairs[order[b]].key);
      if (take_old) {
        if (b < order.size() && m_keys[a] == pairs[order[b]].key) ++b;  // already bonded
        keys.push_back(m_keys[a]);
        si.push_back(m_slot_i[a]);
        sj.push_back(m_slot_j[a]);
        st.push_back(m_states[a]);
        ++a;
      } else {
        const auto& p = pairs[order[b]];
        if (keys.empty() || keys.back() != p.key) {
          keys.push_back(p.key);
          si.push_back(p.slot_i);
          sj.push_back(p.slot_j);
          st.push_back(states[order[b]]);
          ++added;
        }
        ++b;
      }
    }
    m_keys.swap(keys);
    m_slot_i.swap(si);
    m_slot_j.swap(sj);
    m_states.swap(st);
    return added;
  }

  /// Removes the bonds whose flag is non-zero, keeping the order of the others.
  void erase_flagged(const std::vector<char>& flag) {
    std::size_t w = 0;
    for (std::size_t b = 0; b < m_keys.size(); ++b) {
      if (flag[b]) continue;
      m_keys[w] = m_keys[b];
      m_slot_i[w] = m_slot_i[b];
      m_slot_j[w] = m_slot_j[b];
      m_states[w] = m_states[b];
      ++w;
    }
    m_keys.resize(w);
    m_slot_i.resize(w);
    m_slot_j.resize(w);
    m_states.resize(w);
  }

  /// Re-resolves slots from ids after particles were removed or reordered; drops bonds whose
  /// particles no longer exist. \p slot_of maps a stable id to its slot (npos32 if gone).
  template <class SlotOf>
  void refresh_slots(SlotOf&& slot_of) {
    std::vector<char> gone(m_keys.size(), 0);
    for (std::size_t b = 0; b < m_keys.size(); ++b) {
      m_slot_i[b] = slot_of(m_keys[b].lo);
      m_slot_j[b] = slot_of(m_keys[b].hi);
      gone[b] = m_slot_i[b] == npos32 || m_slot_j[b] == npos32;
    }
    erase_flagged(gone);
  }

  /// Removes every bond.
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
    visit((p + ".states").c_str(), m_states);
  }

 private:
  std::vector<pair_key> m_keys;
  std::vector<slot_index> m_slot_i, m_slot_j;
  std::vector<BondState> m_states;
};

}  // namespace lithodem

#endif
