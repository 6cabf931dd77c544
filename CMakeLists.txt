cmake_minimum_required(VERSION 3.21)
project(lithodem VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Header-only C++20 discrete element method for bonded rock")

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# Options default to on only when lithodem is the top-level project: a parent project that
# adds lithodem with add_subdirectory() gets the library target and nothing else.
if(PROJECT_IS_TOP_LEVEL)
  set(_lithodem_system_default OFF)
else()
  set(_lithodem_system_default ON)
endif()
option(LITHODEM_BUILD_TESTS "Build lithodem's tests" ${PROJECT_IS_TOP_LEVEL})
option(LITHODEM_BUILD_EXAMPLES "Build lithodem's example programs" ${PROJECT_IS_TOP_LEVEL})
option(LITHODEM_BUILD_BENCHMARKS "Build lithodem's benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(LITHODEM_INSTALL "Generate lithodem's install and export targets" ${PROJECT_IS_TOP_LEVEL})
option(LITHODEM_USE_SINGLE_INCLUDE
       "Put single_include/ (#include <lithodem.hpp>) instead of include/ on the include path" OFF)
option(LITHODEM_SYSTEM_INCLUDE
       "Mark lithodem's include directory SYSTEM (no warnings from lithodem in your build)"
       ${_lithodem_system_default})
option(LITHODEM_OPENMP "Compile lithodem's own programs with OpenMP (parallel force loop)" ON)
option(LITHODEM_BUILD_FUZZERS
       "Build the libFuzzer harnesses of lithodem's file readers (Clang only; tests/fuzz)" OFF)
option(LITHODEM_WERROR "Compile lithodem's own programs with -Werror (never passed to consumers)"
       OFF)
set(LITHODEM_SANITIZE "" CACHE STRING
    "Sanitizers for lithodem's own programs, e.g. address,undefined (empty: none)")

# include/lithodem/version.hpp is what the code and tools/amalgamate see; keep it in step.
file(STRINGS ${PROJECT_SOURCE_DIR}/include/lithodem/version.hpp _lithodem_version_lines
     REGEX "^#define LITHODEM_VERSION_(MAJOR|MINOR|PATCH) ")
set(_lithodem_header_version "")
foreach(_part MAJOR MINOR PATCH)
  set(_value "")
  foreach(_line IN LISTS _lithodem_version_lines)
    if(_line MATCHES "^#define LITHODEM_VERSION_${_part} +([0-9]+)")
      set(_value ${CMAKE_MATCH_1})
    endif()
  endforeach()
  list(APPEND _lithodem_header_version "${_value}")
endforeach()
list(JOIN _lithodem_header_version "." _lithodem_header_version)
if(NOT _lithodem_header_version STREQUAL PROJECT_VERSION)
  message(FATAL_ERROR "lithodem: include/lithodem/version.hpp says ${_lithodem_header_version} "
                      "but project(VERSION) says ${PROJECT_VERSION}; make them agree")
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)

if(LITHODEM_USE_SINGLE_INCLUDE)
  set(_lithodem_include_dir "${PROJECT_SOURCE_DIR}/single_include")
  if(NOT EXISTS "${_lithodem_include_dir}/lithodem.hpp")
    message(FATAL_ERROR "LITHODEM_USE_SINGLE_INCLUDE=ON but ${_lithodem_include_dir}/lithodem.hpp "
                        "does not exist: generate it with tools/amalgamate")
  endif()
else()
  set(_lithodem_include_dir "${PROJECT_SOURCE_DIR}/include")
endif()
if(LITHODEM_SYSTEM_INCLUDE)
  set(_lithodem_system SYSTEM)
else()
  set(_lithodem_system "")
endif()

# The library: one header-only target, lithodem::lithodem, with its two dependencies.
add_library(lithodem INTERFACE)
add_library(lithodem::lithodem ALIAS lithodem)
target_compile_features(lithodem INTERFACE cxx_std_20)
target_include_directories(lithodem ${_lithodem_system} INTERFACE
  $<BUILD_INTERFACE:${_lithodem_include_dir}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(lithodem INTERFACE Eigen3::Eigen Boost::headers)

# Opt-in OpenMP: lithodem::openmp is lithodem::lithodem plus OpenMP::OpenMP_CXX, so a program
# that links it gets the parallel force loop (simulation::set_threads). lithodem::lithodem itself
# never carries OpenMP. An installed package defines the same target on request:
# find_package(lithodem 0.1 REQUIRED COMPONENTS openmp) (cmake/lithodemConfig.cmake.in).
find_package(OpenMP QUIET COMPONENTS CXX)
if(OpenMP_CXX_FOUND)
  add_library(lithodem_openmp INTERFACE)
  add_library(lithodem::openmp ALIAS lithodem_openmp)
  target_link_libraries(lithodem_openmp INTERFACE lithodem OpenMP::OpenMP_CXX)
endif()

# Private helpers for lithodem's own programs: warnings and (optionally) OpenMP. Never linked
# by lithodem::lithodem, so consumers get neither.
if(LITHODEM_BUILD_TESTS OR LITHODEM_BUILD_EXAMPLES OR LITHODEM_BUILD_BENCHMARKS)
  add_library(lithodem_dev INTERFACE)
  target_compile_options(lithodem_dev INTERFACE -Wall -Wextra -Wpedantic)
  target_link_libraries(lithodem_dev INTERFACE lithodem::lithodem)
  if(LITHODEM_WERROR)
    target_compile_options(lithodem_dev INTERFACE -Werror)
  endif()
  if(LITHODEM_SANITIZE)
    # No recovery: the first finding aborts the program, so a test with undefined behaviour
    # fails instead of printing a report and passing.
    set(_lithodem_sanitize_flags -fsanitize=${LITHODEM_SANITIZE} -fno-sanitize-recover=all
                                 -fno-omit-frame-pointer)
    target_compile_options(lithodem_dev INTERFACE ${_lithodem_sanitize_flags})
    target_link_options(lithodem_dev INTERFACE ${_lithodem_sanitize_flags})
  endif()
  if(LITHODEM_OPENMP)
    if(OpenMP_CXX_FOUND)
      target_link_libraries(lithodem_dev INTERFACE OpenMP::OpenMP_CXX)
    endif()
  endif()
  if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  endif()
endif()

# `cmake --build <dir> --target lithodem_amalgamate` regenerates single_include/lithodem.hpp.
if(PROJECT_IS_TOP_LEVEL)
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_Interpreter_FOUND)
    add_custom_target(lithodem_amalgamate
      COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/amalgamate
              --output ${PROJECT_SOURCE_DIR}/single_include/lithodem.hpp
      COMMENT "Generating single_include/lithodem.hpp"
      VERBATIM)
  endif()
endif()

# Install layout (header-only, so the package files go to share/):
#   include/lithodem/...                 the headers
#   include/lithodem_single/lithodem.hpp the single header
#   share/cmake/lithodem/                lithodemConfig.cmake, ...Version.cmake, ...Targets.cmake
#   share/pkgconfig/lithodem.pc          pkg-config file (relocatable: paths from ${pcfiledir})
#   share/lithodem/coefficients/         the calibrated macro-micro coefficient sets
# Everything is in the component "lithodem" (cmake --install <dir> --component lithodem).
if(LITHODEM_INSTALL)
  set(_lithodem_cmake_dir ${CMAKE_INSTALL_DATADIR}/cmake/lithodem)
  install(TARGETS lithodem EXPORT lithodemTargets COMPONENT lithodem)
  install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT lithodem
          FILES_MATCHING PATTERN "*.hpp")
  install(FILES single_include/lithodem.hpp
          DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/lithodem_single COMPONENT lithodem)
  install(EXPORT lithodemTargets NAMESPACE lithodem:: DESTINATION ${_lithodem_cmake_dir}
          COMPONENT lithodem)
  configure_package_config_file(cmake/lithodemConfig.cmake.in
    ${PROJECT_BINARY_DIR}/lithodemConfig.cmake INSTALL_DESTINATION ${_lithodem_cmake_dir})
  # ARCH_INDEPENDENT: a header-only package fits 32- and 64-bit consumers alike.
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/lithodemConfigVersion.cmake
    COMPATIBILITY SameMajorVersion ARCH_INDEPENDENT)
  install(FILES ${PROJECT_BINARY_DIR}/lithodemConfig.cmake
                ${PROJECT_BINARY_DIR}/lithodemConfigVersion.cmake
          DESTINATION ${_lithodem_cmake_dir} COMPONENT lithodem)
  # The macro-micro coefficient sets lithodem calibrated (examples/calibrate): the lab programs
  # look for them in <prefix>/share/lithodem/coefficients beside <prefix>/bin.
  file(GLOB _lithodem_coefficient_sets ${PROJECT_SOURCE_DIR}/examples/calibrate/lithodem_coefficients*.txt)
  install(FILES ${_lithodem_coefficient_sets}
          DESTINATION ${CMAKE_INSTALL_DATADIR}/lithodem/coefficients COMPONENT lithodem)
  # pkg-config: the .pc file finds its prefix from its own location, so the package can be
  # installed with --prefix or moved; share/, not lib/, since nothing in it depends on the
  # architecture.
  configure_file(cmake/lithodem.pc.in ${PROJECT_BINARY_DIR}/lithodem.pc @ONLY)
  install(FILES ${PROJECT_BINARY_DIR}/lithodem.pc DESTINATION ${CMAKE_INSTALL_DATADIR}/pkgconfig
          COMPONENT lithodem)
  # Build-tree export: find_package(lithodem) with lithodem_DIR=<build dir> works uninstalled.
  export(EXPORT lithodemTargets NAMESPACE lithodem:: FILE ${PROJECT_BINARY_DIR}/lithodemTargets.cmake)
endif()

if(LITHODEM_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(LITHODEM_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(LITHODEM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(LITHODEM_BUILD_FUZZERS)
  include(tests/fuzz/fuzzers.cmake)
endif()
