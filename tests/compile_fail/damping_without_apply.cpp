// A user-written damping policy that names its function damp() instead of apply().
// expect: damping: needs 'template <class Space> scalar apply(particle_store<Space>&) const' returning the power of the damping forces (W)
#include <lithodem/core/simulation.hpp>

namespace ld = lithodem;

// Viscous background damping F -= c m v (a global drag), returning its power.
struct background_drag {
  double rate = 10.0;  // c (1/s)
  void validate() const { ld::check::non_negative("background_drag.rate", rate); }
  template <class Space>
  typename Space::scalar damp(ld::particle_store<Space>& p) const {
    typename Space::scalar power = 0;
    for (std::size_t s = 0; s < p.size(); ++s) {
      const auto f = (-rate * p.masses()[s]) * p.velocities()[s];
      p.forces()[s] += f;
      power += f.dot(p.velocities()[s]);
    }
    return power;
  }
#ifndef LITHODEM_COMPILE_FAIL
  template <class Space>
  typename Space::scalar apply(ld::particle_store<Space>& p) const {
    return damp(p);
  }
#endif
};

int main() {
  ld::simulation<ld::dim2, ld::detect::brute_force, ld::contact::linear,
                 ld::integrate::velocity_verlet, background_drag>
      sim;
  sim.add_particle({0.0, 0.0}, 1e-3, 2700);
  sim.add_particle({2.1e-3, 0.0}, 1e-3, 2700, {-1.0, 0.0});
  sim.set_time_step_from_critical(0.2);
  sim.run(10);
}
