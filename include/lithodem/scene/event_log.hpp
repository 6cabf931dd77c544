/// \file event_log.hpp
/// \brief Bond breakage events, collected by the engine in a deterministic order.
#ifndef LITHODEM_SCENE_EVENT_LOG_HPP
#define LITHODEM_SCENE_EVENT_LOG_HPP

#include <lithodem/contact/pair.hpp>
#include <lithodem/core/pair_key.hpp>
#include <lithodem/core/space.hpp>

#include <cstdint>
#include <vector>

namespace lithodem {

/// One bond breakage.
template <class Space>
struct break_event {
  std::uint64_t step = 0;                                    ///< step at which the bond broke
  double time = 0;                                           ///< simulated time (s)
  particle_id id_i = 0;                                      ///< smaller particle id
  particle_id id_j = 0;                                      ///< larger particle id
  typename Space::vec position;                              ///< contact point (m)
  contact::failure_mode mode = contact::failure_mode::none;  ///< how it broke
  double released_energy = 0;                                ///< bond strain energy released (J)
};

/// Breakage events in the order they happened; within a step, in bond-key order.
template <class Space>
class event_log {
 public:
  /// All events so far.
  const std::vector<break_event<Space>>& events() const noexcept { return m_events; }
  /// Number of events.
  std::size_t size() const noexcept { return m_events.size(); }
  /// Appends one event.
  void push(const break_event<Space>& e) {
    m_events.push_back(e);
    ++m_counts[static_cast<std::size_t>(e.mode)];
  }
  /// Number of breaks of one mode.
  std::size_t count(contact::failure_mode m) const noexcept {
    return m_counts[static_cast<std::size_t>(m)];
  }
  /// Removes every event.
  void clear() noexcept {
    m_events.clear();
    m_counts.assign(5, 0);
  }
  /// Visits the stored arrays (checkpointing).
  template <class Visitor>
  void visit_arrays(Visitor&& visit) {
    visit("events", m_events);
    visit("event_counts", m_counts);
  }

 private:
  std::vector<break_event<Space>> m_events;
  std::vector<std::uint64_t> m_counts = std::vector<std::uint64_t>(5, 0);
};

}  // namespace lithodem

#endif
