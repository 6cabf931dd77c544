// A wall policy that does not say whether the scene has walls.
// expect: wall policy: needs 'static constexpr bool enabled' (use boundary::rigid_walls or boundary::no_walls)
#include <lithodem/core/simulation.hpp>

namespace ld = lithodem;

struct floor_only {
#ifndef LITHODEM_COMPILE_FAIL
  static constexpr bool enabled = true;
#endif
};

int main() {
  ld::simulation<ld::dim2, ld::detect::brute_force, ld::contact::linear,
                 ld::integrate::velocity_verlet, ld::damping::local, floor_only>
      sim;
  sim.add_particle({0.0, 1e-3}, 1e-3, 2700);
  sim.set_gravity({0.0, -9.81});
  sim.set_time_step_from_critical(0.2);
  sim.run(10);
}
