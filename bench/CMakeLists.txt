# walker-bench: every bench/*.cpp in one Google Benchmark executable (build/bin/walker-bench).
# Run `build/bin/walker-bench --benchmark_filter=...`; each benchmark reports its own counters
# (medians and p99 via --benchmark_repetitions and the custom counters of each module).
file(GLOB WALKER_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(walker-bench ${WALKER_BENCH_SOURCES})
target_link_libraries(walker-bench PRIVATE walker_app benchmark::benchmark)
walker_target_defaults(walker-bench)
