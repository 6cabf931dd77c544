# Interrupted, restarted and MPI sweeps of weathering_series and calibrate (included by
# tests/CMakeLists.txt; label sweeps, and mpi for the MPI test; docs/sweeps.md):
#   sweeps.resume_series     a 300-disc series (2 times, 4 runs) stopped after 1 run and after 3
#                            (the --stop-after-runs hook, exit 3, series.json incomplete), a
#                            resume with another --seed or --times refused (exit 4, naming the
#                            option and both values), a registry line cut by a kill dropped; the
#                            resumed series writes the files of an uninterrupted one, byte for
#                            byte (the run times aside)
#   sweeps.resume_calibrate  calibrate --quick with study (d) (3 phases, 8 runs) stopped at the
#                            end of a phase and inside the next, resumed: the same coefficients,
#                            study.csv, fit_report.json and figure; another --strain-rate-ucs
#                            refused
#   sweeps.sigint            a series interrupted by a real SIGINT after its first run: exit 3,
#                            then --resume gives the uninterrupted files
#   sweeps.mpi               the series over mpirun -n 1, 2 and 3, calibrate --quick over 3 ranks,
#                            and a series stopped on 2 ranks and resumed on 3: the files of the
#                            one-process run, byte for byte. Skipped (with a message) in a build
#                            without MPI.
if(NOT TARGET weathering_series OR NOT TARGET calibrate)
  return()
endif()
set(_sw_script ${CMAKE_CURRENT_LIST_DIR}/run_sweeps.cmake)
set(_sw_coeff ${PROJECT_SOURCE_DIR}/examples/calibrate/lithodem_coefficients.txt)
foreach(_case IN ITEMS series calibrate)
  add_test(NAME sweeps.resume_${_case}
    COMMAND ${CMAKE_COMMAND} -DCASE=${_case} -DSERIES=$<TARGET_FILE:weathering_series>
            -DCALIBRATE=$<TARGET_FILE:calibrate> -DCOEFFICIENTS=${_sw_coeff}
            -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/sweeps/${_case} -P ${_sw_script})
  set_tests_properties(sweeps.resume_${_case} PROPERTIES LABELS sweeps TIMEOUT 300)
endforeach()
add_test(NAME sweeps.sigint
  COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/sigint.sh $<TARGET_FILE:weathering_series> ${_sw_coeff}
          ${CMAKE_CURRENT_BINARY_DIR}/sweeps/sigint)
set_tests_properties(sweeps.sigint PROPERTIES LABELS sweeps TIMEOUT 300)
if(LITHODEM_MPI_ENABLED AND MPIEXEC_EXECUTABLE)
  add_test(NAME sweeps.mpi
    COMMAND ${CMAKE_COMMAND} -DCASE=mpi -DSERIES=$<TARGET_FILE:weathering_series>
            -DCALIBRATE=$<TARGET_FILE:calibrate> -DCOEFFICIENTS=${_sw_coeff}
            -DMPIEXEC=${MPIEXEC_EXECUTABLE}
            -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/sweeps/mpi -P ${_sw_script})
  set_tests_properties(sweeps.mpi PROPERTIES LABELS "sweeps;mpi" TIMEOUT 300)
else()
  # Registered all the same, so that a build without MPI says why the test did not run.
  add_test(NAME sweeps.mpi
    COMMAND ${CMAKE_COMMAND} -E echo
            "sweeps.mpi skipped: the sweep programs are built without MPI (LITHODEM_WITH_MPI=${LITHODEM_WITH_MPI}; tools/install-deps installs OpenMPI)")
  set_tests_properties(sweeps.mpi PROPERTIES LABELS "sweeps;mpi" SKIP_REGULAR_EXPRESSION "skipped")
endif()
