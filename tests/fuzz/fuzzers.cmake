# LITHODEM_BUILD_FUZZERS: the reader harnesses as libFuzzer executables fuzz_<reader>, built
# with -fsanitize=fuzzer,address,undefined (Clang only; UBSan findings abort, so libFuzzer
# keeps the input). Run one with its seed corpus copied to a scratch folder, e.g.
#   fuzz_checkpoint -max_total_time=300 work/ tests/fuzz/corpus/checkpoint
# (docs/reliability.md).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "lithodem: LITHODEM_BUILD_FUZZERS needs Clang (libFuzzer, "
                      "-fsanitize=fuzzer), this build uses ${CMAKE_CXX_COMPILER_ID}: configure "
                      "with -DCMAKE_CXX_COMPILER=clang++, or run the harnesses with any compiler "
                      "through the mutation driver (ctest -L fuzz)")
endif()
include(${CMAKE_CURRENT_LIST_DIR}/readers.cmake)
find_package(nlohmann_json 3 REQUIRED)
set(_lithodem_fuzz_flags -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
                         -fno-omit-frame-pointer -g -O1)
foreach(_reader IN LISTS LITHODEM_FUZZ_READERS)
  set(_target fuzz_${_reader})
  add_executable(${_target} ${LITHODEM_FUZZ_DIR}/fuzz_${_reader}.cpp)
  target_link_libraries(${_target} PRIVATE lithodem::lithodem)
  target_compile_options(${_target} PRIVATE ${_lithodem_fuzz_flags} -Wall -Wextra)
  target_link_options(${_target} PRIVATE ${_lithodem_fuzz_flags})
  lithodem_fuzz_link(${_target} ${_reader})
endforeach()
