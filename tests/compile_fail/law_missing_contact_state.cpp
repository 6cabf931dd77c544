// A user-written contact law whose per-contact state is not called contact_state (the engine
// looks the type up by that name; a history-free law declares an empty struct).
// expect: contact law: needs 'using contact_state = ...;' (per-contact state; an empty struct for a history-free law)
#include "spring_law.hpp"

using namespace spring_case;

template <class Space>
class misnamed_state_law : public spring_parts<Space> {
 public:
  using spring_parts<Space>::spring_parts;
  using state = spring_state;
#ifndef LITHODEM_COMPILE_FAIL
  using contact_state = state;
#endif
  typename misnamed_state_law::result_type contact(const ld::contact::pair_geometry<Space>& g,
                                                   const ld::contact::pair_kinematics<Space>&,
                                                   typename Space::scalar, const state&) const {
    return this->spring(g);
  }
};

int main() {
  two_discs_collide<
      ld::simulation<ld::dim2, ld::detect::brute_force, policy<misnamed_state_law>>>();
}
