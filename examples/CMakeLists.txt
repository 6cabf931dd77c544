# lithodem example programs. Every examples/<name>/CMakeLists.txt is added; it calls
# lithodem_add_example(<name> <sources...>), which builds the program against include/ and,
# when the tests are built, a twin <name>_single against the generated single header.
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_library(lithodem_single INTERFACE)
target_compile_features(lithodem_single INTERFACE cxx_std_20)
target_include_directories(lithodem_single INTERFACE ${PROJECT_SOURCE_DIR}/single_include)
target_link_libraries(lithodem_single INTERFACE Eigen3::Eigen Boost::headers)

# `cmake --build <dir> --target lithodem_examples` builds the programs without their twins.
add_custom_target(lithodem_examples)

# The commit every program names in --version and in the configuration it writes (read when
# CMake configures; "unknown" outside a git checkout).
find_package(Git QUIET)
set(LITHODEM_GIT_COMMIT "unknown")
if(GIT_FOUND AND EXISTS ${PROJECT_SOURCE_DIR}/.git)
  execute_process(COMMAND ${GIT_EXECUTABLE} -C ${PROJECT_SOURCE_DIR} describe --always --dirty
                  --abbrev=12 OUTPUT_VARIABLE _commit OUTPUT_STRIP_TRAILING_WHITESPACE
                  RESULT_VARIABLE _rc ERROR_QUIET)
  if(_rc EQUAL 0 AND _commit)
    set(LITHODEM_GIT_COMMIT "${_commit}")
  endif()
endif()
# The benches (bench/, added after examples/) name it too.
set(LITHODEM_GIT_COMMIT "${LITHODEM_GIT_COMMIT}" PARENT_SCOPE)

# The coefficient sets lithodem ships (examples/calibrate/lithodem_coefficients*.txt): the lab
# programs find them here in the source tree, or installed in share/lithodem/coefficients
# (examples/common/lab_example.hpp, coefficient_dirs()).
set(_lithodem_coefficient_dir "${PROJECT_SOURCE_DIR}/examples/calibrate")

# MPI for the sweep programs (weathering_series, calibrate; docs/sweeps.md): AUTO builds them
# with MPI when find_package(MPI) finds it, ON requires it, OFF builds them without. The library
# stays header-only and MPI-free; without MPI the programs run as one process.
set(LITHODEM_WITH_MPI AUTO CACHE STRING "Build the sweep programs with MPI: AUTO (if found), ON, OFF")
set_property(CACHE LITHODEM_WITH_MPI PROPERTY STRINGS AUTO ON OFF)
set(LITHODEM_MPI_ENABLED OFF)
if(NOT LITHODEM_WITH_MPI STREQUAL "OFF")
  # The programs use the C API only (mpi.h): no C++ bindings, and no C language for the project.
  set(MPI_CXX_SKIP_MPICXX ON CACHE BOOL "lithodem: the C API only")
  if(LITHODEM_WITH_MPI STREQUAL "ON")
    find_package(MPI REQUIRED COMPONENTS CXX)
  else()
    find_package(MPI QUIET COMPONENTS CXX)
  endif()
  if(MPI_CXX_FOUND)
    set(LITHODEM_MPI_ENABLED ON)
    message(STATUS "lithodem: sweep programs with MPI (MPI ${MPI_CXX_VERSION}, the C API)")
  else()
    message(STATUS "lithodem: MPI not found; the sweep programs run as one process")
  endif()
else()
  message(STATUS "lithodem: LITHODEM_WITH_MPI=OFF; the sweep programs run as one process")
endif()
# The tests (added after examples/) need to know.
set(LITHODEM_MPI_ENABLED ${LITHODEM_MPI_ENABLED} PARENT_SCOPE)

# Builds the example \p name (and its single-header twin) with MPI when it is enabled.
function(lithodem_example_mpi name)
  if(NOT LITHODEM_MPI_ENABLED)
    return()
  endif()
  foreach(_t IN ITEMS ${name} ${name}_single)
    if(TARGET ${_t})
      target_link_libraries(${_t} PRIVATE MPI::MPI_CXX)
      target_compile_definitions(${_t} PRIVATE LITHODEM_WITH_MPI=1)
    endif()
  endforeach()
endfunction()

function(lithodem_add_example name)
  add_executable(${name} ${ARGN})
  add_dependencies(lithodem_examples ${name})
  target_compile_definitions(${name} PRIVATE LITHODEM_GIT_COMMIT="${LITHODEM_GIT_COMMIT}"
                             LITHODEM_COEFFICIENT_SOURCE_DIR="${_lithodem_coefficient_dir}")
  target_link_libraries(${name} PRIVATE lithodem_dev CLI11::CLI11 nlohmann_json::nlohmann_json)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/examples/common)
  if(LITHODEM_BUILD_TESTS)
    add_executable(${name}_single ${ARGN})
    target_link_libraries(${name}_single PRIVATE lithodem_single CLI11::CLI11 nlohmann_json::nlohmann_json)
    target_include_directories(${name}_single PRIVATE ${PROJECT_SOURCE_DIR}/examples/common)
    target_compile_definitions(${name}_single PRIVATE LITHODEM_SINGLE_HEADER=1
                               LITHODEM_GIT_COMMIT="${LITHODEM_GIT_COMMIT}"
                               LITHODEM_COEFFICIENT_SOURCE_DIR="${_lithodem_coefficient_dir}")
    target_compile_options(${name}_single PRIVATE -Wall -Wextra)
  endif()
endfunction()

file(GLOB _lithodem_example_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(_dir IN LISTS _lithodem_example_dirs)
  if(IS_DIRECTORY ${_dir} AND EXISTS ${_dir}/CMakeLists.txt)
    add_subdirectory(${_dir})
  endif()
endforeach()
