# Runs one case of tests.cmake. -DCASE=series|calibrate|mpi -DSERIES=... -DCALIBRATE=...
# -DCOEFFICIENTS=... -DWORK_DIR=... [-DMPIEXEC=...]
cmake_minimum_required(VERSION 3.21)
file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}")

# Runs a command in WORK_DIR and checks its exit status (and, with CONTAINS, its output).
function(run expect)
  cmake_parse_arguments(R "" "" "CONTAINS" ${ARGN})
  execute_process(COMMAND ${R_UNPARSED_ARGUMENTS} WORKING_DIRECTORY "${WORK_DIR}"
                  OUTPUT_VARIABLE _out ERROR_VARIABLE _err RESULT_VARIABLE _rc)
  if(NOT _rc STREQUAL "${expect}")
    message(FATAL_ERROR "${R_UNPARSED_ARGUMENTS}: exit ${_rc}, expected ${expect}:\n${_out}${_err}")
  endif()
  foreach(_text IN LISTS R_CONTAINS)
    string(FIND "${_out}${_err}" "${_text}" _at)
    if(_at EQUAL -1)
      message(FATAL_ERROR "${R_UNPARSED_ARGUMENTS}: the output does not say '${_text}':\n${_out}${_err}")
    endif()
  endforeach()
endfunction()

# The content of a result file without what depends on the wall clock: the run times of
# series_details.csv (last two columns) and study.csv (last column), timing_s of the JSON files.
function(timeless file out_var)
  file(READ "${file}" _t)
  get_filename_component(_name "${file}" NAME)
  if(_name STREQUAL "series_details.csv")
    string(REGEX REPLACE ",[^,\n]*,[^,\n]*\n" "\n" _t "${_t}")
  elseif(_name STREQUAL "study.csv")
    string(REGEX REPLACE ",[^,\n]*\n" "\n" _t "${_t}")
  elseif(_name MATCHES "\\.json$")
    string(JSON _complete GET "${_t}" complete)
    if(NOT _complete STREQUAL "ON")
      message(FATAL_ERROR "${file} is not marked complete")
    endif()
    string(JSON _t REMOVE "${_t}" timing_s)
  endif()
  set(${out_var} "${_t}" PARENT_SCOPE)
endfunction()

# Every file of the folder A (the uninterrupted or one-process run) has the same content in B.
function(same_results a b)
  file(GLOB_RECURSE _files RELATIVE "${WORK_DIR}/${a}" "${WORK_DIR}/${a}/*")
  # config.toml names its own --out (and --load-sample, --jobs): the options, not results.
  list(REMOVE_ITEM _files sample.ckpt sweep.json sweep_runs.jsonl config.toml)
  list(LENGTH _files _n)
  if(_n LESS 4)
    message(FATAL_ERROR "${a} holds only ${_n} result files")
  endif()
  foreach(_f IN LISTS _files)
    if(NOT EXISTS "${WORK_DIR}/${b}/${_f}")
      message(FATAL_ERROR "${b}/${_f} is missing (${a}/${_f} is there)")
    endif()
    timeless("${WORK_DIR}/${a}/${_f}" _x)
    timeless("${WORK_DIR}/${b}/${_f}" _y)
    if(NOT _x STREQUAL _y)
      message(FATAL_ERROR "${b}/${_f} differs from ${a}/${_f}")
    endif()
  endforeach()
  message(STATUS "${b}: the ${_n} result files of ${a}")
endfunction()

function(expect_lines file n)
  file(STRINGS "${WORK_DIR}/${file}" _l)
  list(LENGTH _l _k)
  if(NOT _k EQUAL n)
    message(FATAL_ERROR "${file}: ${_k} lines, expected ${n}")
  endif()
endfunction()

function(expect_incomplete file)
  file(READ "${WORK_DIR}/${file}" _j)
  string(JSON _c GET "${_j}" complete)
  if(NOT _c STREQUAL "OFF")
    message(FATAL_ERROR "${file} of a stopped sweep is not marked incomplete:\n${_j}")
  endif()
endfunction()

set(_series ${SERIES} --rock basalt --coefficients ${COEFFICIENTS} --particles 300 --seed 1
            --times 0,10)
# Seed 4: the 100-disc realisation of seed 1 cannot fit Eq. (9) from its 12 ka runs
# (tests/weathering/run_dem_programs.cmake).
set(_calib ${CALIBRATE} --quick --seed 4 --path-times 12 --path-rho-factors 0.5,2
           --path-prior ${COEFFICIENTS} --path-chain prior --path-tension)

if(CASE STREQUAL "series")
  run(0 ${_series} --out full)
  run(3 ${_series} --out part --stop-after-runs 1 CONTAINS "stopped after 1 new runs" "--resume")
  expect_incomplete(part/series.json)
  expect_lines(part/sweep_runs.jsonl 1)
  expect_lines(part/series.csv 1)  # the header: no time has both tests yet
  run(4 ${SERIES} --rock basalt --coefficients ${COEFFICIENTS} --particles 300 --seed 2 --times 0,10
      --out part --resume CONTAINS "--seed: this run gives '2'" "started with '1'")
  run(4 ${SERIES} --rock basalt --coefficients ${COEFFICIENTS} --particles 300 --seed 1 --times 0,12
      --out part --resume CONTAINS "--times: this run gives '0,12'" "started with '0,10'")
  run(2 ${_series} --out part CONTAINS "--resume continues it")
  run(2 ${_series} --out nothing_here --resume CONTAINS "holds no sweep")
  run(3 ${_series} --out part --resume --stop-after-runs 2 CONTAINS "3 runs are finished")
  expect_lines(part/series.csv 2)  # time 0 has both tests
  # A line cut in half by a kill: dropped, and its run runs again.
  file(APPEND "${WORK_DIR}/part/sweep_runs.jsonl" "{\"index\":3,\"key\":\"{\\\"fig15\\\":tr")
  run(0 ${_series} --out part --resume --jobs 2 CONTAINS "3 runs finished before")
  same_results(full part)
elseif(CASE STREQUAL "calibrate")
  run(0 ${_calib} --out full)
  # 5 runs of studies (a), (b), then one tension run along the chain, then 2 of study (d).
  run(3 ${_calib} --out part --stop-after-runs 5 CONTAINS "stopped after 5 new runs")
  expect_incomplete(part/fit_report.json)
  expect_lines(part/study.csv 6)
  run(4 ${_calib} --out part --resume --strain-rate-ucs 2
      CONTAINS "--strain-rate-ucs: this run gives '2', the sweep in 'part' was started with '5'")
  run(3 ${_calib} --out part --resume --stop-after-runs 1 CONTAINS "6 runs are finished")
  expect_lines(part/study.csv 7)
  run(0 ${_calib} --out part --resume --jobs 2)
  same_results(full part)
elseif(CASE STREQUAL "mpi")
  execute_process(COMMAND id -u OUTPUT_VARIABLE _uid OUTPUT_STRIP_TRAILING_WHITESPACE)
  set(_mpi ${MPIEXEC} --oversubscribe --bind-to none)
  if(_uid STREQUAL "0")
    list(APPEND _mpi --allow-run-as-root)
  endif()
  run(0 ${_series} --out one)
  foreach(_n 1 2 3)
    run(0 ${_mpi} -n ${_n} ${_series} --load-sample one/sample.ckpt --out ranks${_n})
    same_results(one ranks${_n})
  endforeach()
  # Killed on 2 ranks, continued on 3.
  run(3 ${_mpi} -n 2 ${_series} --load-sample one/sample.ckpt --out killed --stop-after-runs 1)
  run(0 ${_mpi} -n 3 ${_series} --load-sample one/sample.ckpt --out killed --resume)
  same_results(one killed)
  run(0 ${CALIBRATE} --quick --out c_one)
  run(0 ${_mpi} -n 3 ${CALIBRATE} --quick --load-sample c_one/sample.ckpt --out c_ranks3 --jobs 2)
  same_results(c_one c_ranks3)
else()
  message(FATAL_ERROR "unknown CASE '${CASE}'")
endif()
