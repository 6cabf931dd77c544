// A user-written contact law that forgets contact(), the function that computes the force.
// expect: contact law: needs 'contact_result<space_type, contact_state> contact(const pair_geometry<space_type>&, const pair_kinematics<space_type>&, scalar dt, const contact_state& previous) const'
#include "spring_law.hpp"

using namespace spring_case;

template <class Space>
class forgetful_law : public spring_parts<Space> {
 public:
  using spring_parts<Space>::spring_parts;
  using contact_state = spring_state;
#ifndef LITHODEM_COMPILE_FAIL
  typename forgetful_law::result_type contact(const ld::contact::pair_geometry<Space>& g,
                                              const ld::contact::pair_kinematics<Space>&,
                                              typename Space::scalar, const contact_state&) const {
    return this->spring(g);
  }
#endif
};

int main() {
  two_discs_collide<ld::simulation<ld::dim2, ld::detect::brute_force, policy<forgetful_law>>>();
}
