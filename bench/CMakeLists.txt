# walker-bench: every bench/*.cpp in one Google Benchmark executable (build/bin/walker-bench).
# Run `build/bin/walker-bench --benchmark_filter=...`; each benchmark reports its own counters
# (medians and p99 via --benchmark_repetitions and the custom counters of each module).
file(GLOB WALKER_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(walker-bench ${WALKER_BENCH_SOURCES})
target_link_libraries(walker-bench PRIVATE walker_app walker_controller_harness benchmark::benchmark
                                           walker_cycle_replay walker_daemon)
target_compile_definitions(walker-bench PRIVATE WALKER_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
walker_target_defaults(walker-bench)

# The fall-network step in libtorch beside the Eigen one (bench/torch/): off by default, so the
# normal build never needs libtorch. cmake -DWALKER_WITH_LIBTORCH=ON (Debian: libtorch-dev).
option(WALKER_WITH_LIBTORCH "walker-bench: also time the fall-network step in libtorch" OFF)
if(WALKER_WITH_LIBTORCH)
  find_package(Torch REQUIRED)
  target_sources(walker-bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/torch/bench_fall_torch.cpp)
  target_link_libraries(walker-bench PRIVATE ${TORCH_LIBRARIES})
endif()
