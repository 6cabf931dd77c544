// One of the two translation units of abi_namespace (see abi_main.cpp).
#include "abi_scene.hpp"

#include <lithodem/contact/linear.hpp>
#include <lithodem/detect/cell_grid.hpp>
#include <lithodem/scene/simulation.hpp>

abi_report report_openmp() {
  using scene = LITHODEM_ABI_SCENE;
  return {&typeid(scene), &typeid(scene::detector_type), LITHODEM_HAS_OPENMP != 0};
}
