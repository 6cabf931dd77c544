# --rock, --coefficients and the weathering chain's range in a laboratory-test program (cmake -P;
# see tests.cmake). Variables: EXE (the program), NAME (ucs or direct_tension), SETS (the folder
# of the shipped coefficient sets), WORKDIR (emptied first).
cmake_minimum_required(VERSION 3.21)
include("${CMAKE_CURRENT_LIST_DIR}/../support/coefficients_to_json.cmake")
foreach(_v EXE NAME SETS WORKDIR)
  if(NOT DEFINED ${_v})
    message(FATAL_ERROR "rock.cmake: -D${_v}=... is required")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORKDIR}")
file(MAKE_DIRECTORY "${WORKDIR}")

function(_run prefix)
  execute_process(COMMAND "${EXE}" ${ARGN} WORKING_DIRECTORY "${WORKDIR}"
                  RESULT_VARIABLE _rc OUTPUT_VARIABLE _out ERROR_VARIABLE _err)
  set(${prefix}_rc "${_rc}" PARENT_SCOPE)
  set(${prefix}_out "${_out}" PARENT_SCOPE)
  set(${prefix}_err "${_err}" PARENT_SCOPE)
endfunction()
function(_must_pass prefix)
  if(NOT ${prefix}_rc EQUAL 0)
    message(FATAL_ERROR "${NAME} ${ARGN} failed (exit ${${prefix}_rc}):\n${${prefix}_out}"
                        "${${prefix}_err}")
  endif()
endfunction()
function(_summary out_var dir)
  file(READ "${WORKDIR}/${dir}/summary.json" _text)
  string(JSON _v GET "${_text}" ${ARGN})
  set(${out_var} "${_v}" PARENT_SCOPE)
endfunction()
set(_small --particles 150 --seed 2 --quiet --snapshots 0)

# 1. The rhyolite by default: lithodem's rhyolite set (fitted at 10,000 discs), with the
#    nearest-size warning on stderr, named on stdout and in summary.json.
_run(r ${_small} --rock rhyolite --out r)
_must_pass(r --rock rhyolite)
set(_rset lithodem-10000discs-seed1-rhyolite)
if(NOT r_out MATCHES "coefficient set: ${_rset}")
  message(FATAL_ERROR "--rock rhyolite does not say it uses ${_rset}:\n${r_out}")
endif()
if(NOT r_err MATCHES "warning: .*nearest, ${_rset} \\(fitted at 10000 discs\\)")
  message(FATAL_ERROR "--rock rhyolite at 150 discs gives no nearest-size warning:\n${r_err}")
endif()
# The rhyolite's set was fitted at 1 /s (compression) and 0.25 /s (tension): this run, at the
# default rate, is told so.
if(NOT r_err MATCHES "warning: ${_rset} was fitted with the [a-z ]+ tests loaded at (1|0\\.25) /s; this run loads at")
  message(FATAL_ERROR "--rock rhyolite at the default strain rate gives no rate warning:\n${r_err}")
endif()
_summary(_name r law coefficients name)
_summary(_rock r law rock)
_summary(_near r law coefficients nearest_size)
if(NOT _name STREQUAL _rset OR NOT _rock STREQUAL "rhyolite" OR NOT _near STREQUAL "ON")
  message(FATAL_ERROR "summary.json law: coefficients.name '${_name}', rock '${_rock}', "
                      "nearest_size '${_near}'")
endif()

# 2. The basalt by default: lithodem's 2000-disc set; the same set given as a JSON FILE gives
#    the same test. This run shows its progress: on stderr, none of it on stdout.
_run(b --particles 150 --seed 2 --snapshots 0 --out b)
_must_pass(b "(default rock)")
if(NOT b_err MATCHES "loading \\(steps to the maximum strain\\): step [0-9]+" OR
   b_out MATCHES "steps/s")
  message(FATAL_ERROR "the progress line is not on stderr alone:\nstdout:\n${b_out}\n"
                      "stderr:\n${b_err}")
endif()
if(NOT b_out MATCHES "coefficient set: lithodem-2000discs-seed1")
  message(FATAL_ERROR "the default run does not use lithodem-2000discs-seed1:\n${b_out}")
endif()
coefficients_to_json("${SETS}/lithodem_coefficients.txt" "${WORKDIR}/set.json")
_run(j ${_small} --coefficients set.json --out j)
_must_pass(j --coefficients set.json)
foreach(_key E_Pa peak_stress_Pa)
  _summary(_vb b ${_key})
  _summary(_vj j ${_key})
  if(NOT _vb STREQUAL _vj)
    message(FATAL_ERROR "${_key}: ${_vb} with the shipped set, ${_vj} with it as JSON")
  endif()
endforeach()

# 3. A time beyond the basalt chain (12 ka) is refused with the range, before any run.
_run(w ${_small} --weathering-time 27 --out w)
if(NOT w_rc EQUAL 2 OR NOT w_err MATCHES "--weathering-time = 27 ka is outside" OR
   NOT w_err MATCHES "12")
  message(FATAL_ERROR "--weathering-time 27: exit ${w_rc} (expected 2), stderr:\n${w_err}")
endif()
if(EXISTS "${WORKDIR}/w")
  message(FATAL_ERROR "--weathering-time 27 was refused but left an output folder")
endif()
string(REGEX MATCH "[^\n]*outside[^\n]*" _refusal "${w_err}")
message(STATUS "${NAME}: --rock rhyolite uses ${_rset} (nearest-size warning), the default the "
               "2000-disc basalt set, as JSON the same test; ${_refusal}")
