// The real-time building blocks (docs/daemon.md, "Real-time set-up and measurement"): what one
// SpscQueue push + pop and one LatencyHistogram::record cost on the loop's path.
//
// Both take a few nanoseconds, less than a clock read (~20 ns), so a timing sample is a batch
// of kBatch operations and the counters are per operation: p50_ns and p99_ns over the batches.
// A pass also runs producer and consumer on two threads and counts items per second, which is
// what the loop and its telemetry thread pay for the cache lines they share.
#include <benchmark/benchmark.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <thread>
#include <vector>

#include "call_times.hpp"
#include "walker/util/histogram.hpp"
#include "walker/util/rng.hpp"
#include "walker/util/spsc_queue.hpp"

namespace {

using namespace walker;

constexpr int kBatch = 64;

/// An event the loop might hand over: a cycle's timing and status (32 bytes).
struct CycleEvent {
  std::uint64_t cycle = 0;
  std::int64_t wake_late_ns = 0;
  std::int64_t compute_ns = 0;
  std::uint32_t status = 0;
  std::uint32_t mode = 0;
};

/// Publishes Samples (µs per batch) as nanoseconds per operation.
void reportPerOperation(benchmark::State& state, const bench::Samples& batches) {
  const double scale = 1000.0 / kBatch;
  state.counters["p50_ns"] = batches.percentile(50) * scale;
  state.counters["p99_ns"] = batches.percentile(99) * scale;
  state.counters["max_ns"] = batches.percentile(100) * scale;
}

void BM_SpscQueuePushPop(benchmark::State& state) {
  util::SpscQueue<CycleEvent, 1024> q;
  bench::Samples batches;
  batches.us.reserve(1 << 20);
  CycleEvent e;
  CycleEvent out;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < kBatch; ++i) {
      ++e.cycle;
      benchmark::DoNotOptimize(q.tryPush(e));
      benchmark::DoNotOptimize(q.tryPop(out));
    }
    const auto t1 = std::chrono::steady_clock::now();
    if (batches.us.size() < batches.us.capacity())
      batches.add(std::chrono::duration<double, std::micro>(t1 - t0).count());
  }
  state.SetItemsProcessed(state.iterations() * kBatch);
  reportPerOperation(state, batches);
}
BENCHMARK(BM_SpscQueuePushPop);

/// Producer on this thread, consumer on another: items handed over per second when the
/// producer is faster (it retries a refused push, counting the refusals). On a loaded machine
/// the number measures the scheduler as much as the queue; compare runs on the same machine.
void BM_SpscQueueAcrossThreads(benchmark::State& state) {
  util::SpscQueue<CycleEvent, 1024> q;
  std::atomic<bool> stop{false};
  std::thread consumer([&] {
    CycleEvent out;
    while (!stop.load(std::memory_order_relaxed))
      benchmark::DoNotOptimize(q.tryPop(out));
    while (q.tryPop(out)) {
    }
  });
  CycleEvent e;
  std::uint64_t refused = 0;
  for (auto _ : state) {
    for (int i = 0; i < kBatch; ++i) {
      ++e.cycle;
      while (!q.tryPush(e))
        ++refused;
    }
  }
  stop = true;
  consumer.join();
  state.SetItemsProcessed(state.iterations() * kBatch);
  state.counters["refused_per_push"] =
      static_cast<double>(refused) / static_cast<double>(state.iterations() * kBatch);
}
BENCHMARK(BM_SpscQueueAcrossThreads)->UseRealTime();

void BM_HistogramRecord(benchmark::State& state) {
  // Latencies from 2 µs to 5 ms, log-uniform: every octave's index arithmetic is exercised.
  util::Rng rng(11);
  std::vector<std::int64_t> values(4096);
  for (auto& v : values)
    v = static_cast<std::int64_t>(2000.0 * std::pow(2500.0, rng.uniform()));
  util::LatencyHistogram h;
  bench::Samples batches;
  batches.us.reserve(1 << 20);
  std::size_t next = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < kBatch; ++i) {
      h.record(values[next]);
      next = (next + 1) % values.size();
    }
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(h);
    if (batches.us.size() < batches.us.capacity())
      batches.add(std::chrono::duration<double, std::micro>(t1 - t0).count());
  }
  state.SetItemsProcessed(state.iterations() * kBatch);
  reportPerOperation(state, batches);
}
BENCHMARK(BM_HistogramRecord);

}  // namespace
