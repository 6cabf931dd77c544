# Documentation tests (included by tests/CMakeLists.txt; label docs).
#   docs.no_external_notes            no file of the repository outside single_include/ cites
#                                     the background notes kept outside it; the reasoning they
#                                     held lives in docs/reconstructions.md
#   docs.no_external_notes.self_test  the check reports a planted citation and only that one
set(_dt_dir ${CMAKE_CURRENT_LIST_DIR})

add_test(NAME docs.no_external_notes
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${_dt_dir}/no_external_notes.cmake)
add_test(NAME docs.no_external_notes.self_test
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DSELF_TEST=ON
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/no_external_notes
          -P ${_dt_dir}/no_external_notes.cmake)
set_tests_properties(docs.no_external_notes docs.no_external_notes.self_test
                     PROPERTIES LABELS docs TIMEOUT 60)
