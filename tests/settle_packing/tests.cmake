# examples/settle_packing interrupted and resumed (included by tests/CMakeLists.txt; label
# settle_packing; a 60-disc bed, well under a second per run):
#   settle_packing.interrupt  SIGINT (LITHODEM_INTERRUPT_AT_STEP) twice during the run: status 3,
#                             resume.ckpt with its .state, summary.json "complete": false,
#                             packing.txt marked INCOMPLETE, time_series.csv the start of the
#                             full run's; resumed twice, packing.txt, time_series.csv,
#                             particles.pvd and settled.ckpt byte for byte those of the
#                             uninterrupted run
#   settle_packing.refuse     a resume with --kn or --particles other than the saved run's is
#                             refused (status 4, option and both values named), one with
#                             --threads 2 accepted and reported; a .state of another save, a
#                             empty or missing .state and an --out without the run's
#                             results are refused (status 4)
if(NOT TARGET settle_packing)
  return()
endif()
foreach(_mode IN ITEMS interrupt refuse)
  add_test(NAME settle_packing.${_mode}
    COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:settle_packing> -DMODE=${_mode}
            -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR}/settle_packing/${_mode}
            -P ${CMAKE_CURRENT_LIST_DIR}/interrupt.cmake)
  set_tests_properties(settle_packing.${_mode} PROPERTIES LABELS settle_packing TIMEOUT 120)
endforeach()
