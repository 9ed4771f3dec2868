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

# The tests that run code on more than one thread (the daemon's queues and sequence locks, the
# PSR re-estimation, the control socket, the asynchronous log, the loop runner, the real-time
# set-up's thread), labelled `threaded`: `make tsan` builds only these (and the programs of the
# CLI tests labelled so in cli/CMakeLists.txt) under ThreadSanitizer and runs `ctest -L threaded`.
# A new test that starts a thread belongs here. Not test_control_cycle: its one thread is the
# system-call probe's, which skips itself under a sanitizer (tests/support/rt_probe.cpp), and the
# rest of it is single-threaded (its 100 000-cycle test alone takes over 4 min under TSan).
set(WALKER_THREADED_TESTS test_seqlock test_spsc_queue test_psr_reestimator test_control_server
                          test_logging test_loop_runner test_realtime test_udp_receiver
                          test_mcap)

file(GLOB_RECURSE WALKER_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/test_*.cpp)
foreach(test_source ${WALKER_TESTS})
  get_filename_component(test_name ${test_source} NAME_WE)
  set(test_labels "")
  if(test_name IN_LIST WALKER_THREADED_TESTS)
    set(test_labels threaded)
  endif()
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
                       PROPERTIES ENVIRONMENT "WALKER_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
                                  LABELS "${test_labels}")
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

# Everything `ctest -L threaded` runs: the threaded test executables, and the programs that the
# CLI tests labelled `threaded` start (walkerd with its threads, walkersim as its devices,
# walkerctl's Monte-Carlo workers, the control socket's test server).
add_custom_target(threaded_tests)
add_dependencies(threaded_tests ${WALKER_THREADED_TESTS} walkerd walkerctl walkersim
                 control_test_server)
