# The laboratory-test programs (examples/ucs, examples/direct_tension) run end to end on a
# small sample (included by tests/CMakeLists.txt; label lab_programs):
#   lab_programs.<name>.help     --help exits 0 and lists the flags the issue asks for
#   lab_programs.<name>.run      a 150-disc sample: exit 0, every output file, summary.json
#                                with E_Pa, nu, peak_stress_Pa, strain_at_peak and the broken
#                                bonds by mode, physically sane values, a wave-crossing strain
#                                below 10 % of the strain at the peak, the quasi_static block
#                                with finite indicators and a consistent verdict; the sample
#                                loaded at 1.25 /s peaks after 3-6 x the transits and with a
#                                lower mean end-force imbalance; a second run into the same
#                                --out is refused (exit status 2)
#   lab_programs.<name>.resume   the run saved every 1000 steps and resumed from its last
#                                checkpoint ends with the same summary (E, peak, breaks) as
#                                the uninterrupted run; a saved sample loads and gives the
#                                same test
#   lab_programs.<name>.interrupt SIGINT (LITHODEM_INTERRUPT_AT_STEP) mid-loading: status 3,
#                                checkpoint, the records so far (the start of the full
#                                curve.csv), summary.json "complete": false; resumed, curve.csv
#                                and bond_breaks.csv byte for byte those of the full run
#   lab_programs.<name>.refuse   a resume with --kn or --strain-rate other than the saved run's
#                                is refused (status 4, option and both values named), one with
#                                --threads 2 accepted and reported; a checkpoint beside the test
#                                state of another save is refused naming both files and steps
#   lab_programs.<name>.config   a run writes OUT/config.toml (options, version, commit); the
#                                run repeated with --config OUT/config.toml --out NEW gives the
#                                same curve.csv, bond_breaks.csv and summary; --config with a
#                                missing file or an unknown option exits 2 naming it
#   lab_programs.<name>.rock     --rock rhyolite on 150 discs uses lithodem's rhyolite set with
#                                the nearest-size warning and names it (stdout, summary.json);
#                                the default basalt set given as a JSON file gives the same
#                                test; --weathering-time 27 is refused (status 2) with the
#                                range; the progress line is on stderr, not on stdout
#   lab_programs.<name>.snapshots --snapshots 6 on a test that stops after the peak far below
#                                --max-strain: 3-12 snapshots between the first and the last
#                                state (the stop); vtk/cracks.pvd at the same times, each crack
#                                file a PolyData with one vertex per row of bond_breaks.csv up
#                                to its step; interrupted mid-loading and resumed: the same
#                                collections, files and crack files as the uninterrupted run
foreach(_lp IN ITEMS ucs direct_tension)
  if(NOT TARGET ${_lp})
    continue()
  endif()
  foreach(_mode IN ITEMS help run resume)
    add_test(NAME lab_programs.${_lp}.${_mode}
      COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:${_lp}> -DNAME=${_lp} -DMODE=${_mode}
              -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR}/lab_programs/${_lp}_${_mode}
              -P ${CMAKE_CURRENT_LIST_DIR}/run.cmake)
    set_tests_properties(lab_programs.${_lp}.${_mode} PROPERTIES LABELS lab_programs TIMEOUT 300)
  endforeach()
  add_test(NAME lab_programs.${_lp}.config
    COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:${_lp}> -DNAME=${_lp}
            -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR}/lab_programs/${_lp}_config
            -P ${CMAKE_CURRENT_LIST_DIR}/config.cmake)
  set_tests_properties(lab_programs.${_lp}.config PROPERTIES LABELS lab_programs TIMEOUT 300)
  add_test(NAME lab_programs.${_lp}.rock
    COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:${_lp}> -DNAME=${_lp}
            -DSETS=${PROJECT_SOURCE_DIR}/examples/calibrate
            -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR}/lab_programs/${_lp}_rock
            -P ${CMAKE_CURRENT_LIST_DIR}/rock.cmake)
  set_tests_properties(lab_programs.${_lp}.rock PROPERTIES LABELS lab_programs TIMEOUT 300)
  add_test(NAME lab_programs.${_lp}.snapshots
    COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:${_lp}> -DNAME=${_lp}
            -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR}/lab_programs/${_lp}_snapshots
            -P ${CMAKE_CURRENT_LIST_DIR}/snapshots.cmake)
  set_tests_properties(lab_programs.${_lp}.snapshots PROPERTIES LABELS lab_programs TIMEOUT 300)
  foreach(_mode IN ITEMS interrupt refuse)
    add_test(NAME lab_programs.${_lp}.${_mode}
      COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:${_lp}> -DNAME=${_lp} -DMODE=${_mode}
              -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR}/lab_programs/${_lp}_${_mode}
              -P ${CMAKE_CURRENT_LIST_DIR}/interrupt.cmake)
    set_tests_properties(lab_programs.${_lp}.${_mode} PROPERTIES LABELS lab_programs TIMEOUT 300)
  endforeach()
endforeach()
