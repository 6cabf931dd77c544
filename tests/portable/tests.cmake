# Portable samples (included by tests/CMakeLists.txt; label portable): a seed gives the same
# sample with every compiler and standard library (sample/random.hpp, docs/samples.md,
# "Random numbers").
#   portable.sample_checksum         sample_checksum.cpp built with this build's compiler
#   portable.sample_checksum_clang   the same program compiled by clang++ (libstdc++)
#   portable.sample_checksum_libcxx  the same program compiled by clang++ -stdlib=libc++
# The two clang variants compile at test time (run_checksum.cmake) and skip with a message
# when clang++ or libc++ is missing.
add_executable(portable_sample_checksum ${CMAKE_CURRENT_LIST_DIR}/sample_checksum.cpp)
target_link_libraries(portable_sample_checksum PRIVATE lithodem_dev)
add_test(NAME portable.sample_checksum COMMAND portable_sample_checksum)

find_program(LITHODEM_CLANGXX NAMES clang++ clang++-14 DOC "clang++ for portable.sample_checksum_*")
set(_pt_dirs "$<TARGET_PROPERTY:lithodem,INTERFACE_INCLUDE_DIRECTORIES>")
list(APPEND _pt_dirs "$<TARGET_PROPERTY:Eigen3::Eigen,INTERFACE_INCLUDE_DIRECTORIES>")
list(APPEND _pt_dirs "$<TARGET_PROPERTY:Boost::headers,INTERFACE_INCLUDE_DIRECTORIES>")
set(_pt_includes "$<JOIN:${_pt_dirs},|>")
foreach(_variant clang libcxx)
  add_test(NAME portable.sample_checksum_${_variant}
    COMMAND ${CMAKE_COMMAND} "-DCXX=${LITHODEM_CLANGXX}" -DVARIANT=${_variant}
            "-DINCLUDES=${_pt_includes}" -DSOURCE=${CMAKE_CURRENT_LIST_DIR}/sample_checksum.cpp
            -DBINARY=${CMAKE_CURRENT_BINARY_DIR}/portable
            -P ${CMAKE_CURRENT_LIST_DIR}/run_checksum.cmake)
  set_tests_properties(portable.sample_checksum_${_variant} PROPERTIES
    LABELS portable SKIP_REGULAR_EXPRESSION "lithodem-skip:" TIMEOUT 600)
endforeach()
set_tests_properties(portable.sample_checksum PROPERTIES LABELS portable TIMEOUT 600)
