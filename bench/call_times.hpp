#pragma once
// Per-call latency percentiles for benchmarks of real-time steps. Google Benchmark reports the
// mean per iteration; a control loop cares about the tail, so each benchmark times every call on
// its own and publishes the median, p99 and maximum as counters (p50_us, p99_us, max_us). The
// clock read (~20 ns) is included in each sample. Storage is reserved up front, so timing adds
// no allocation to the loop it measures.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <vector>

namespace walker::bench {

class CallTimes {
 public:
  explicit CallTimes(std::size_t capacity = std::size_t{1} << 20) { ns_.reserve(capacity); }

  template <typename F>
  void time(F&& f) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    const auto t1 = std::chrono::steady_clock::now();
    if (ns_.size() < ns_.capacity())
      ns_.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
  }

  void report(benchmark::State& state) {
    if (ns_.empty()) return;
    std::sort(ns_.begin(), ns_.end());
    state.counters["p50_us"] = at(0.50);
    state.counters["p99_us"] = at(0.99);
    state.counters["max_us"] = at(1.0);
  }

 private:
  double at(double q) const {
    return ns_[static_cast<std::size_t>(q * static_cast<double>(ns_.size() - 1))] * 1e-3;
  }
  std::vector<double> ns_;
};

}  // namespace walker::bench
