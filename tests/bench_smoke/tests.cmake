# Interrupted and resumed benches (included by tests/CMakeLists.txt; label bench_smoke;
# docs/reliability.md, "Benches"):
#   bench_smoke.tradeoff_resume  a tiny tradeoff study (60 discs, --quick: 3 runs) stopped by
#                                --stop-after-runs 1 and 2 (exit 3, tradeoff.json incomplete,
#                                tradeoff.csv with the finished rows), a resume with another
#                                --seed refused (exit 4), the same command without --resume
#                                refused (exit 2); the resumed study's tradeoff.csv equals an
#                                uninterrupted one's in every column but the wall time
#   bench_smoke.tradeoff_sigint  the same study sent a real SIGINT while its reference run
#                                runs: exit 3, "interrupted by SIGINT"; --resume completes it
if(NOT TARGET tradeoff)
  return()
endif()
foreach(_case IN ITEMS resume sigint)
  add_test(NAME bench_smoke.tradeoff_${_case}
    COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/tradeoff_resume.sh ${_case} $<TARGET_FILE:tradeoff>
            ${CMAKE_CURRENT_BINARY_DIR}/bench_smoke/tradeoff_${_case})
  set_tests_properties(bench_smoke.tradeoff_${_case} PROPERTIES LABELS bench_smoke TIMEOUT 300)
endforeach()
