// A contact state that owns heap memory (a std::vector): the engine copies contact states
// bytewise (checkpoints, the contact store), which would share and then free that memory twice.
// expect: contact law: 'contact_state' must be default-constructible and trivially copyable, as it is copied bytewise (plain scalars and Eigen fixed-size vectors; no std::vector, std::string or pointer)
#include "spring_law.hpp"

#include <vector>

using namespace spring_case;

// The overlaps of the last steps (a history the law might smooth over).
struct history_state {
#ifdef LITHODEM_COMPILE_FAIL
  std::vector<double> overlaps;  // m
#else
  double overlaps[4] = {};  // m
#endif
};

template <class Space>
class history_law : public spring_parts<Space, history_state> {
 public:
  using spring_parts<Space, history_state>::spring_parts;
  using contact_state = history_state;
  typename history_law::result_type contact(const ld::contact::pair_geometry<Space>& g,
                                            const ld::contact::pair_kinematics<Space>&,
                                            typename Space::scalar,
                                            const contact_state& previous) const {
    contact_state next = previous;
    next.overlaps[0] = g.overlap;
    return this->spring(g, next);
  }
};

int main() {
  two_discs_collide<ld::simulation<ld::dim2, ld::detect::brute_force, policy<history_law>>>();
}
