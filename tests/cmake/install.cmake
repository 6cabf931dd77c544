# Installs lithodem from the build tree into PREFIX (cmake -P), the setup of the find_package
# consumer tests. Variables: BUILD_DIR (lithodem's build tree), PREFIX (emptied first).
cmake_minimum_required(VERSION 3.21)
foreach(_v BUILD_DIR PREFIX)
  if(NOT DEFINED ${_v})
    message(FATAL_ERROR "install.cmake: -D${_v}=... is required")
  endif()
endforeach()

file(REMOVE_RECURSE "${PREFIX}")
execute_process(
  COMMAND "${CMAKE_COMMAND}" --install "${BUILD_DIR}" --prefix "${PREFIX}" --component lithodem
  RESULT_VARIABLE _rc OUTPUT_VARIABLE _out ERROR_VARIABLE _out)
if(NOT _rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed (exit ${_rc}):\n${_out}")
endif()

# The layout the package promises (README.md, "Using lithodem from CMake").
foreach(_f
    include/lithodem/lithodem.hpp
    include/lithodem/version.hpp
    include/lithodem/core/simulation.hpp
    include/lithodem_single/lithodem.hpp
    share/cmake/lithodem/lithodemConfig.cmake
    share/cmake/lithodem/lithodemConfigVersion.cmake
    share/cmake/lithodem/lithodemTargets.cmake
    share/pkgconfig/lithodem.pc
    share/lithodem/coefficients/lithodem_coefficients.txt
    share/lithodem/coefficients/lithodem_coefficients_10000_rhyolite.txt)
  if(NOT EXISTS "${PREFIX}/${_f}")
    message(FATAL_ERROR "cmake --install did not install ${_f}:\n${_out}")
  endif()
endforeach()
# Only headers, the package files and the coefficient sets: no build products, no test or
# example files.
file(GLOB_RECURSE _all RELATIVE "${PREFIX}" "${PREFIX}/*")
foreach(_f IN LISTS _all)
  if(NOT _f MATCHES "^(include/lithodem/.*\\.hpp|include/lithodem_single/lithodem\\.hpp|share/cmake/lithodem/lithodem[A-Za-z-]*\\.cmake|share/pkgconfig/lithodem\\.pc|share/lithodem/coefficients/lithodem_coefficients[A-Za-z0-9_]*\\.txt)$")
    message(FATAL_ERROR "cmake --install put an unexpected file into the package: ${_f}")
  endif()
endforeach()
list(LENGTH _all _n)
message(STATUS "installed ${_n} files into ${PREFIX}")
