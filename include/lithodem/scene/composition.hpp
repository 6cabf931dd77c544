/// \file composition.hpp
/// \brief How lithodem::simulation binds its policy arguments to types: the law, detector and
/// integrator bound to the space, the bond state of a bonded law, the wall switch, and the
/// empty slots of the stores a scene does not have. A policy the scene diagnosed as incomplete
/// (contact/concepts.hpp, detect/concepts.hpp, integrate/concepts.hpp) binds to a stand-in,
/// so that the diagnostic stays the first error.
#ifndef LITHODEM_SCENE_COMPOSITION_HPP
#define LITHODEM_SCENE_COMPOSITION_HPP

#include <lithodem/contact/pair.hpp>
#include <lithodem/detect/brute_force.hpp>
#include <lithodem/integrate/concepts.hpp>
#include <lithodem/integrate/velocity_verlet.hpp>

#include <type_traits>

namespace lithodem {

namespace detail {

struct empty_slot {};

// Stands in for a law the scene diagnosed as incomplete, so that the diagnostic stays the
// first error: a contact law that exerts nothing.
template <class Space>
struct placeholder_law {
  using space_type = Space;
  using scalar = typename Space::scalar;
  struct params_type {};
  struct contact_state {};
  explicit placeholder_law(const params_type& = {}) {}
  const params_type& params() const noexcept { return m_params; }
  contact::contact_result<Space, contact_state> contact(const contact::pair_geometry<Space>&,
                                                        const contact::pair_kinematics<Space>&,
                                                        scalar, const contact_state&) const {
    return {};
  }
  contact::pair_stiffness<scalar> stiffness(const contact::pair_geometry<Space>&) const {
    return {};
  }
  scalar elastic_energy(const contact::pair_geometry<Space>&, const contact_state&) const {
    return 0;
  }
  params_type m_params;
};

template <class P, class Space, bool Ok>
struct select_law {
  using type = placeholder_law<Space>;  // after a diagnosed error
};
template <class P, class Space>
struct select_law<P, Space, true> {
  using type = typename P::template bind<Space>;
};

template <class P, class Space, bool Ok>
struct select_detector {
  using type = detect::brute_force_detector<Space>;
};
template <class P, class Space>
struct select_detector<P, Space, true> {
  using type = typename P::template bind<Space>;
};

template <class I, class Space, bool Ok>
struct select_integrator {
  using type = integrate::velocity_verlet;
};
template <class I, class Space>
struct select_integrator<I, Space, true> {
  using type = integrate::bound_integrator_t<I, Space>;
};

template <class L, bool Bonded>
struct bond_state_of {
  using type = empty_slot;
};
template <class L>
struct bond_state_of<L, true> {
  using type = typename L::bond_state;
};

template <class T, bool Enabled>
using maybe = std::conditional_t<Enabled, T, empty_slot>;

template <class W, bool Ok>
struct walls_enabled : std::false_type {};  // placeholder after a diagnosed error
template <class W>
struct walls_enabled<W, true> : std::bool_constant<static_cast<bool>(W::enabled)> {};

}  // namespace detail

}  // namespace lithodem

#endif
