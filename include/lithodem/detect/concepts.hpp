/// \file concepts.hpp
/// \brief The detection policy slot (broad phase).
///
/// A detection policy is a tag type with `template <class Space> using bind = ...;`. The bound
/// detector appends to `out` every pair of slots (a, b), a != b, each pair once, whose centre
/// distance is below r_a + r_b + skin, for the particles inside `domain`. The engine turns the
/// pairs into keys, sorts them and merges them with the persistent contact store, and rebuilds
/// only when some particle may have moved by more than skin/2 (Verlet skin).
#ifndef LITHODEM_DETECT_CONCEPTS_HPP
#define LITHODEM_DETECT_CONCEPTS_HPP

#include <lithodem/core/box.hpp>
#include <lithodem/core/pair_key.hpp>
#include <lithodem/core/particle_store.hpp>

#include <concepts>
#include <vector>

namespace lithodem::detect {

/// Two slots whose particles are closer than r_a + r_b + skin.
struct slot_pair {
  slot_index a;  ///< one slot
  slot_index b;  ///< the other slot
};

/// The policy names a detector for a space through `bind<Space>`.
template <class P, class Space>
concept detector_policy_binds = requires {
  typename P::template bind<Space>;
};

/// A bound detector.
template <class D, class Space>
concept detector = std::default_initializable<D> &&
    requires(D& d, const particle_store<Space>& p, const box<Space>& domain,
             typename Space::scalar skin, std::vector<slot_pair>& out) {
  d.find_pairs(p, domain, skin, out);
};

/// A detection policy for a space.
template <class P, class Space>
concept detector_policy =
    detector_policy_binds<P, Space> && detector<typename P::template bind<Space>, Space>;

/// Checks a detection policy, one static_assert line per unmet requirement.
template <class P, class Space>
consteval bool diagnose_detector() {
  if constexpr (!detector_policy_binds<P, Space>) {
    static_assert(detector_policy_binds<P, Space>,
                  "detection policy: needs a member 'template <class Space> using bind = "
                  "your_detector<Space>;'");
    return false;
  } else {
    using D = typename P::template bind<Space>;
    static_assert(std::default_initializable<D>, "detector: must be default-constructible");
    static_assert(
        requires(D & d, const particle_store<Space>& p, const box<Space>& domain,
                 typename Space::scalar skin,
                 std::vector<slot_pair>& out) { d.find_pairs(p, domain, skin, out); },
        "detector: needs 'void find_pairs(const particle_store<Space>&, const "
        "box<Space>& domain, scalar skin, std::vector<detect::slot_pair>& out)' that "
        "appends every pair closer than r_a + r_b + skin");
    return detector<D, Space>;
  }
}

}  // namespace lithodem::detect

#endif
