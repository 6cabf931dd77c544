// A user-written law that opts into a fast path (using pair_kernel = ...;) with a kernel that
// forgets evaluate(), the function the scene hands its contact ranges.
// expect: pair kernel: needs 'template <bool Mixed, class ScalarPair> static std::size_t evaluate(const law&, const kernel::pair_batch<space_type, contact_state>&, std::size_t begin, std::size_t end, ScalarPair&&)'
#include <lithodem/contact/kernel.hpp>

#include "spring_law.hpp"

#include <cstddef>

namespace ld = lithodem;

// The kernel hands every pair back to the scalar path (enough for the twin to compile).
struct spring_kernel {
  template <class Law>
  static bool applies(const Law&) noexcept {
    return true;
  }
#ifndef LITHODEM_COMPILE_FAIL
  template <bool Mixed, class Law, class ScalarPair>
  static std::size_t evaluate(
      const Law&, const ld::contact::kernel::pair_batch<ld::dim2, typename Law::contact_state>&,
      std::size_t begin, std::size_t end, ScalarPair&& scalar_pair) {
    std::size_t touching = 0;
    for (std::size_t c = begin; c < end; ++c) touching += scalar_pair(c);
    return touching;
  }
#endif
};

// The shared spring law, opted into the fast path.
template <class Space>
class kernel_spring_law : public spring_case::spring_law<Space> {
 public:
  using spring_case::spring_law<Space>::spring_law;
  using pair_kernel = spring_kernel;
};

int main() {
  using scene =
      ld::simulation<ld::dim2, ld::detect::brute_force, spring_case::policy<kernel_spring_law>>;
  static_assert(scene::has_pair_kernel);
  spring_case::two_discs_collide<scene>();
}
