/// \file odeint.hpp
/// \brief Adapter that advances a scene with a Boost.Odeint explicit stepper.
///
/// The scene state (positions, orientations, velocities, angular velocities) is packed into
/// one std::vector<scalar> and the stepper calls the scene's force evaluation at each stage.
/// Stage evaluations do not commit contact states: an incremental spring sees the displacement
/// since the committed state (v_rel * (t_stage - t_0)), and the state is committed once, at
/// the end of the step, from the final positions. The translational and rotational dynamics
/// of frictionless or absolute-force contacts are therefore integrated at the stepper's full
/// order (e.g. 4 for runge_kutta4); the history of incremental tangential and rolling springs
/// is integrated at first order. Use these steppers for accuracy studies; they cost several
/// force evaluations per step (runge_kutta4: 4 + 1 commit).
///
/// The steppers resize their internal buffers at every step (odeint's always_resizer, a size
/// comparison when nothing changed): the default initially_resizer sizes them once, at the
/// first step, and a scene that gains or loses particles afterwards would overrun them.
/// The stepper runs on a local clock that starts at 0 each step, so that a stage offset
/// t - t0 is exact even in single precision after a long run.
///
/// Only this header includes Boost.Odeint.
#ifndef LITHODEM_INTEGRATE_ODEINT_HPP
#define LITHODEM_INTEGRATE_ODEINT_HPP

#include <boost/numeric/odeint/algebra/default_operations.hpp>
#include <boost/numeric/odeint/algebra/range_algebra.hpp>
#include <boost/numeric/odeint/stepper/euler.hpp>
#include <boost/numeric/odeint/stepper/runge_kutta4.hpp>
#include <boost/numeric/odeint/stepper/runge_kutta_cash_karp54.hpp>
#include <boost/numeric/odeint/util/resizer.hpp>

#include <vector>

namespace lithodem::integrate {

/// Runs a Boost.Odeint explicit stepper. \tparam StepperOf maps a state type to the stepper
/// type; \tparam Order is the stepper's nominal order.
template <template <class State> class StepperOf, int Order>
struct odeint_stepper {
  /// Nominal global order of accuracy.
  static constexpr int order = Order;

  /// The stepper bound to a space (owns the Odeint stepper and the packed state).
  template <class Space>
  struct bound {
    static constexpr int order = Order;
    using scalar = typename Space::scalar;
    using state_type = std::vector<scalar>;

    /// Advances the system by one time step.
    template <class System>
    void step(System& sys) {
      const scalar dt = sys.time_step();
      sys.begin_step();
      sys.pack_state(m_y0);
      m_y = m_y0;
      // t is the time since the start of the step (the stage offset).
      auto rhs = [&](const state_type& y, state_type& dydt, scalar t) {
        sys.unpack_state(y);
        sys.evaluate_trial_forces(t);
        sys.state_derivative(dydt);
      };
      m_stepper.do_step(rhs, m_y, scalar(0), dt);
      sys.unpack_state(m_y);
      sys.finish_external_step(m_y0, dt);
      sys.evaluate_forces();
      sys.end_step();
    }

    StepperOf<state_type> m_stepper;
    state_type m_y, m_y0;
  };

  template <class Space>
  using bind = bound<Space>;
};

namespace detail {
namespace odeint = boost::numeric::odeint;
// Full parameter lists only to name always_resizer (see the file comment).
template <class State>
using odeint_euler_of =
    odeint::euler<State, typename State::value_type, State, typename State::value_type,
                  odeint::range_algebra, odeint::default_operations, odeint::always_resizer>;
template <class State>
using odeint_rk4_of =
    odeint::runge_kutta4<State, typename State::value_type, State, typename State::value_type,
                         odeint::range_algebra, odeint::default_operations, odeint::always_resizer>;
template <class State>
using odeint_cash_karp54_of =
    odeint::runge_kutta_cash_karp54<State, typename State::value_type, State,
                                    typename State::value_type, odeint::range_algebra,
                                    odeint::default_operations, odeint::always_resizer>;
}  // namespace detail

/// Odeint explicit Euler (order 1).
using odeint_euler = odeint_stepper<detail::odeint_euler_of, 1>;
/// Odeint classical Runge-Kutta (order 4).
using odeint_rk4 = odeint_stepper<detail::odeint_rk4_of, 4>;
/// Odeint Cash-Karp 5(4) used at fixed step (order 5).
using odeint_cash_karp54 = odeint_stepper<detail::odeint_cash_karp54_of, 5>;

}  // namespace lithodem::integrate

#endif
