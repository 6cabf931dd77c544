// The law class itself passed where the scene expects a law *policy* (a tag type with
// `template <class Space> using bind = ...;`, so that the scene supplies the space).
// expect: contact law policy: needs a member 'template <class Space> using bind = your_law<Space>;' naming the law for a space
#include "spring_law.hpp"

using namespace spring_case;

int main() {
#ifndef LITHODEM_COMPILE_FAIL
  two_discs_collide<ld::simulation<ld::dim2, ld::detect::brute_force, spring>>();
#else
  two_discs_collide<ld::simulation<ld::dim2, ld::detect::brute_force, spring_law<ld::dim2>>>();
#endif
}
