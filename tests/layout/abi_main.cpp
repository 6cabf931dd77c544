// A program whose translation units are compiled with and without OpenMP, both naming
// lithodem::simulation<dim2, cell_grid, linear>. The scene's member functions (and the cell
// grid's search) have different bodies in the two, so the two must be different types (their
// inline namespaces, core/config.hpp): otherwise the linker keeps one body for both and one
// translation unit silently runs the other's code.
#include "abi_scene.hpp"

#include <cstdio>

int main() {
  const abi_report omp = report_openmp(), serial = report_serial();
  std::printf("with OpenMP:    %s (LITHODEM_HAS_OPENMP=%d)\n  detector %s\n", omp.scene->name(),
              omp.openmp ? 1 : 0, omp.detector->name());
  std::printf("without OpenMP: %s (LITHODEM_HAS_OPENMP=%d)\n  detector %s\n", serial.scene->name(),
              serial.openmp ? 1 : 0, serial.detector->name());
  int failures = 0;
  if (!omp.openmp || serial.openmp) {
    std::printf("FAIL: the two translation units are not compiled as intended\n");
    ++failures;
  }
  if (*omp.scene == *serial.scene) {
    std::printf("FAIL: both translation units name one scene type (ODR violation)\n");
    ++failures;
  }
  if (*omp.detector == *serial.detector) {
    std::printf("FAIL: both translation units name one cell-grid detector type\n");
    ++failures;
  }
  return failures == 0 ? 0 : 1;
}
