// The active-set QP solver on the MPC's own QPs: warm vs cold along a closed-loop sequence
// (with and without velocity noise), the heavily constrained cold instance, and the replay
// of any recorded sequence (`walker-bench --qp-sequence DIR`, files from `--dump-qp DIR`).
// Every figure is per solve: median and p99 over the sequence, in µs.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "bench_support.hpp"
#include "controller_harness.hpp"
#include "walker/app/qp_json.hpp"
#include "walker/qp/active_set_qp.hpp"

namespace walker::bench {

namespace {

using Clock = std::chrono::steady_clock;

/// Closed loop on the ellipse, mass +20 %, r₀ doubled; camera velocity noise σ from the first
/// arg (‰ m/s: 2 = the default sensor, 5 and 20 = the disturbances); the second arg
/// is log₁₀ of the velocity weight D (4 = the default; 6 makes the controller react to the
/// noise hard enough to hit the force-rate bounds: many active-set changes). Cycles 5–15 s.
void BM_QpClosedLoop(benchmark::State& state) {
  const double sigma = static_cast<double>(state.range(0)) * 1e-3;
  const double weight = std::pow(10.0, static_cast<double>(state.range(1)));
  std::vector<std::string> o = mismatchOverrides();
  o.push_back("sim.sensors.camera_velocity_noise_mps=" + std::to_string(sigma));
  o.push_back("mpc.velocity_weight=[" + std::to_string(weight) + ", " + std::to_string(weight) +
              ", " + std::to_string(weight) + "]");
  for (auto _ : state) {
    const LoopTimes t = timeClosedLoop(o, 15.0, 5.0);
    state.SetIterationTime(t.warm.mean() * 1e-6);
    state.counters["n"] = t.n;
    state.counters["m"] = t.m;
    state.counters["solves"] = static_cast<double>(t.warm.us.size());
    report(state, "warm_", t.warm);
    report(state, "cold_", t.cold);
    state.counters["warm_iter"] = t.warm_iterations;
    state.counters["cold_iter"] = t.cold_iterations;
    state.counters["max_warm_iter"] = t.max_warm_iterations;
    state.counters["active_mean"] = t.mean_active;
    state.counters["active_max"] = t.max_active;
    state.counters["failures"] = static_cast<double>(t.failures);
  }
}
BENCHMARK(BM_QpClosedLoop)
    ->Args({2, 4})
    ->Args({5, 4})
    ->Args({20, 4})
    ->Args({2, 6})
    ->Args({5, 6})
    ->Args({20, 6})
    ->Iterations(1)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);

/// Copies, from the first second of a braking start (1 m/s down to the path's 0.25 m/s, the
/// paper's start at the default pace), the QP with the most active bounds (the first cycle:
/// every force step at its rate limit) or, with `by_bounds` false, the most active
/// constraints of any kind (a few cycles later: the force limits bind along the horizon).
struct HeavyInstance final : control::MpcQpObserver {
  void onQp(const qp::QpView& p, std::span<const qp::ActiveConstraint>, const qp::QpResult& r,
            const qp::ConstVectorMap&) override {
    if (r.status != qp::QpStatus::kOptimal) return;
    int b = 0;
    for (const qp::ActiveConstraint& e : solver_view->workingSet())
      b += e.index < p.n ? 1 : 0;
    const int key = by_bounds ? b : r.active;
    if (key <= best) return;
    best = key;
    bounds = b;
    qp = app::qpFromJson(app::qpToJson(p));
  }
  bool by_bounds = true;
  const qp::WalkerQp* solver_view = nullptr;
  int best = -1;
  int bounds = -1;
  app::JsonQp qp;
};

HeavyInstance heavyInstance(bool by_bounds) {
  MpcRig rig({"sim.initial_velocity=[0.0, 1.0, 0.0]", "sim.plant.mass_scale=1.2",
              "sim.plant.cog_offset_scale=2.0"});
  HeavyInstance h;
  h.by_bounds = by_bounds;
  h.solver_view = &rig.mpc.solver();
  rig.mpc.setQpObserver(&h);
  test::runController(rig.walker, rig.mpc, *rig.path, rig.config.loop.rate_hz, 1.0);
  return h;
}

/// Arg 1: the instance with the most active bounds; arg 0: the most active constraints.
void BM_QpColdHeavilyConstrained(benchmark::State& state) {
  const HeavyInstance h = heavyInstance(state.range(0) != 0);
  auto solver = std::make_unique<qp::WalkerQp>();
  qp::QpOptions o;
  o.warm_start = false;
  Samples s;
  qp::QpResult r;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    r = solver->solve(h.qp.view(), o);
    const double us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
    s.add(us);
    state.SetIterationTime(us * 1e-6);
  }
  state.counters["n"] = h.qp.n;
  state.counters["m"] = h.qp.m;
  state.counters["active"] = r.active;
  state.counters["active_bounds"] = h.bounds;
  state.counters["iterations"] = r.iterations;
  state.counters["optimal"] = r.status == qp::QpStatus::kOptimal ? 1 : 0;
  report(state, "", s);
}
BENCHMARK(BM_QpColdHeavilyConstrained)
    ->Arg(1)
    ->Arg(0)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);

/// `--qp-sequence DIR`: every *.json of DIR in name order, solved in sequence; warm starts
/// from the file's "working_set" (the controller's own warm start) when it has one, else from
/// the previous solve's final set.
void BM_QpSequenceReplay(benchmark::State& state, const std::vector<app::JsonQp>* qps, bool warm) {
  auto solver = std::make_unique<qp::WalkerQp>();
  qp::QpOptions o;
  o.warm_start = warm;
  o.max_iterations = 1000;
  Samples s;
  double iterations = 0.0;
  long not_optimal = 0;
  for (auto _ : state) {
    solver->clearWarmStart();
    double total = 0.0;
    for (const app::JsonQp& q : *qps) {
      if (warm && !q.working_set.empty()) solver->setWarmStart(q.working_set);
      const auto t0 = Clock::now();
      const qp::QpResult r = solver->solve(q.view(), o);
      const double us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
      s.add(us);
      total += us;
      iterations += r.iterations;
      not_optimal += r.status == qp::QpStatus::kOptimal ? 0 : 1;
    }
    state.SetIterationTime(total * 1e-6 / static_cast<double>(qps->size()));
  }
  state.counters["qps"] = static_cast<double>(qps->size());
  state.counters["n"] = qps->front().n;
  state.counters["m"] = qps->front().m;
  state.counters["iter_mean"] = iterations / static_cast<double>(s.us.size());
  state.counters["not_optimal"] = static_cast<double>(not_optimal);
  report(state, "", s);
}

}  // namespace

/// Called by main.cpp when --qp-sequence DIR was given.
void registerQpSequence(const std::string& dir) {
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".json") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  static std::vector<app::JsonQp> qps;
  for (const auto& f : files)
    qps.push_back(app::qpFromJson(app::loadJsonFile(f)));
  if (qps.empty()) throw app::QpJsonError(dir + ": no *.json QP files");
  for (const bool warm : {true, false})
    benchmark::RegisterBenchmark(warm ? "BM_QpSequenceReplay/warm" : "BM_QpSequenceReplay/cold",
                                 BM_QpSequenceReplay, &qps, warm)
        ->Iterations(3)
        ->UseManualTime()
        ->Unit(benchmark::kMicrosecond);
}

}  // namespace walker::bench
