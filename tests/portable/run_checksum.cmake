# Compiles sample_checksum.cpp with clang++ (VARIANT clang) or clang++ -stdlib=libc++
# (VARIANT libcxx) and runs it; prints a 'lithodem-skip:' line (the test's
# SKIP_REGULAR_EXPRESSION) and stops when the compiler or libc++ is missing.
# Arguments: CXX, VARIANT, INCLUDES ('|'-separated), SOURCE, BINARY.
if(NOT CXX OR NOT EXISTS "${CXX}")
  message("lithodem-skip: clang++ not found (set LITHODEM_CLANGXX)")
  return()
endif()
set(_flags -std=c++20 -O2 -Wall -Wextra -Wpedantic -Werror)
if(VARIANT STREQUAL "libcxx")
  list(APPEND _flags -stdlib=libc++)
endif()
string(REPLACE "|" ";" _dirs "${INCLUDES}")
list(REMOVE_DUPLICATES _dirs)
set(_incs "")
foreach(_d IN LISTS _dirs)
  # The compiler's own directories stay implicit: -isystem /usr/include would break the
  # #include_next of its C++ headers.
  if(_d AND NOT _d STREQUAL "/usr/include" AND NOT _d STREQUAL "/usr/local/include")
    list(APPEND _incs -I${_d})
  endif()
endforeach()
file(MAKE_DIRECTORY "${BINARY}")

if(VARIANT STREQUAL "libcxx")
  # libc++ present? A program that names a libc++-only macro.
  set(_probe "${BINARY}/libcxx_probe.cpp")
  file(WRITE "${_probe}" "#include <vector>\n#ifndef _LIBCPP_VERSION\n#error not libc++\n#endif\n"
                         "int main() { return std::vector<int>(1).size() == 1 ? 0 : 1; }\n")
  execute_process(COMMAND "${CXX}" ${_flags} "${_probe}" -o "${BINARY}/libcxx_probe"
                  RESULT_VARIABLE _rc OUTPUT_QUIET ERROR_VARIABLE _err)
  if(NOT _rc EQUAL 0)
    message("lithodem-skip: ${CXX} -stdlib=libc++ cannot build a program (install libc++-dev, "
            "libc++abi-dev):\n${_err}")
    return()
  endif()
endif()

set(_exe "${BINARY}/sample_checksum_${VARIANT}")
execute_process(COMMAND "${CXX}" ${_flags} ${_incs} "${SOURCE}" -o "${_exe}"
                RESULT_VARIABLE _rc COMMAND_ECHO STDOUT)
if(NOT _rc EQUAL 0)
  string(JOIN " " _shown ${_flags})
  message(FATAL_ERROR "${CXX} ${_shown} failed to compile ${SOURCE}")
endif()
execute_process(COMMAND "${_exe}" RESULT_VARIABLE _rc)
if(NOT _rc EQUAL 0)
  message(FATAL_ERROR "sample_checksum (${VARIANT}) exited with ${_rc}")
endif()
