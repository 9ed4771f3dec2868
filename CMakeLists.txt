cmake_minimum_required(VERSION 3.25)
project(walkerd VERSION 0.1.0 DESCRIPTION "Fall-preventing controller of an omnidirectional walker"
        LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)
include(WalkerWarnings)

# The libFuzzer targets (tests/fuzz, docs/fuzzing.md) are a tree of their own, built by clang in
# build-fuzz (tools/fuzz.sh): only the decoders and loaders they fuzz, nothing else of the project.
option(WALKER_FUZZ "Build only the libFuzzer targets of tests/fuzz (needs clang)" OFF)
if(WALKER_FUZZ)
  add_subdirectory(tests/fuzz)
  return()
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(Threads REQUIRED)
# SisFall .tar.xz archives (libarchive); CRC-32 of the speed datagram and the files (zlib).
find_package(LibArchive REQUIRED)
find_package(ZLIB REQUIRED)

# Pure algorithms: model, predictors, controllers, codecs, simulator. No I/O, no clocks.
add_subdirectory(src/lib)
# Everything that touches a device, socket or clock.
add_subdirectory(hal)
# Application glue shared by the executables: config files, telemetry files, CLI helpers.
add_subdirectory(src/app)
add_subdirectory(src/walkerctl)
# The daemon: the real-time loop, its non-real-time side, control socket, systemd.
add_subdirectory(src/walkerd)
# walkerd's loop for simulated hours with injected faults (make soak).
add_subdirectory(src/soak)
# The simulated walker behind the real wire protocols (pseudo-terminals, UDP).
add_subdirectory(src/walkersim)
add_subdirectory(bench)

enable_testing()
add_subdirectory(tests)

# Install rules and the Debian package (make package).
include(WalkerPackage)
