// The integrator protocol is the step view's, not the scene's: a user of the scene cannot call
// kick/drift/pack_state, an integrator reaches them through lithodem::step_view
// (scene/step_view.hpp). A user-written integrator (position Verlet through the view) steps
// a head-on collision of two equal discs: momentum is conserved (to rounding) and the
// velocities swap, as for an elastic collision of equal masses (restitution 1: no dashpot).
#include <doctest/doctest.h>

#include <lithodem/core/simulation.hpp>
#include <lithodem/detect/brute_force.hpp>

#include <cmath>
#include <type_traits>
#include <vector>

namespace ld = lithodem;

namespace {

std::size_t view_steps = 0;

struct position_verlet {
  static constexpr int order = 2;
  template <class System>
  void step(System& sys) const {
    static_assert(std::is_same_v<System, ld::step_view<typename System::scene_type>>);
    const auto dt = sys.time_step();
    sys.begin_step();
    sys.drift(dt / 2);
    sys.evaluate_forces();
    sys.kick(dt);
    sys.drift(dt / 2);
    sys.end_step();
    ++view_steps;
  }
};

using scene = ld::simulation<ld::dim2, ld::detect::brute_force, ld::contact::linear,
                             position_verlet, ld::damping::none, ld::boundary::no_walls>;

template <class S>
concept protocol_public = requires(S& s, std::vector<double>& y) {
  s.kick(0.0);
  s.drift(0.0);
  s.begin_step();
  s.evaluate_forces();
  s.end_step();
  s.pack_state(y);
  s.finish_external_step(y, 0.0);
};
static_assert(!protocol_public<scene>, "the integrator protocol is private to the scene");
static_assert(protocol_public<ld::step_view<scene>>, "the step view offers it");

}  // namespace

TEST_CASE("a user integrator steps the scene through the step view") {
  ld::contact::linear_params p;
  p.kn = 1e6;
  p.ks = 0;
  p.friction = 0;
  scene s(p);
  const double v0 = 0.5;
  s.add_particle({0.0, 0.0}, 1e-3, 2700, {v0, 0.0});
  s.add_particle({2.2e-3, 0.0}, 1e-3, 2700, {-v0, 0.0});
  s.set_time_step_from_critical(0.05);
  view_steps = 0;
  // Long enough for the discs to meet (0.2 mm gap at 1 m/s) and part again.
  const auto n = static_cast<std::uint64_t>(std::ceil(2e-3 / s.time_step()));
  s.run(n);
  CHECK(view_steps == n);
  CHECK(s.step_count() == n);
  const auto& v = s.particles().velocities();
  CHECK(std::abs(v[0][0] + v[1][0]) < 1e-12);            // momentum, equal masses
  CHECK(v[0][0] == doctest::Approx(-v0).epsilon(1e-3));  // the velocities swapped
  CHECK(v[1][0] == doctest::Approx(v0).epsilon(1e-3));
}
