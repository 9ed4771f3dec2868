# libFuzzer targets: tests/fuzz/fuzz_<name>.cpp → build-fuzz/bin/fuzz_<name> (docs/fuzzing.md).
# Configured alone (the top-level CMakeLists.txt returns after this file when WALKER_FUZZ=ON),
# so that a fresh `make test` compiles with clang only the sources the fuzzers reach, not the
# whole project a second time.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "WALKER_FUZZ needs clang's libFuzzer: configure with "
                      "-DCMAKE_CXX_COMPILER=clang++ (tools/fuzz.sh does)")
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)

# -fno-sanitize-recover: an undefined-behaviour report must stop the run (libFuzzer then saves
# the input), not scroll past. -gline-tables-only: file:line in the reports at a fraction of -g's
# compile time. Asserts stay on (no NDEBUG): they are invariants too.
set(WALKER_FUZZ_FLAGS -O1 -gline-tables-only -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)

# The product code the fuzzers reach, instrumented for coverage (fuzzer-no-link) and checked by
# ASan + UBSan. A static library: the linker takes only the objects a fuzzer needs.
set(WALKER_FUZZ_SOURCES
    src/lib/protocol/crc32.cpp
    src/lib/protocol/slcan.cpp
    src/lib/protocol/speed_datagram.cpp
    src/lib/protocol/wheel_frames.cpp
    src/lib/protocol/witmotion.cpp
    hal/hmac_sha256.cpp
    hal/io_result.cpp
    hal/process_info.cpp
    hal/serial_port.cpp
    hal/speed_datagram_filter.cpp
    hal/udp_socket.cpp
    src/lib/model/robot_model.cpp
    src/lib/model/robot_params.cpp
    src/lib/path/path.cpp
    src/lib/path/training_path.cpp
    src/lib/control/fall_trigger.cpp
    src/lib/control/force_limits.cpp
    src/lib/control/input_plausibility.cpp
    src/lib/control/mpc_controller.cpp
    src/lib/control/paced_reference.cpp
    src/lib/control/risk_tier.cpp
    src/lib/control/tracking_controller.cpp
    src/lib/predict/embedding.cpp
    src/lib/predict/fall_model.cpp
    src/lib/predict/imu_mounting.cpp
    src/lib/predict/mutual_information.cpp
    src/lib/predict/psr_baselines.cpp
    src/lib/predict/psr_evaluation.cpp
    src/lib/predict/psr_local_linear.cpp
    src/lib/predict/psr_predictor.cpp
    src/lib/qp/active_set_qp.cpp
    src/lib/sim/device_simulator.cpp
    src/lib/sim/incoordination.cpp
    src/lib/sim/patient.cpp
    src/lib/sim/plant.cpp
    src/lib/sim/recorded_imu.cpp
    src/lib/sim/sensors.cpp
    src/lib/sim/simulated_walker.cpp
    src/app/active_config.cpp
    src/app/config_reader.cpp
    src/app/config_table.cpp
    src/app/config_keys_active.cpp
    src/app/config_keys_daemon.cpp
    src/app/config_keys_hal.cpp
    src/app/config_keys_model.cpp
    src/app/config_keys_sim.cpp
    src/app/walker_config.cpp
    src/app/control_protocol.cpp
    src/app/fall_config.cpp
    src/app/hal_config.cpp
    src/app/psr_config.cpp
    src/app/fall_model_file.cpp
    src/app/ilc_store.cpp
    src/app/replace_file.cpp
    src/app/qp_json.cpp
    src/app/mcap_reader.cpp
    src/app/mcap_records.cpp
    src/app/mcap_recording.cpp)
list(TRANSFORM WALKER_FUZZ_SOURCES PREPEND ${PROJECT_SOURCE_DIR}/)
add_library(walker_fuzz_code STATIC ${WALKER_FUZZ_SOURCES})
target_include_directories(walker_fuzz_code PUBLIC ${PROJECT_SOURCE_DIR}/include
                                                   ${PROJECT_SOURCE_DIR}/hal/include
                                                   ${PROJECT_SOURCE_DIR}/src/app/include)
target_compile_definitions(walker_fuzz_code PUBLIC EIGEN_MPL2_ONLY)
target_link_libraries(walker_fuzz_code PUBLIC Eigen3::Eigen tomlplusplus::tomlplusplus
                                              nlohmann_json::nlohmann_json ZLIB::ZLIB
                                              PkgConfig::SODIUM PkgConfig::ZSTD)
target_compile_options(walker_fuzz_code PRIVATE -fsanitize=fuzzer-no-link,address,undefined
                                                ${WALKER_FUZZ_FLAGS})

file(GLOB WALKER_FUZZERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(fuzz_source ${WALKER_FUZZERS})
  get_filename_component(fuzz_name ${fuzz_source} NAME_WE)
  add_executable(${fuzz_name} ${fuzz_source})
  target_link_libraries(${fuzz_name} PRIVATE walker_fuzz_code)
  walker_target_defaults(${fuzz_name})
  target_compile_options(${fuzz_name} PRIVATE -fsanitize=fuzzer,address,undefined
                                              ${WALKER_FUZZ_FLAGS})
  target_link_options(${fuzz_name} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
