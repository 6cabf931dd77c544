// The spring law the contact-law compile-fail cases share: a linear normal spring without
// friction or history, in parts, so that each case writes only the member it breaks.
//
// spring_parts<Space, State> holds what every case keeps (types, parameters, the constructor
// that validates them, stiffness, elastic energy, the force); a case derives from it, declares
// contact_state and contact() (or gets them wrong), and runs its scene with
// two_discs_collide<Scene>(). spring_law / spring is the complete, valid law.
#ifndef LITHODEM_TESTS_COMPILE_FAIL_SPRING_LAW_HPP
#define LITHODEM_TESTS_COMPILE_FAIL_SPRING_LAW_HPP

#include <lithodem/core/simulation.hpp>

namespace spring_case {

namespace ld = lithodem;

/// The per-contact state of the spring: it has no history.
struct spring_state {};

template <class Space, class State = spring_state>
class spring_parts {
 public:
  using space_type = Space;
  using scalar = typename Space::scalar;
  using result_type = ld::contact::contact_result<Space, State>;
  struct params_type {
    double kn = 1.0e6;  // N/m
  };
  explicit spring_parts(const params_type& p) : m_params(p) { ld::check::positive("kn", p.kn); }
  const params_type& params() const { return m_params; }
  ld::contact::pair_stiffness<scalar> stiffness(const ld::contact::pair_geometry<Space>&) const {
    ld::contact::pair_stiffness<scalar> s;
    s.normal = scalar(m_params.kn);
    return s;
  }
  scalar elastic_energy(const ld::contact::pair_geometry<Space>& g, const State&) const {
    return g.overlap > 0 ? scalar(0.5 * m_params.kn) * g.overlap * g.overlap : scalar(0);
  }

 protected:
  // The force on j of a contact that starts from `next` (the state to commit).
  result_type spring(const ld::contact::pair_geometry<Space>& g, State next = {}) const {
    result_type r{{}, next};
    r.f.force = (g.overlap > 0 ? scalar(m_params.kn) * g.overlap : scalar(0)) * g.normal;
    return r;
  }

 private:
  params_type m_params;
};

/// The complete spring law.
template <class Space>
class spring_law : public spring_parts<Space> {
 public:
  using spring_parts<Space>::spring_parts;
  using contact_state = spring_state;
  typename spring_law::result_type contact(const ld::contact::pair_geometry<Space>& g,
                                           const ld::contact::pair_kinematics<Space>&,
                                           typename Space::scalar, const contact_state&) const {
    return this->spring(g);
  }
};

/// The policy of a law template: `bind<Space>` names it for the scene's space.
template <template <class> class Law>
struct policy {
  template <class Space>
  using bind = Law<Space>;
};

using spring = policy<spring_law>;

/// Two discs, one moving onto the other, for a few steps.
template <class Scene>
void two_discs_collide() {
  Scene sim;
  sim.add_particle({0.0, 0.0}, 1e-3, 2700);
  sim.add_particle({2.1e-3, 0.0}, 1e-3, 2700, {-1.0, 0.0});
  sim.set_time_step_from_critical(0.2);
  sim.run(10);
}

}  // namespace spring_case

#endif
