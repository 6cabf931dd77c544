// A user-written law that opts into a fast path (using pair_kernel = ...;) with a kernel that
// forgets evaluate(), the function the scene hands its contact ranges.
// expect: pair kernel: needs 'template <bool Mixed, class ScalarPair> static std::size_t evaluate(const law&, const kernel::pair_batch<space_type, contact_state>&, std::size_t begin, std::size_t end, ScalarPair&&)'
#include <lithodem/contact/kernel.hpp>
#include <lithodem/core/simulation.hpp>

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

// Linear normal spring without friction or history.
template <class Space>
class spring_law {
 public:
  using space_type = Space;
  using scalar = typename Space::scalar;
  struct params_type {
    double kn = 1.0e6;  // N/m
  };
  struct contact_state {};
  using pair_kernel = spring_kernel;
  explicit spring_law(const params_type& p) : m_params(p) { ld::check::positive("kn", p.kn); }
  const params_type& params() const { return m_params; }
  ld::contact::contact_result<Space, contact_state> contact(
      const ld::contact::pair_geometry<Space>& g, const ld::contact::pair_kinematics<Space>&,
      scalar, const contact_state&) const {
    ld::contact::contact_result<Space, contact_state> r;
    r.f.force = (g.overlap > 0 ? scalar(m_params.kn) * g.overlap : scalar(0)) * g.normal;
    r.f.moment = ld::geom::zero_angvel<Space>();
    return r;
  }
  ld::contact::pair_stiffness<scalar> stiffness(const ld::contact::pair_geometry<Space>&) const {
    ld::contact::pair_stiffness<scalar> s;
    s.normal = scalar(m_params.kn);
    return s;
  }
  scalar elastic_energy(const ld::contact::pair_geometry<Space>& g, const contact_state&) const {
    return g.overlap > 0 ? scalar(0.5 * m_params.kn) * g.overlap * g.overlap : scalar(0);
  }

 private:
  params_type m_params;
};

struct spring {
  template <class Space>
  using bind = spring_law<Space>;
};

int main() {
  using scene = ld::simulation<ld::dim2, ld::detect::brute_force, spring>;
  static_assert(scene::has_pair_kernel);
  scene sim;
  sim.add_particle({0.0, 0.0}, 1e-3, 2700);
  sim.add_particle({2.1e-3, 0.0}, 1e-3, 2700, {-1.0, 0.0});
  sim.set_time_step_from_critical(0.2);
  sim.run(10);
}
