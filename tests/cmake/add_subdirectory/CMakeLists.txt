# Consumer that vendors lithodem: add_subdirectory(<lithodem source>) + lithodem::lithodem.
# -DLITHODEM_SOURCE_DIR=<dir> is the lithodem checkout.
cmake_minimum_required(VERSION 3.21)
project(lithodem_add_subdirectory_consumer LANGUAGES CXX)

if(NOT LITHODEM_SOURCE_DIR)
  message(FATAL_ERROR "-DLITHODEM_SOURCE_DIR=<lithodem checkout> is required")
endif()
add_subdirectory(${LITHODEM_SOURCE_DIR} lithodem)

# As a subproject lithodem adds its library and nothing else.
foreach(_opt LITHODEM_BUILD_TESTS LITHODEM_BUILD_EXAMPLES LITHODEM_BUILD_BENCHMARKS LITHODEM_INSTALL)
  if(${_opt})
    message(FATAL_ERROR "${_opt} defaults to ON in a subproject")
  endif()
endforeach()
foreach(_t lithodem_dev lithodem_test_main lithodem_amalgamate)
  if(TARGET ${_t})
    message(FATAL_ERROR "lithodem defined its private target ${_t} in a subproject")
  endif()
endforeach()
if(NOT TARGET lithodem::lithodem)
  message(FATAL_ERROR "add_subdirectory(lithodem) did not provide lithodem::lithodem")
endif()

add_executable(resting_disc ${CMAKE_CURRENT_SOURCE_DIR}/../programs/resting_disc.cpp)
target_link_libraries(resting_disc PRIVATE lithodem::lithodem)
# Strict warnings: the include directory is SYSTEM for a subproject (LITHODEM_SYSTEM_INCLUDE).
target_compile_options(resting_disc PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Werror)

# The opt-in OpenMP target (defined when the compiler has OpenMP, as it has on the test systems).
if(NOT TARGET lithodem::openmp)
  message(FATAL_ERROR "add_subdirectory(lithodem) did not provide lithodem::openmp")
endif()
add_executable(openmp_on ${CMAKE_CURRENT_SOURCE_DIR}/../programs/openmp_check.cpp)
target_link_libraries(openmp_on PRIVATE lithodem::openmp)
target_compile_definitions(openmp_on PRIVATE EXPECT_OPENMP=1)
