# lithodem test suite. Every tests/<label>/test_*.cpp becomes one executable whose doctest
# cases are registered as ctest tests labelled <label> (unit, physics, ...). Add a test by
# dropping a file; no list to edit.
find_package(doctest REQUIRED)
include(doctest)

add_library(lithodem_test_main OBJECT main.cpp)
target_link_libraries(lithodem_test_main PUBLIC doctest::doctest lithodem_dev)

# One precompiled header for every test: parsing Eigen, Boost.Geometry, Boost.Odeint and
# doctest once instead of once per test file roughly halves the build of the suite.
# Targets that reuse it must share its compile options, definitions and include directories.
option(LITHODEM_TEST_PCH "Build the tests with a shared precompiled header" ON)
set(_lithodem_test_defs
  LITHODEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}" LITHODEM_TEST_OUTPUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/output")
if(LITHODEM_TEST_PCH)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/pch_anchor.cpp "// anchor of the tests' precompiled header\n")
  add_library(lithodem_test_pch OBJECT ${CMAKE_CURRENT_BINARY_DIR}/pch_anchor.cpp)
  target_link_libraries(lithodem_test_pch PRIVATE doctest::doctest lithodem_dev)
  target_include_directories(lithodem_test_pch PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
  target_compile_definitions(lithodem_test_pch PRIVATE ${_lithodem_test_defs})
  target_precompile_headers(lithodem_test_pch PRIVATE <lithodem/lithodem.hpp> <doctest/doctest.h>)
endif()

# `cmake --build <dir> --target lithodem_tests` builds every test executable and
# lithodem_tests_<label> those of one label, in parallel (several --target names are built one
# after the other). LITHODEM_TEST_LABELS keeps only some labels (CI's sanitizer build).
set(LITHODEM_TEST_LABELS "" CACHE STRING
    "Build only the tests of these labels (tests/<label>/), e.g. unit;weathering (empty: all)")
add_custom_target(lithodem_tests)
file(GLOB _lithodem_suites CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/test_*.cpp)
foreach(_src IN LISTS _lithodem_suites)
  get_filename_component(_name ${_src} NAME_WE)
  get_filename_component(_dir ${_src} DIRECTORY)
  get_filename_component(_label ${_dir} NAME)
  if(LITHODEM_TEST_LABELS AND NOT _label IN_LIST LITHODEM_TEST_LABELS)
    continue()
  endif()
  add_executable(${_name} ${_src} $<TARGET_OBJECTS:lithodem_test_main>)
  if(NOT TARGET lithodem_tests_${_label})
    add_custom_target(lithodem_tests_${_label})
  endif()
  add_dependencies(lithodem_tests_${_label} ${_name})
  add_dependencies(lithodem_tests ${_name})
  target_link_libraries(${_name} PRIVATE doctest::doctest lithodem_dev)
  target_include_directories(${_name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
  target_compile_definitions(${_name} PRIVATE ${_lithodem_test_defs})
  if(LITHODEM_TEST_PCH)
    target_precompile_headers(${_name} REUSE_FROM lithodem_test_pch)
  endif()
  doctest_discover_tests(${_name} PROPERTIES LABELS ${_label} TIMEOUT 600)
endforeach()
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/output)

# Further groups (compile-fail, CMake consumers, single header) add their own CMake files.
file(GLOB _lithodem_test_groups CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/tests.cmake)
foreach(_group IN LISTS _lithodem_test_groups)
  include(${_group})
endforeach()
