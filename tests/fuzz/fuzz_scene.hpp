// The scene the checkpoint harness loads into and the corpus generator saves from: 2D, a
// bonded law (bonds, bond states, break events), walls (wall contacts) and local damping, so
// that a checkpoint of it holds every kind of state entry.
#ifndef LITHODEM_TESTS_FUZZ_SCENE_HPP
#define LITHODEM_TESTS_FUZZ_SCENE_HPP

#include <lithodem/contact/parallel_bond.hpp>
#include <lithodem/core/simulation.hpp>
#include <lithodem/detect/cell_grid.hpp>
#include <lithodem/integrate/damping.hpp>

namespace lithodem::fuzz {

using checkpoint_scene = simulation<dim2, detect::cell_grid, contact::parallel_bond,
                                    integrate::velocity_verlet, damping::local>;

inline contact::parallel_bond_params checkpoint_scene_params() {
  contact::parallel_bond_params p;
  p.kn = 1.0e7;
  p.ks = 4.0e6;
  p.bond_normal_stiffness = 5.0e9;
  p.bond_shear_stiffness = 2.0e9;
  p.tensile_strength = 2.0e5;
  p.shear_strength = 4.0e5;
  return p;
}

inline checkpoint_scene make_checkpoint_scene() {
  return checkpoint_scene(checkpoint_scene_params(), damping::local{0.3});
}

}  // namespace lithodem::fuzz

#endif
