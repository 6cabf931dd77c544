# Consumer of an installed (or build-tree) lithodem: find_package + lithodem::lithodem only.
# -DLITHODEM_REQUEST=<version> is the version asked for; -DEXPECT_DIR=<dir> the directory the
# package config must come from; -DWITH_SINGLE_HEADER=ON also builds against the installed
# single header <lithodem_single/lithodem.hpp>; -DWITH_OPENMP=ON asks for the component openmp
# and checks that lithodem::openmp compiles lithodem's parallel loop in and lithodem::lithodem
# does not.
cmake_minimum_required(VERSION 3.21)
project(lithodem_find_package_consumer LANGUAGES CXX)

set(LITHODEM_REQUEST 0.1 CACHE STRING "lithodem version to request")
option(WITH_SINGLE_HEADER "Also build against the installed single header" OFF)
option(WITH_OPENMP "Also ask for the component openmp and build against lithodem::openmp" OFF)

if(WITH_OPENMP)
  find_package(lithodem ${LITHODEM_REQUEST} REQUIRED COMPONENTS openmp)
  if(NOT TARGET lithodem::openmp)
    message(FATAL_ERROR "find_package(lithodem COMPONENTS openmp) did not provide lithodem::openmp")
  endif()
else()
  find_package(lithodem ${LITHODEM_REQUEST} REQUIRED)
  if(TARGET lithodem::openmp OR TARGET OpenMP::OpenMP_CXX)
    message(FATAL_ERROR "find_package(lithodem) without the component openmp brought in OpenMP")
  endif()
endif()

# The package config found the dependencies for us.
foreach(_t lithodem::lithodem Eigen3::Eigen Boost::headers)
  if(NOT TARGET ${_t})
    message(FATAL_ERROR "find_package(lithodem) did not provide ${_t}")
  endif()
endforeach()
if(DEFINED EXPECT_DIR)
  get_filename_component(_found "${lithodem_DIR}" REALPATH)
  get_filename_component(_expect "${EXPECT_DIR}" REALPATH)
  if(NOT _found STREQUAL _expect)
    message(FATAL_ERROR "lithodem was found in ${_found}, expected ${_expect}")
  endif()
endif()
message(STATUS "lithodem ${lithodem_VERSION} from ${lithodem_DIR}")

set(_programs ${CMAKE_CURRENT_SOURCE_DIR}/../programs)
# Strict warnings: lithodem's headers come in as system headers and must not trip them.
set(_strict -Wall -Wextra -Wpedantic -Wshadow -Werror)

add_executable(two_discs ${_programs}/two_discs.cpp)
target_link_libraries(two_discs PRIVATE lithodem::lithodem)
target_compile_options(two_discs PRIVATE ${_strict})

if(WITH_SINGLE_HEADER)
  add_executable(two_discs_single ${_programs}/two_discs.cpp)
  target_link_libraries(two_discs_single PRIVATE lithodem::lithodem)
  target_compile_definitions(two_discs_single PRIVATE LITHODEM_CONSUMER_SINGLE_HEADER=1)
  target_compile_options(two_discs_single PRIVATE ${_strict})
endif()

if(WITH_OPENMP)
  add_executable(openmp_on ${_programs}/openmp_check.cpp)
  target_link_libraries(openmp_on PRIVATE lithodem::openmp)
  target_compile_definitions(openmp_on PRIVATE EXPECT_OPENMP=1)
  add_executable(openmp_off ${_programs}/openmp_check.cpp)
  target_link_libraries(openmp_off PRIVATE lithodem::lithodem)
  target_compile_definitions(openmp_off PRIVATE EXPECT_OPENMP=0)
  target_compile_options(openmp_on PRIVATE ${_strict})
  target_compile_options(openmp_off PRIVATE ${_strict})
endif()
