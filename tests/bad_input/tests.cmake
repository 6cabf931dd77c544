# Bad input to every program (included by tests/CMakeLists.txt; label bad_input):
#   bad_input.cases      every case of cases.txt: the exit status of docs/reliability.md and a
#                        message naming the option, its value and the valid range; the table of
#                        outcomes goes to <build>/tests/bad_input/outcomes.md
#   bad_input.overwrite  a second run into the same --out is refused (status 2); with
#                        --overwrite the earlier run's snapshots are gone (settle_packing, 12 discs)
set(_bi_programs "")
foreach(_p IN ITEMS ucs direct_tension settle_packing weathering_series validate calibrate contact_law_swap
                    weathering_params bonded features throughput tradeoff)
  if(TARGET ${_p})
    list(APPEND _bi_programs "${_p}=$<TARGET_FILE:${_p}>")
  endif()
endforeach()
if(_bi_programs STREQUAL "")
  return()
endif()
add_test(NAME bad_input.cases
  COMMAND ${CMAKE_COMMAND} "-DPROGRAMS=${_bi_programs}" -DCASES=${CMAKE_CURRENT_LIST_DIR}/cases.txt
          -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR}/bad_input/cases
          -DTABLE=${CMAKE_CURRENT_BINARY_DIR}/bad_input/outcomes.md
          -P ${CMAKE_CURRENT_LIST_DIR}/run_cases.cmake)
set_tests_properties(bad_input.cases PROPERTIES LABELS bad_input TIMEOUT 300)
if(TARGET settle_packing)
  add_test(NAME bad_input.overwrite
    COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:settle_packing>
            -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR}/bad_input/overwrite
            -P ${CMAKE_CURRENT_LIST_DIR}/run_overwrite.cmake)
  set_tests_properties(bad_input.overwrite PROPERTIES LABELS bad_input TIMEOUT 120)
endif()
