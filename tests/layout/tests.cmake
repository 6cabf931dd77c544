# Layout tests (included by tests/CMakeLists.txt; label layout).
#   layout.folder_dependencies   the folders of include/lithodem depend one way, core/ includes
#                                no policy folder and no law kernel, the engine (core/, scene/)
#                                names no law (check_folders.py; docs/architecture.md)
#   layout.abi_namespace         two translation units of one program, one compiled with OpenMP
#                                and one with LITHODEM_HAS_OPENMP=0, name the same scene and
#                                detector types differently (core/config.hpp,
#                                LITHODEM_ABI_NAMESPACE), so their bodies cannot be merged
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME layout.folder_dependencies
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_LIST_DIR}/check_folders.py
            ${PROJECT_SOURCE_DIR}/include)
  set_tests_properties(layout.folder_dependencies PROPERTIES LABELS layout TIMEOUT 60)
else()
  message(WARNING "Python 3 not found: layout.folder_dependencies is not registered")
endif()

find_package(OpenMP)
if(OpenMP_CXX_FOUND)
  add_executable(abi_namespace ${CMAKE_CURRENT_LIST_DIR}/abi_main.cpp
                 ${CMAKE_CURRENT_LIST_DIR}/abi_openmp.cpp ${CMAKE_CURRENT_LIST_DIR}/abi_serial.cpp)
  target_link_libraries(abi_namespace PRIVATE lithodem::lithodem OpenMP::OpenMP_CXX)
  set_source_files_properties(${CMAKE_CURRENT_LIST_DIR}/abi_serial.cpp PROPERTIES
                              COMPILE_DEFINITIONS LITHODEM_HAS_OPENMP=0)
  add_test(NAME layout.abi_namespace COMMAND abi_namespace)
  set_tests_properties(layout.abi_namespace PROPERTIES LABELS layout TIMEOUT 60)
else()
  message(STATUS "OpenMP not found: layout.abi_namespace is not registered")
endif()
