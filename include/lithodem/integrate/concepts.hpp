/// \file concepts.hpp
/// \brief The integrator and damping policy slots.
///
/// An integrator is a type with `static constexpr int order` (its nominal global order of
/// accuracy, checked by the convergence tests) and a member template
/// `template <class System> void step(System& sys)` that advances the scene by one time step
/// through the system interface, the lithodem::step_view (scene/step_view.hpp) the scene hands
/// it (the scene's own protocol members are private):
///
/// | call                         | does                                                        |
/// |------------------------------|-------------------------------------------------------------|
/// | `sys.begin_step()`           | makes the forces of the current state available              |
/// | `sys.kick(h)`                | v += h F/m, omega += h T/I on the free degrees of freedom    |
/// | `sys.drift(h)`               | x += h v, rotation += h omega, walls move; instability guard |
/// | `sys.evaluate_forces()`      | forces at the current state, contact states committed       |
/// | `sys.end_step()`             | time and step counter advance, servo walls update           |
///
/// The view also offers two fused calls with the same results as their parts, in
/// fewer passes: `sys.kick_drift(hk, hd)` (kick(hk) then drift(hd)) and
/// `sys.evaluate_forces_and_kick(h)` (evaluate_forces() then kick(h)); velocity Verlet uses
/// them where present.
///
/// An integrator that needs the space's scalar (e.g. to own a Boost.Odeint stepper) may instead
/// provide `template <class Space> using bind = ...;` naming the bound integrator.
///
/// A damping policy provides `template <class Space> scalar apply(particle_store<Space>&) const`
/// that adds the damping forces to the resultant forces and torques and returns their power
/// (W, <= 0), and `void validate() const`.
#ifndef LITHODEM_INTEGRATE_CONCEPTS_HPP
#define LITHODEM_INTEGRATE_CONCEPTS_HPP

#include <lithodem/core/particle_store.hpp>

#include <concepts>
#include <type_traits>

namespace lithodem::integrate {

namespace detail {
template <class I, class Space>
struct bound_integrator {
  using type = I;
};
template <class I, class Space>
requires requires { typename I::template bind<Space>; }
struct bound_integrator<I, Space> {
  using type = typename I::template bind<Space>;
};
}  // namespace detail

/// The integrator actually stored by a scene: I::bind<Space> if present, else I.
template <class I, class Space>
using bound_integrator_t = typename detail::bound_integrator<I, Space>::type;

/// The integrator declares its nominal order.
template <class I, class Space>
concept integrator_has_order = requires {
  { bound_integrator_t<I, Space>::order } -> std::convertible_to<int>;
};

/// An integrator policy (the step() member template is checked when the scene steps).
template <class I, class Space>
concept integrator_policy =
    std::default_initializable<bound_integrator_t<I, Space>> && integrator_has_order<I, Space>;

/// Checks an integrator policy, one static_assert line per unmet requirement.
template <class I, class Space>
consteval bool diagnose_integrator() {
  static_assert(std::default_initializable<bound_integrator_t<I, Space>>,
                "integrator: must be default-constructible");
  static_assert(integrator_has_order<I, Space>, "integrator: needs 'static constexpr int order = "
                                                "...;' (nominal order of accuracy)");
  return integrator_policy<I, Space>;
}

/// Checks that an integrator can step a system (used inside simulation::step()).
template <class I, class System>
concept integrator_steps = requires(I& i, System& s) {
  i.step(s);
};

/// A damping policy for a space.
template <class P, class Space>
concept damping_policy = std::default_initializable<P> &&
    requires(const P& d, particle_store<Space>& p) {
  { d.apply(p) } -> std::convertible_to<typename Space::scalar>;
  d.validate();
};

/// Checks a damping policy, one static_assert line per unmet requirement.
template <class P, class Space>
consteval bool diagnose_damping() {
  static_assert(std::default_initializable<P>, "damping: must be default-constructible");
  static_assert(
      requires(const P& d, particle_store<Space>& p) {
        { d.apply(p) } -> std::convertible_to<typename Space::scalar>;
      },
      "damping: needs 'template <class Space> scalar apply(particle_store<Space>&) "
      "const' returning the power of the damping forces (W)");
  static_assert(
      requires(const P& d) { d.validate(); },
      "damping: needs 'void validate() const' that throws on bad parameters");
  return damping_policy<P, Space>;
}

}  // namespace lithodem::integrate

#endif
