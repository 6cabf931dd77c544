# Command-line tests of examples/weathering_params (included by tests/CMakeLists.txt; label
# weathering). Each runs the program through run_weathering_params.cmake:
#   weathering_params.json_keys        basalt at 5 ka: every documented key, SI magnitudes
#   weathering_params.file_json        --coefficients FILE (JSON) reproduces --coefficients paper
#   weathering_params.file_text        --coefficients FILE (key = value) reproduces paper
#   weathering_params.rhyolite_E0      rhyolite with and without --E0
#   weathering_params.rt_rc_allowed    Rt/Rc outside the set's fitted range, allowed by flag: the
#                                      warning in the JSON and on stderr
#   weathering_params.error.*          out-of-range input: exit status 2, the error on stderr
if(NOT TARGET weathering_params)
  return()
endif()

set(_wp_script ${CMAKE_CURRENT_LIST_DIR}/run_weathering_params.cmake)
set(_wp_dir ${PROJECT_SOURCE_DIR}/examples/weathering_params)
set(_wp_tests)

foreach(_case json_keys file_json file_text rhyolite_E0)
  add_test(NAME weathering_params.${_case}
    COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:weathering_params> -DCASE=${_case}
            -DDATA_DIR=${_wp_dir} -P ${_wp_script})
  list(APPEND _wp_tests weathering_params.${_case})
endforeach()

# name|arguments (,-separated)|text the error line must contain
set(_wp_errors
  "time_above_eq4|--rock,basalt,--time,12.5|Eq. (4)"
  "time_negative|--rock,basalt,--time,-1|supported range is [0, 40] ka"
  "time_nan|--rock,basalt,--time,nan|--time (ka)"
  "rock_unknown|--rock,granite,--time,1|granite"
  "time_missing|--rock,basalt|--time"
  "E0_negative|--rock,rhyolite,--time,1,--E0,-3|--E0 (GPa)"
  "file_missing|--rock,basalt,--time,1,--coefficients,/nonexistent/c.json|/nonexistent/c.json"
  "file_out_of_calibration|--rock,basalt,--time,1,--coefficients,@BAD_RANGE@|Eq. (9)"
  "rt_rc_outside_fit|--rock,basalt,--time,5,--coefficients,@RT_RC_RANGE@|Rt/Rc = 0.0226")
foreach(_e IN LISTS _wp_errors)
  string(REPLACE "|" ";" _parts "${_e}")
  list(GET _parts 0 _name)
  list(GET _parts 1 _args)
  list(GET _parts 2 _expect)
  add_test(NAME weathering_params.error.${_name}
    COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:weathering_params> -DCASE=error
            "-DARGS=${_args}" "-DEXPECT=${_expect}" -DDATA_DIR=${_wp_dir}
            -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/weathering_params -P ${_wp_script})
  list(APPEND _wp_tests weathering_params.error.${_name})
endforeach()
add_test(NAME weathering_params.rt_rc_allowed
  COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:weathering_params> -DCASE=rt_rc_allowed
          -DDATA_DIR=${_wp_dir} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/weathering_params
          -P ${_wp_script})
list(APPEND _wp_tests weathering_params.rt_rc_allowed)
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/weathering_params)
set_tests_properties(${_wp_tests} PROPERTIES LABELS weathering TIMEOUT 60)
include(${CMAKE_CURRENT_LIST_DIR}/dem_programs.cmake)
include(${CMAKE_CURRENT_LIST_DIR}/validate.cmake)
