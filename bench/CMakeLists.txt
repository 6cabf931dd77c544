# lithodem benchmarks: every bench/<name>/CMakeLists.txt is added. Benchmarks are programs,
# never timed tests.
find_package(CLI11 CONFIG REQUIRED)
file(GLOB _lithodem_bench_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(_dir IN LISTS _lithodem_bench_dirs)
  if(IS_DIRECTORY ${_dir} AND EXISTS ${_dir}/CMakeLists.txt)
    add_subdirectory(${_dir})
  endif()
endforeach()

# The benches share the example programs' boundary with the shell (examples/common/program.hpp:
# exit statuses, --version, option checks).
find_package(nlohmann_json 3 REQUIRED)
foreach(_bench IN ITEMS bonded features sample_prep throughput tradeoff)
  if(TARGET ${_bench})
    target_include_directories(${_bench} PRIVATE ${PROJECT_SOURCE_DIR}/examples/common)
    target_link_libraries(${_bench} PRIVATE nlohmann_json::nlohmann_json)
    if(DEFINED LITHODEM_GIT_COMMIT)
      target_compile_definitions(${_bench} PRIVATE LITHODEM_GIT_COMMIT="${LITHODEM_GIT_COMMIT}")
    endif()
  endif()
endforeach()
