// walker-bench entry point: Google Benchmark's own flags (--benchmark_filter, --benchmark_format,
// --benchmark_repetitions, ...). Modules with inputs of their own read them from the environment
// or from flags they strip here before Google Benchmark sees the command line:
//   --qp-sequence DIR   replay the QPs of DIR (written by `walkerctl scenario --dump-qp DIR`)
#include <benchmark/benchmark.h>

#include <cstring>
#include <exception>
#include <iostream>
#include <string>

namespace walker::bench {
void registerQpSequence(const std::string& dir);
}

int main(int argc, char** argv) {
  std::string qp_sequence;
  int out = 1;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--qp-sequence") == 0 && i + 1 < argc) {
      qp_sequence = argv[++i];
    } else if (std::strncmp(argv[i], "--qp-sequence=", 14) == 0) {
      qp_sequence = argv[i] + 14;
    } else {
      argv[out++] = argv[i];
    }
  }
  argc = out;
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  if (!qp_sequence.empty()) {
    try {
      walker::bench::registerQpSequence(qp_sequence);
    } catch (const std::exception& e) {
      std::cerr << "walker-bench: --qp-sequence: " << e.what() << "\n";
      return 2;
    }
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
