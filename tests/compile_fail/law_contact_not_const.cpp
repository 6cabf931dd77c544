// A contact law whose contact() is not a const member function: the diagnosis is the one fix,
// not the whole signature again.
// expect: contact law: 'contact()' must be a const member function: add 'const' after its parameter list (a law is pure; its state is the argument)
#include "spring_law.hpp"

using namespace spring_case;

#ifdef LITHODEM_COMPILE_FAIL
#define SPRING_CASE_CONST
#else
#define SPRING_CASE_CONST const
#endif

template <class Space>
class mutable_law : public spring_parts<Space> {
 public:
  using spring_parts<Space>::spring_parts;
  using contact_state = spring_state;
  typename mutable_law::result_type contact(const ld::contact::pair_geometry<Space>& g,
                                            const ld::contact::pair_kinematics<Space>&,
                                            typename Space::scalar,
                                            const contact_state&) SPRING_CASE_CONST {
    return this->spring(g);
  }
};

int main() {
  two_discs_collide<ld::simulation<ld::dim2, ld::detect::brute_force, policy<mutable_law>>>();
}
