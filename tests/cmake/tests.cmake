# CMake consumer tests (included by tests/CMakeLists.txt; label cmake). Each builds a tiny
# project that uses lithodem the way a user would and runs a small simulation whose exit code
# checks a physical result (tests/cmake/programs/):
#   cmake.install                  cmake --install of this build tree into a prefix (fixture)
#   cmake.find_package             find_package(lithodem 0.1 REQUIRED) from the prefix, built
#                                  against the headers and the installed single header
#                                  and against lithodem::openmp (COMPONENTS openmp)
#   cmake.find_package_version     find_package(lithodem 1.0) must be refused (SameMajorVersion)
#   cmake.build_tree               find_package with lithodem_DIR = this build tree (no install)
#   cmake.add_subdirectory         add_subdirectory(<lithodem source>)
#   cmake.readme                   the first program of README.md, with the CMakeLists.txt
#                                  shown there, against the installed package
#   cmake.docs_examples            the example programs of docs/*.md ("<!-- file: x.cpp -->")
#   cmake.quiet_include            <lithodem/lithodem.hpp> and the single header compile with
#                                  -Wall -Wextra -Wpedantic -Werror and no compiler output
#   cmake.pkg_config               pkg-config --cflags lithodem from the prefix builds and runs
#                                  two_discs (registered when pkg-config is found)
if(NOT LITHODEM_INSTALL)
  message(STATUS "LITHODEM_INSTALL is OFF: the CMake consumer tests are not registered")
  return()
endif()

set(_ct_dir ${CMAKE_CURRENT_LIST_DIR})
set(_ct_bin ${CMAKE_CURRENT_BINARY_DIR}/cmake_consumers)
set(_ct_prefix ${_ct_bin}/prefix)
# Debug with -O1 instead of -O0 -g: the same compile time (mostly parsing), programs that run
# tens of times faster, and Eigen's assertions still on (no NDEBUG).
set(_ct_run ${CMAKE_COMMAND} "-DGENERATOR=${CMAKE_GENERATOR}" "-DMAKE_PROGRAM=${CMAKE_MAKE_PROGRAM}"
            "-DCXX=${CMAKE_CXX_COMPILER}" -DBUILD_TYPE=Debug -DFLAGS=-O1)

add_test(NAME cmake.install
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DPREFIX=${_ct_prefix}
          -P ${_ct_dir}/install.cmake)
set_tests_properties(cmake.install PROPERTIES FIXTURES_SETUP lithodem_installed)

add_test(NAME cmake.find_package
  COMMAND ${_ct_run} -DSOURCE=${_ct_dir}/find_package -DBINARY=${_ct_bin}/find_package
          "-DARGS=-DCMAKE_PREFIX_PATH=${_ct_prefix}|-DEXPECT_DIR=${_ct_prefix}/share/cmake/lithodem|-DWITH_SINGLE_HEADER=ON|-DWITH_OPENMP=ON"
          "-DRUN=two_discs|two_discs_single|openmp_on|openmp_off"
          -P ${_ct_dir}/run_consumer.cmake)

add_test(NAME cmake.find_package_version
  COMMAND ${_ct_run} -DSOURCE=${_ct_dir}/find_package -DBINARY=${_ct_bin}/find_package_version
          "-DARGS=-DCMAKE_PREFIX_PATH=${_ct_prefix}|-DLITHODEM_REQUEST=1.0"
          "-DEXPECT_CONFIGURE_FAILURE=version: 0\\.1\\.0"
          -P ${_ct_dir}/run_consumer.cmake)
set_tests_properties(cmake.find_package cmake.find_package_version
                     PROPERTIES FIXTURES_REQUIRED lithodem_installed)

add_test(NAME cmake.build_tree
  COMMAND ${_ct_run} -DSOURCE=${_ct_dir}/find_package -DBINARY=${_ct_bin}/build_tree
          "-DARGS=-Dlithodem_DIR=${PROJECT_BINARY_DIR}|-DEXPECT_DIR=${PROJECT_BINARY_DIR}|-DWITH_OPENMP=ON"
          "-DRUN=two_discs|openmp_on|openmp_off"
          -P ${_ct_dir}/run_consumer.cmake)

add_test(NAME cmake.add_subdirectory
  COMMAND ${_ct_run} -DSOURCE=${_ct_dir}/add_subdirectory -DBINARY=${_ct_bin}/add_subdirectory
          -DARGS=-DLITHODEM_SOURCE_DIR=${PROJECT_SOURCE_DIR} "-DRUN=resting_disc|openmp_on"
          -P ${_ct_dir}/run_consumer.cmake)

add_test(NAME cmake.readme
  COMMAND ${_ct_run} -DEXTRACT=${PROJECT_SOURCE_DIR}/README.md -DEXTRACT_TO=${_ct_bin}/readme_src
          -DSOURCE=${_ct_bin}/readme_src -DBINARY=${_ct_bin}/readme
          -DARGS=-DCMAKE_PREFIX_PATH=${_ct_prefix} -DRUN=settling_box
          -P ${_ct_dir}/run_consumer.cmake)

# The documentation examples (docs/architecture.md, docs/getting-started.md: first_scene and
# change_scene, the law swap under if constexpr (has_bonds) and set_radius). RUN lists them
# so that a snippet lost from a page fails the test instead of silently vanishing.
add_test(NAME cmake.docs_examples
  COMMAND ${_ct_run}
          "-DEXTRACT=${PROJECT_SOURCE_DIR}/docs/architecture.md|${PROJECT_SOURCE_DIR}/docs/getting-started.md"
          -DEXTRACT_TO=${_ct_bin}/docs_src -DSOURCE=${_ct_dir}/docs -DBINARY=${_ct_bin}/docs
          "-DARGS=-DCMAKE_PREFIX_PATH=${_ct_prefix}|-DSNIPPET_DIR=${_ct_bin}/docs_src"
          "-DRUN=custom_law|sweep_detector|position_verlet|first_scene|change_scene"
          -P ${_ct_dir}/run_consumer.cmake)
set_tests_properties(cmake.readme cmake.docs_examples PROPERTIES FIXTURES_REQUIRED lithodem_installed)

get_target_property(_ct_eigen Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
add_test(NAME cmake.quiet_include
  COMMAND ${CMAKE_COMMAND} -DMODE=quiet -DCXX=${CMAKE_CXX_COMPILER} -DPREFIX=${_ct_prefix}
          -DWORK=${_ct_bin}/quiet_include "-DEIGEN=${_ct_eigen}"
          -P ${_ct_dir}/plain_compile.cmake)
set_tests_properties(cmake.quiet_include PROPERTIES FIXTURES_REQUIRED lithodem_installed)
find_program(LITHODEM_PKG_CONFIG pkg-config)
if(LITHODEM_PKG_CONFIG)
  add_test(NAME cmake.pkg_config
    COMMAND ${CMAKE_COMMAND} -DMODE=pkg_config -DCXX=${CMAKE_CXX_COMPILER} -DPREFIX=${_ct_prefix}
            -DWORK=${_ct_bin}/pkg_config -DPKG_CONFIG=${LITHODEM_PKG_CONFIG}
            -DVERSION=${PROJECT_VERSION} -P ${_ct_dir}/plain_compile.cmake)
  set_tests_properties(cmake.pkg_config PROPERTIES FIXTURES_REQUIRED lithodem_installed)
else()
  message(STATUS "pkg-config not found: the test cmake.pkg_config is not registered")
endif()

get_property(_ct_tests DIRECTORY PROPERTY TESTS)
list(FILTER _ct_tests INCLUDE REGEX "^cmake\\.")
set_tests_properties(${_ct_tests} PROPERTIES LABELS cmake TIMEOUT 400)
