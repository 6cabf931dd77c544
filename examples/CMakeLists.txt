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
