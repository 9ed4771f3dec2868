# One GoogleTest executable per test file: tests/<module>/test_<name>.cpp → build/bin/test_<name>.
# Test support code (allocation counter, helpers) is in tests/support/.
include(GoogleTest)

file(GLOB WALKER_TEST_SUPPORT CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_library(walker_test_support STATIC ${WALKER_TEST_SUPPORT})
target_include_directories(walker_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(walker_test_support PUBLIC GTest::gtest walker_app)
walker_target_defaults(walker_test_support)

# A controller alone on the simulated plant (tests and benchmarks of one controller).
add_library(walker_controller_harness STATIC ${CMAKE_CURRENT_SOURCE_DIR}/harness/controller_harness.cpp)
target_include_directories(walker_controller_harness PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/harness)
target_link_libraries(walker_controller_harness PUBLIC walker_core)
walker_target_defaults(walker_controller_harness)

# walkerd's loop recorded on the simulated walker at the wires, and replayed (the whole-cycle
# benchmark and its fidelity test).
add_library(walker_cycle_replay STATIC ${CMAKE_CURRENT_SOURCE_DIR}/harness/loop_rig.cpp
                                       ${CMAKE_CURRENT_SOURCE_DIR}/harness/cycle_recording.cpp
                                       ${CMAKE_CURRENT_SOURCE_DIR}/harness/cycle_replay.cpp)
target_include_directories(walker_cycle_replay PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/harness)
target_link_libraries(walker_cycle_replay PUBLIC walker_app)
walker_target_defaults(walker_cycle_replay)

file(GLOB_RECURSE WALKER_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/test_*.cpp)
foreach(test_source ${WALKER_TESTS})
  get_filename_component(test_name ${test_source} NAME_WE)
  add_executable(${test_name} ${test_source})
  target_link_libraries(${test_name} PRIVATE walker_app walker_test_support
                                             walker_controller_harness GTest::gtest_main
                                             GTest::gmock)
  target_compile_definitions(${test_name} PRIVATE
                             WALKER_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             WALKER_BINARY_DIR="${PROJECT_BINARY_DIR}")
  walker_target_defaults(${test_name})
  walker_quick_compile(${test_name})
  gtest_discover_tests(${test_name} DISCOVERY_TIMEOUT 60
                       PROPERTIES ENVIRONMENT "WALKER_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endforeach()
# The daemon's pieces (src/walkerd, library walker_daemon) for the tests of tests/daemon/.
foreach(test_source ${WALKER_TESTS})
  get_filename_component(test_dir ${test_source} DIRECTORY)
  get_filename_component(test_name ${test_source} NAME_WE)
  if(test_dir MATCHES "/daemon$")
    target_link_libraries(${test_name} PRIVATE walker_daemon)
  endif()
endforeach()
target_link_libraries(test_cycle_replay PRIVATE walker_cycle_replay)

# Script-level tests (CLI behaviour, tools) are registered by tests/cli/CMakeLists.txt.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cli/CMakeLists.txt)
  add_subdirectory(cli)
endif()
