# Fails when a file of the repository (outside single_include/, which is generated) cites the
# background notes that live outside it: their file names or their folder. The reasoning those
# notes held is in docs/reconstructions.md, in the project's own words; the project cites that.
#
#   cmake -DSOURCE_DIR=<repo> -P no_external_notes.cmake
#       checks the tracked files (git ls-files; every file under SOURCE_DIR without git)
#   cmake -DSOURCE_DIR=<repo> -DSELF_TEST=ON -DWORK_DIR=<dir> -P no_external_notes.cmake
#       plants a citing file, a clean one and a citing one under single_include/ in WORK_DIR
#       and requires that exactly the first is reported (the check can fail)
#
# The patterns are assembled from pieces so that this file does not cite what it forbids.
cmake_minimum_required(VERSION 3.20)

if(NOT SOURCE_DIR)
  message(FATAL_ERROR "no_external_notes: SOURCE_DIR is not set")
endif()

set(_dash "-")
set(_folder "shared/refer")
string(APPEND _folder "ence")
set(_patterns
  "bond${_dash}models"
  "architecture${_dash}anchors"
  "weathering${_dash}notes"
  "${_folder}")

# Files that cannot hold a citation as text.
set(_binary_re "\\.(png|jpg|jpeg|gif|pdf|ckpt|bin|gz)$")

# Reports every line of the files under ROOT (relative names in FILES) that holds a pattern.
# Sets OUT_VAR to the hits, one "file:line: text" per line of one string (not a CMake list:
# the text may hold ';' or '[' that list handling would mangle).
function(_scan root files out_var)
  set(_hits "")
  foreach(_f IN LISTS files)
    if(_f MATCHES "^single_include/" OR _f MATCHES "${_binary_re}")
      continue()
    endif()
    if(NOT EXISTS "${root}/${_f}" OR IS_DIRECTORY "${root}/${_f}")
      continue()
    endif()
    file(READ "${root}/${_f}" _text)
    foreach(_p IN LISTS _patterns)
      set(_rest "${_text}")
      set(_base 0)  # lines before _rest
      while(TRUE)
        string(FIND "${_rest}" "${_p}" _at)
        if(_at EQUAL -1)
          break()
        endif()
        # Line number: newlines before the hit.
        string(SUBSTRING "${_rest}" 0 ${_at} _before)
        string(REGEX MATCHALL "\n" _nls "${_before}")
        list(LENGTH _nls _nl)
        math(EXPR _line "${_base} + ${_nl} + 1")
        # The line itself, from the last newline before the hit to the next one.
        string(FIND "${_before}" "\n" _bol REVERSE)
        math(EXPR _bol "${_bol} + 1")
        string(SUBSTRING "${_rest}" ${_bol} -1 _tail)
        string(FIND "${_tail}" "\n" _eol)
        if(_eol EQUAL -1)
          set(_shown "${_tail}")
          set(_rest "")
        else()
          string(SUBSTRING "${_tail}" 0 ${_eol} _shown)
          math(EXPR _next "${_eol} + 1")
          string(SUBSTRING "${_tail}" ${_next} -1 _rest)
        endif()
        set(_base ${_line})
        string(STRIP "${_shown}" _shown)
        set(_hit "${_f}:${_line}: ${_shown}\n")
        string(FIND "${_hits}" "${_hit}" _seen)  # a line with two patterns is one hit
        if(_seen EQUAL -1)
          string(APPEND _hits "${_hit}")
        endif()
      endwhile()
    endforeach()
  endforeach()
  set(${out_var} "${_hits}" PARENT_SCOPE)
endfunction()

# The files to check: the tracked ones where git knows the tree, else all but build outputs.
function(_list_files root out_var)
  find_package(Git QUIET)
  if(GIT_FOUND AND EXISTS "${root}/.git")
    execute_process(COMMAND "${GIT_EXECUTABLE}" -c core.quotePath=false ls-files
                    WORKING_DIRECTORY "${root}" OUTPUT_VARIABLE _out RESULT_VARIABLE _rc
                    ERROR_QUIET)
    if(_rc EQUAL 0)
      string(REPLACE "\n" ";" _files "${_out}")
      list(FILTER _files EXCLUDE REGEX "^$")
      set(${out_var} "${_files}" PARENT_SCOPE)
      return()
    endif()
  endif()
  file(GLOB_RECURSE _files RELATIVE "${root}" "${root}/*")
  list(FILTER _files EXCLUDE REGEX "^(\\.git|build[^/]*)/")
  set(${out_var} "${_files}" PARENT_SCOPE)
endfunction()

if(SELF_TEST)
  if(NOT WORK_DIR)
    message(FATAL_ERROR "no_external_notes: SELF_TEST needs WORK_DIR")
  endif()
  set(_root "${WORK_DIR}/planted")
  file(REMOVE_RECURSE "${_root}")
  list(GET _patterns 0 _p0)
  file(WRITE "${_root}/docs/cites.md" "first line\nsee ${_p0}.md section 3\n")
  file(WRITE "${_root}/include/clean.hpp" "// see docs/reconstructions.md\n")
  file(WRITE "${_root}/single_include/generated.hpp" "// ${_folder}/${_p0}.md\n")
  file(GLOB_RECURSE _files RELATIVE "${_root}" "${_root}/*")
  _scan("${_root}" "${_files}" _hits)
  set(_expected "docs/cites.md:2: see ${_p0}.md section 3\n")
  if(NOT _hits STREQUAL _expected)
    message(FATAL_ERROR "no_external_notes self-test: expected exactly\n  ${_expected}\n"
                        "got\n  ${_hits}")
  endif()
  # Every pattern must be caught on its own.
  foreach(_p IN LISTS _patterns)
    file(WRITE "${_root}/docs/cites.md" "x ${_p} y\n")
    _scan("${_root}" "docs/cites.md" _hits)
    if(_hits STREQUAL "")
      message(FATAL_ERROR "no_external_notes self-test: '${_p}' was not detected")
    endif()
  endforeach()
  message(STATUS "no_external_notes self-test: planted citations detected")
  return()
endif()

_list_files("${SOURCE_DIR}" _files)
list(LENGTH _files _count)
if(_count EQUAL 0)
  message(FATAL_ERROR "no_external_notes: no files found under ${SOURCE_DIR}")
endif()
_scan("${SOURCE_DIR}" "${_files}" _hits)
if(NOT _hits STREQUAL "")
  string(REGEX MATCHALL "\n" _nls "${_hits}")
  list(LENGTH _nls _nh)
  message(NOTICE "${_hits}")
  message(FATAL_ERROR "no_external_notes: the ${_nh} line(s) above cite notes that are not in "
                      "the repository; point to the section of docs/reconstructions.md instead "
                      "(or write the reasoning there)")
endif()
message(STATUS "no_external_notes: ${_count} files, no citation of external notes")
