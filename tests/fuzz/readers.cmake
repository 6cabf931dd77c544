# The readers with a fuzz harness tests/fuzz/fuzz_<reader>.cpp and a seed corpus
# tests/fuzz/corpus/<reader>/, shared by tests.cmake (mutation driver, any compiler) and
# fuzzers.cmake (libFuzzer, Clang).
set(LITHODEM_FUZZ_READERS
  checkpoint state_archive packing_file csv pvd bond_events coefficient_file coefficient_json)
set(LITHODEM_FUZZ_DIR ${CMAKE_CURRENT_LIST_DIR})

# Links what harness <reader> needs besides lithodem (the JSON one: nlohmann_json and the
# examples' header that holds the JSON coefficient reader).
function(lithodem_fuzz_link target reader)
  if(reader STREQUAL "coefficient_json")
    target_link_libraries(${target} PRIVATE nlohmann_json::nlohmann_json)
    target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/examples/common)
  endif()
endfunction()
