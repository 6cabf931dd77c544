# Compiles against an installed lithodem without CMake's help, the way a user's own build
# does (cmake -P). Variables:
#   CXX      the compiler;  PREFIX  the installed package (cmake.install);  WORK  scratch dir
#   MODE     quiet:      <lithodem/lithodem.hpp> and <lithodem_single/lithodem.hpp> compile with
#                        -Wall -Wextra -Wpedantic -Werror and plain -I (not SYSTEM) and the
#                        compiler prints nothing at all (no warning, no note, no #pragma message)
#            pkg_config: `pkg-config --cflags lithodem` from PREFIX/share/pkgconfig names PREFIX's
#                        headers, --modversion the project version; tests/cmake/programs/
#                        two_discs.cpp built with those flags alone prints nothing and passes
#   EIGEN    Eigen's include directory (quiet);  PKG_CONFIG  the pkg-config program,
#            VERSION  the expected version (pkg_config)
cmake_minimum_required(VERSION 3.21)
foreach(_v CXX PREFIX WORK MODE)
  if(NOT DEFINED ${_v})
    message(FATAL_ERROR "plain_compile.cmake: -D${_v}=... is required")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
set(_strict -std=c++20 -Wall -Wextra -Wpedantic -Werror)

# Runs the compiler; fails unless it exits 0 with empty output.
function(compile_silently _what)
  execute_process(COMMAND "${CXX}" ${ARGN} RESULT_VARIABLE _rc OUTPUT_VARIABLE _out
                  ERROR_VARIABLE _out WORKING_DIRECTORY "${WORK}")
  if(NOT _rc EQUAL 0)
    message(FATAL_ERROR "${_what}: the compiler failed (exit ${_rc}):\n${_out}")
  endif()
  if(NOT _out STREQUAL "")
    message(FATAL_ERROR "${_what}: the compiler printed output, expected none:\n${_out}")
  endif()
  message(STATUS "${_what}: compiled, no compiler output")
endfunction()

if(MODE STREQUAL "quiet")
  if(NOT DEFINED EIGEN)
    message(FATAL_ERROR "plain_compile.cmake: -DEIGEN=... is required in mode quiet")
  endif()
  foreach(_h lithodem/lithodem.hpp lithodem_single/lithodem.hpp)
    string(MAKE_C_IDENTIFIER "${_h}" _name)
    file(WRITE "${WORK}/${_name}.cpp" "#include <${_h}>\nint main() { return 0; }\n")
    compile_silently("#include <${_h}>" ${_strict} -fsyntax-only "-I${PREFIX}/include"
                     "-I${EIGEN}" "${WORK}/${_name}.cpp")
  endforeach()
elseif(MODE STREQUAL "pkg_config")
  foreach(_v PKG_CONFIG VERSION)
    if(NOT DEFINED ${_v})
      message(FATAL_ERROR "plain_compile.cmake: -D${_v}=... is required in mode pkg_config")
    endif()
  endforeach()
  # Only the installed package: no lithodem.pc from elsewhere on the system.
  set(ENV{PKG_CONFIG_PATH} "${PREFIX}/share/pkgconfig")
  execute_process(COMMAND "${PKG_CONFIG}" --modversion lithodem RESULT_VARIABLE _rc
                  OUTPUT_VARIABLE _version ERROR_VARIABLE _err OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(NOT _rc EQUAL 0 OR NOT _version STREQUAL VERSION)
    message(FATAL_ERROR "pkg-config --modversion lithodem gave '${_version}' (exit ${_rc}), "
                        "expected ${VERSION}:\n${_err}")
  endif()
  execute_process(COMMAND "${PKG_CONFIG}" --cflags lithodem RESULT_VARIABLE _rc
                  OUTPUT_VARIABLE _cflags ERROR_VARIABLE _err OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(NOT _rc EQUAL 0)
    message(FATAL_ERROR "pkg-config --cflags lithodem failed (exit ${_rc}):\n${_err}")
  endif()
  message(STATUS "pkg-config --cflags lithodem: ${_cflags}")
  separate_arguments(_flags UNIX_COMMAND "${_cflags}")
  # The -I that holds lithodem's headers must be the prefix's include/ (pkg-config may print
  # it as <prefix>/share/pkgconfig/../../include).
  file(REAL_PATH "${PREFIX}/include" _want)
  set(_found "")
  foreach(_f IN LISTS _flags)
    if(_f MATCHES "^-I(.+)$")
      set(_dir "${CMAKE_MATCH_1}")
      if(EXISTS "${_dir}/lithodem/lithodem.hpp")
        file(REAL_PATH "${_dir}" _found)
      endif()
    endif()
  endforeach()
  if(NOT _found STREQUAL _want)
    message(FATAL_ERROR "pkg-config --cflags lithodem gives no -I${_want} (found '${_found}'): "
                        "${_cflags}")
  endif()
  compile_silently("two_discs with pkg-config's flags" ${_strict} -O1 ${_flags}
                   "${CMAKE_CURRENT_LIST_DIR}/programs/two_discs.cpp" -o "${WORK}/two_discs")
  execute_process(COMMAND "${WORK}/two_discs" RESULT_VARIABLE _rc OUTPUT_VARIABLE _out
                  ERROR_VARIABLE _out)
  message(STATUS "two_discs: ${_out}")
  if(NOT _rc EQUAL 0)
    message(FATAL_ERROR "two_discs built with pkg-config's flags failed (exit ${_rc}):\n${_out}")
  endif()
else()
  message(FATAL_ERROR "plain_compile.cmake: MODE '${MODE}' is neither quiet nor pkg_config")
endif()
