// A contact state without a default constructor: the engine must create the state of a new
// contact (and copy states into checkpoints), so it has to be a regular value type.
// expect: contact law: 'contact_state' must be default-constructible and trivially copyable, as it is copied bytewise (plain scalars and Eigen fixed-size vectors; no std::vector, std::string or pointer)
#include "spring_law.hpp"

using namespace spring_case;

struct aged_state {
  double age = 0;  // s
#ifdef LITHODEM_COMPILE_FAIL
  explicit aged_state(double a) : age(a) {}
#endif
};

template <class Space>
class aged_law : public spring_parts<Space, aged_state> {
 public:
  using spring_parts<Space, aged_state>::spring_parts;
  using contact_state = aged_state;
  typename aged_law::result_type contact(const ld::contact::pair_geometry<Space>& g,
                                         const ld::contact::pair_kinematics<Space>&,
                                         typename Space::scalar dt,
                                         const contact_state& previous) const {
    return this->spring(g, contact_state{previous.age + dt});
  }
};

int main() {
  two_discs_collide<ld::simulation<ld::dim2, ld::detect::brute_force, policy<aged_law>>>();
}
