# Fuzz harnesses under the seeded mutation driver (tests/fuzz/mutation_driver.cpp): one
# fuzz_driver_<reader> per reader, each run for a few seconds from its seed corpus as the ctest
# test fuzz.<reader> (label fuzz). The libFuzzer build of the same harnesses is
# LITHODEM_BUILD_FUZZERS (fuzzers.cmake). fuzz_make_corpus regenerates the corpora.
include(${CMAKE_CURRENT_LIST_DIR}/readers.cmake)
find_package(nlohmann_json 3 QUIET)

add_library(lithodem_fuzz_driver OBJECT ${LITHODEM_FUZZ_DIR}/mutation_driver.cpp)
target_compile_options(lithodem_fuzz_driver PRIVATE -Wall -Wextra -Wpedantic)
set(_lithodem_fuzz_out ${CMAKE_CURRENT_BINARY_DIR}/fuzz_output)
file(MAKE_DIRECTORY ${_lithodem_fuzz_out})
foreach(_reader IN LISTS LITHODEM_FUZZ_READERS)
  if(_reader STREQUAL "coefficient_json" AND NOT nlohmann_json_FOUND)
    continue()
  endif()
  set(_target fuzz_driver_${_reader})
  add_executable(${_target} ${LITHODEM_FUZZ_DIR}/fuzz_${_reader}.cpp
                            $<TARGET_OBJECTS:lithodem_fuzz_driver>)
  target_link_libraries(${_target} PRIVATE lithodem_dev)
  lithodem_fuzz_link(${_target} ${_reader})
  add_test(NAME fuzz.${_reader}
           COMMAND ${_target} ${LITHODEM_FUZZ_DIR}/corpus/${_reader} --seconds 3 --seed 1
           WORKING_DIRECTORY ${_lithodem_fuzz_out})
  set_tests_properties(fuzz.${_reader} PROPERTIES LABELS fuzz TIMEOUT 120)
endforeach()

add_executable(fuzz_make_corpus ${LITHODEM_FUZZ_DIR}/make_corpus.cpp)
target_link_libraries(fuzz_make_corpus PRIVATE lithodem_dev)
