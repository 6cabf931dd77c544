# Smoke test of examples/validate (included by tests.cmake; label weathering):
#   validate.smoke   basalt, 300 discs, seeds 101 and 102, t = 0 and 12 ka: every file, every
#                    run reported, the errors and summary.csv recomputed from runs.csv, Table 2's
#                    BW0/BW1 in the table columns, --resume after --stop-after-runs 5 gives the
#                    same runs.csv and summary.csv (validate_smoke.sh)
if(NOT TARGET validate)
  return()
endif()
add_test(NAME validate.smoke
  COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/validate_smoke.sh $<TARGET_FILE:validate>
          ${CMAKE_CURRENT_BINARY_DIR}/validate_smoke)
set_tests_properties(validate.smoke PROPERTIES LABELS weathering TIMEOUT 300)
