#pragma once
// Per-call latency percentiles for benchmarks of real-time steps. Google Benchmark reports the
// mean per iteration; a control loop cares about the tail, so each benchmark times every call on
// its own and publishes the median, p99 and maximum as counters (p50_us, p99_us, max_us). The
// clock read (~20 ns) is included in each sample.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstddef>
#include <string>
#include <vector>

namespace walker::bench {

/// Timing samples in µs.
struct Samples {
  std::vector<double> us;
  void add(double microseconds) { us.push_back(microseconds); }
  double percentile(double p) const;  // nearest rank, p in [0, 100]
  double mean() const;
};

/// Publishes `prefix`p50_us, p99_us and max_us of `s` as counters.
void report(benchmark::State& state, const std::string& prefix, const Samples& s);

/// Times calls into Samples whose storage is reserved up front, so timing adds no allocation
/// to the loop it measures (samples past the capacity are dropped).
class CallTimes {
 public:
  explicit CallTimes(std::size_t capacity = std::size_t{1} << 20) { samples_.us.reserve(capacity); }

  template <typename F>
  void time(F&& f) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    const auto t1 = std::chrono::steady_clock::now();
    if (samples_.us.size() < samples_.us.capacity())
      samples_.add(std::chrono::duration<double, std::micro>(t1 - t0).count());
  }

  void report(benchmark::State& state) const { bench::report(state, "", samples_); }

 private:
  Samples samples_;
};

}  // namespace walker::bench
