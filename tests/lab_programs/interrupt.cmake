# Interrupts and resumes of a laboratory-test program (cmake -P); see tests.cmake.
# Variables: EXE, NAME (ucs or direct_tension), MODE (interrupt, refuse), WORKDIR (emptied
# first; the program runs there). The environment variable LITHODEM_INTERRUPT_AT_STEP makes
# the program raise SIGINT before that step (examples/common/lab_example.hpp).
cmake_minimum_required(VERSION 3.21)
foreach(_v EXE NAME MODE WORKDIR)
  if(NOT DEFINED ${_v})
    message(FATAL_ERROR "interrupt.cmake: -D${_v}=... is required")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORKDIR}")
file(MAKE_DIRECTORY "${WORKDIR}")

# Runs the program (interrupted before step AT when AT is not 0) and checks its exit status.
function(_run status at out_var)
  if(at EQUAL 0)
    set(_env)
  else()
    set(_env LITHODEM_INTERRUPT_AT_STEP=${at})
  endif()
  execute_process(COMMAND ${CMAKE_COMMAND} -E env ${_env} "${EXE}" ${ARGN}
                  WORKING_DIRECTORY "${WORKDIR}"
                  RESULT_VARIABLE _rc OUTPUT_VARIABLE _out ERROR_VARIABLE _err)
  if(NOT _rc EQUAL status)
    message(FATAL_ERROR "${EXE} ${ARGN} (interrupt at ${at}): exit ${_rc}, expected ${status}:\n"
                        "${_out}${_err}")
  endif()
  set(${out_var} "${_out}${_err}" PARENT_SCOPE)
endfunction()

function(_expect_in text what)
  string(FIND "${text}" "${what}" _at)
  if(_at EQUAL -1)
    message(FATAL_ERROR "expected '${what}' in:\n${text}")
  endif()
endfunction()

# The step of the first and of the last record of a curve.csv.
function(_record_steps file first_var last_var)
  file(STRINGS "${WORKDIR}/${file}" _lines)
  list(GET _lines 1 _first)
  list(GET _lines -1 _last)
  string(REGEX MATCH "^[0-9]+" _first "${_first}")
  string(REGEX MATCH "^[0-9]+" _last "${_last}")
  set(${first_var} ${_first} PARENT_SCOPE)
  set(${last_var} ${_last} PARENT_SCOPE)
endfunction()

# --threads 2 below: threads that sleep while they wait, not spin, on a loaded test machine.
set(ENV{OMP_WAIT_POLICY} passive)
set(_sample --particles 150 --seed 2 --quiet --snapshots 0)
# The uninterrupted run: the reference, and the steps at which loading runs.
_run(0 0 _full ${_sample} --out full)
_record_steps(full/curve.csv _s0 _s1)
math(EXPR _mid "(${_s0} + ${_s1}) / 2")
math(EXPR _early "(3 * ${_s0} + ${_s1}) / 4")

if(MODE STREQUAL "interrupt")
  # SIGINT in the middle of loading, with checkpointing off (the default): status 3, the
  # checkpoint, the records so far, a summary marked incomplete.
  _run(3 ${_mid} _part ${_sample} --out part)
  _expect_in("${_part}" "interrupted by SIGINT at step ${_mid}")
  foreach(_f test.ckpt test.ckpt.lab curve.csv bond_breaks.csv summary.json)
    if(NOT EXISTS "${WORKDIR}/part/${_f}")
      message(FATAL_ERROR "the interrupted run did not write part/${_f}:\n${_part}")
    endif()
  endforeach()
  file(READ "${WORKDIR}/part/summary.json" _js)
  string(JSON _complete GET "${_js}" complete)
  string(JSON _reason GET "${_js}" incomplete_reason)
  if(_complete OR NOT _reason MATCHES "SIGINT")
    message(FATAL_ERROR "summary of the interrupted run: complete = ${_complete}, reason '${_reason}'")
  endif()
  # The records so far are the first rows of the uninterrupted curve, byte for byte.
  file(READ "${WORKDIR}/part/curve.csv" _cp)
  file(READ "${WORKDIR}/full/curve.csv" _cf)
  string(LENGTH "${_cp}" _n)
  string(SUBSTRING "${_cf}" 0 ${_n} _head)
  if(NOT _cp STREQUAL _head OR _n LESS 200)
    message(FATAL_ERROR "curve.csv of the interrupted run is not the start of the full one")
  endif()
  _record_steps(part/curve.csv _p0 _p1)
  if(_p1 GREATER _mid OR _p1 LESS _s0)
    message(FATAL_ERROR "last record of the interrupted run at step ${_p1}, interrupted at ${_mid}")
  endif()
  # Resumed into the same folder: the final curve and bond breaks equal the uninterrupted ones.
  _run(0 0 _res --resume part/test.ckpt --out part --quiet --snapshots 0)
  _expect_in("${_res}" "resumed from part/test.ckpt at step ${_mid}")
  foreach(_f curve.csv bond_breaks.csv)
    file(READ "${WORKDIR}/full/${_f}" _a)
    file(READ "${WORKDIR}/part/${_f}" _b)
    if(NOT _a STREQUAL _b)
      message(FATAL_ERROR "${_f} of the interrupted and resumed run differs from the uninterrupted one")
    endif()
  endforeach()
  file(READ "${WORKDIR}/part/summary.json" _js)
  string(JSON _complete GET "${_js}" complete)
  if(NOT _complete)
    message(FATAL_ERROR "the resumed run's summary is not complete")
  endif()
  message(STATUS "${NAME}: interrupted at step ${_mid} (status 3), resumed: curve.csv and bond_breaks.csv identical")

elseif(MODE STREQUAL "refuse")
  _run(3 ${_mid} _a ${_sample} --out a)
  # Options that define the physics or the loading: refused (status 4), naming both values;
  # nothing is written.
  file(READ "${WORKDIR}/a/curve.csv" _before)
  _run(4 0 _kn --resume a/test.ckpt --out a --quiet --kn 1e9)
  _expect_in("${_kn}" "--kn is 1e9 in this run but not given in the saved run")
  _run(4 0 _sr --resume a/test.ckpt --out a --quiet --strain-rate 2)
  _expect_in("${_sr}" "--strain-rate is 2 in this run but 5 in the saved run")
  file(READ "${WORKDIR}/a/curve.csv" _after)
  if(NOT _before STREQUAL _after)
    message(FATAL_ERROR "a refused resume changed a/curve.csv")
  endif()
  # Options of how it runs: accepted, and the run says which it took.
  file(COPY "${WORKDIR}/a/" DESTINATION "${WORKDIR}/a2")
  _run(0 0 _th --resume a2/test.ckpt --out a2 --quiet --snapshots 0 --threads 2)
  _expect_in("${_th}" "resume: this run takes --threads 2 (saved run: 1)")
  # A test state and a checkpoint of two saves (a save killed between its two renames
  # leaves such a pair): refused, naming both files and their steps.
  _run(3 ${_early} _b ${_sample} --out b)
  file(COPY_FILE "${WORKDIR}/a/test.ckpt.lab" "${WORKDIR}/b/test.ckpt.lab")
  _run(4 0 _pair --resume b/test.ckpt --out b --quiet)
  _expect_in("${_pair}" "the test state 'b/test.ckpt.lab' (step ${_mid}) and the checkpoint 'b/test.ckpt' (step ${_early}) are not one pair")
  message(STATUS "${NAME}: mismatched resumes refused (status 4), --threads accepted")
else()
  message(FATAL_ERROR "interrupt.cmake: unknown MODE ${MODE}")
endif()
