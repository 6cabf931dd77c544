// The scene type both translation units of abi_namespace name, and what each reports.
#ifndef LITHODEM_TESTS_LAYOUT_ABI_SCENE_HPP
#define LITHODEM_TESTS_LAYOUT_ABI_SCENE_HPP

#include <typeinfo>

struct abi_report {
  const std::type_info* scene;     // the scene type of the translation unit
  const std::type_info* detector;  // its cell-grid detector
  bool openmp;                     // LITHODEM_HAS_OPENMP there
};

abi_report report_openmp();  // abi_openmp.cpp: compiled with OpenMP
abi_report report_serial();  // abi_serial.cpp: the same flags, LITHODEM_HAS_OPENMP=0

#define LITHODEM_ABI_SCENE \
  lithodem::simulation<lithodem::dim2, lithodem::detect::cell_grid, lithodem::contact::linear>

#endif
