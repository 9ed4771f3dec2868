// The MPC per control cycle: reference horizon + QP build (Ψ, Θ, H, g, rows) + solve + warm
// shift, timed inside the closed loop on the simulated walker; and how the QP grows with the
// horizons (N_c ∈ {5, 10, 20, 40} × N_p ∈ {15, 30, 60}, N_c ≤ N_p).
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "bench_support.hpp"

namespace walker::bench {

namespace {

void BM_MpcUpdateClosedLoop(benchmark::State& state) {
  const double sigma = static_cast<double>(state.range(0)) * 1e-3;
  std::vector<std::string> o = mismatchOverrides();
  o.push_back("sim.sensors.camera_velocity_noise_mps=" + std::to_string(sigma));
  for (auto _ : state) {
    const LoopTimes t = timeClosedLoop(o, 15.0, 5.0);
    state.SetIterationTime(t.update.mean() * 1e-6);
    state.counters["n"] = t.n;
    state.counters["m"] = t.m;
    state.counters["cycles"] = static_cast<double>(t.update.us.size());
    report(state, "", t.update);
    state.counters["failures"] = static_cast<double>(t.failures);
  }
}
BENCHMARK(BM_MpcUpdateClosedLoop)
    ->Arg(2)
    ->Arg(5)
    ->Arg(20)
    ->Iterations(1)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);

void BM_MpcGrowth(benchmark::State& state) {
  const int nc = static_cast<int>(state.range(0));
  const int np = static_cast<int>(state.range(1));
  std::vector<std::string> o = mismatchOverrides();
  o.push_back("mpc.control_horizon=" + std::to_string(nc));
  o.push_back("mpc.prediction_horizon=" + std::to_string(np));
  for (auto _ : state) {
    const LoopTimes t = timeClosedLoop(o, 10.0, 5.0);
    state.SetIterationTime(t.update.mean() * 1e-6);
    state.counters["n"] = t.n;
    state.counters["m"] = t.m;
    state.counters["update_p50_us"] = t.update.percentile(50);
    state.counters["update_p99_us"] = t.update.percentile(99);
    state.counters["warm_p50_us"] = t.warm.percentile(50);
    state.counters["warm_p99_us"] = t.warm.percentile(99);
    state.counters["cold_p50_us"] = t.cold.percentile(50);
    state.counters["warm_iter"] = t.warm_iterations;
    state.counters["failures"] = static_cast<double>(t.failures);
  }
}
BENCHMARK(BM_MpcGrowth)
    ->Apply([](benchmark::internal::Benchmark* b) {
      for (const int np : {15, 30, 60})
        for (const int nc : {5, 10, 20, 40})
          if (nc <= np) b->Args({nc, np});  // N_c > N_p has no meaning (paper: N_p > N_c)
    })
    ->Iterations(1)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);

}  // namespace

}  // namespace walker::bench
