# Smoke tests of the DEM weathering programs (included by tests.cmake; label weathering).
# Each runs a program through run_dem_programs.cmake on a small sample:
#   weathering_series.smoke   300 discs, t = 0 and 10 ka, the calibrated coefficient set:
#                             series.csv has the documented columns; E, sigma_c and sigma_t
#                             fall with t and nu rises, as Eqs. (1)-(4) say; E and sigma_t
#                             fall by 0.75-1.25 x the analytic fall, sigma_c by 0.25-1.75 x;
#                             --jobs 2 writes the same files
#   calibrate.smoke           calibrate --quick (100 discs, 7 runs) writes a coefficient file that
#                             weathering_params accepts (round trip to machine precision);
#                             --jobs 2 fits the same set; study (d) (--path-times, --path-tension)
#                             adds its runs; --from-study refits the same set from study.csv;
#                             (d) after ks/kn rows alone fits (7) to its tension run;
#                             --compressive-runs series recovers the lines of a synthetic
#                             series_details.csv (Eqs. (7), (9)) and errs without one
if(NOT TARGET weathering_series OR NOT TARGET calibrate OR NOT TARGET weathering_params)
  return()
endif()
set(_dem_script ${CMAKE_CURRENT_LIST_DIR}/run_dem_programs.cmake)
add_test(NAME weathering_series.smoke
  COMMAND ${CMAKE_COMMAND} -DCASE=series -DSERIES=$<TARGET_FILE:weathering_series>
          -DCOEFFICIENTS=${PROJECT_SOURCE_DIR}/examples/calibrate/lithodem_coefficients.txt
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/weathering_series_smoke -P ${_dem_script})
add_test(NAME calibrate.smoke
  COMMAND ${CMAKE_COMMAND} -DCASE=calibrate -DCALIBRATE=$<TARGET_FILE:calibrate>
          -DPARAMS=$<TARGET_FILE:weathering_params>
          -DCOEFFICIENTS=${PROJECT_SOURCE_DIR}/examples/calibrate/lithodem_coefficients.txt
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/calibrate_smoke -P ${_dem_script})
set_tests_properties(weathering_series.smoke calibrate.smoke PROPERTIES LABELS weathering TIMEOUT 300)
