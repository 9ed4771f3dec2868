// walker-bench entry point: Google Benchmark's own flags (--benchmark_filter, --benchmark_format,
// --benchmark_repetitions, ...). Modules with inputs of their own read them from the environment
// or from flags they strip here before Google Benchmark sees the command line.
#include <benchmark/benchmark.h>

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
