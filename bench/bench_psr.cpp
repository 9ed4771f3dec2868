// The PSR velocity predictor (SPEC §2 step 4): the real-time push + predict of three axes over
// the MPC horizon with a 4 s history at 100 Hz, direct and iterated; and the off-line τ/k
// estimate of the re-estimation thread. Data: the simulated patient (ellipse, seed 1).
#include <benchmark/benchmark.h>

#include <array>
#include <vector>

#include "call_times.hpp"
#include "walker/app/scenario.hpp"
#include "walker/app/walker_config.hpp"
#include "walker/predict/embedding.hpp"
#include "walker/predict/psr_velocity_predictor.hpp"

namespace {

using walker::Vec3;
namespace predict = walker::predict;

struct Recording {
  std::vector<Vec3> rate, velocity;
};

const Recording& walk() {
  static const Recording r = [] {
    const std::string config = std::string(WALKER_SOURCE_DIR) + "/config/walkerd.toml";
    const walker::app::WalkerConfig c = walker::app::loadConfig(config);
    Recording rec;
    walker::app::runScenario(c, config, "ellipse", "tracking", 40.0, "", nullptr,
                             [&](const walker::cycle::CycleOutput& out, const auto&) {
                               rec.rate.push_back(out.record.imu_gyro_world);
                               rec.velocity.push_back(out.record.patient_velocity_measured);
                             });
    return rec;
  }();
  return r;
}

/// One control cycle: push the newest sample of the three axes, predict N_p = 30 steps.
void BM_PsrPushPredict3Axes(benchmark::State& state) {
  const Recording& rec = walk();
  predict::PsrOptions o;  // 4 s at 100 Hz, K = 20
  o.fit.method =
      state.range(1) == 0 ? predict::PsrMultiStep::kDirect : predict::PsrMultiStep::kIterated;
  const int k = static_cast<int>(state.range(0));
  predict::PsrParameters params;
  params.axes = {predict::PsrEmbedding{27, k}, predict::PsrEmbedding{27, k},
                 predict::PsrEmbedding{24, k}};
  params.valid = {true, true, true};
  auto p = std::make_unique<predict::PsrVelocityPredictor<400>>(o, params);
  std::size_t i = 0;
  for (; i < 400; ++i)
    p->push(rec.rate[i], rec.velocity[i]);
  std::array<Vec3, 30> horizon{};
  walker::bench::CallTimes lat;
  for (auto _ : state) {
    lat.time([&] {
      p->push(rec.rate[i], rec.velocity[i]);
      benchmark::DoNotOptimize(p->predict(horizon));
    });
    benchmark::ClobberMemory();
    if (++i == rec.rate.size()) i = 400;
  }
  lat.report(state);
  state.SetLabel(o.fit.method == predict::PsrMultiStep::kDirect ? "direct" : "iterated");
}
BENCHMARK(BM_PsrPushPredict3Axes)
    ->ArgNames({"k", "iterated"})
    ->Args({2, 0})
    ->Args({4, 0})
    ->Args({6, 0})
    ->Args({4, 1})
    ->Unit(benchmark::kMicrosecond);

/// The re-estimation thread's work for one axis: τ and k on a 20 s window at 100 Hz.
void BM_PsrEstimateEmbedding20s(benchmark::State& state) {
  const Recording& rec = walk();
  std::vector<double> x, y;
  for (std::size_t i = 1000; i < 3000; ++i) {
    x.push_back(rec.rate[i].x());
    y.push_back(rec.velocity[i].x());
  }
  for (auto _ : state)
    benchmark::DoNotOptimize(predict::estimateEmbedding(x, y, {}));
}
BENCHMARK(BM_PsrEstimateEmbedding20s)->Unit(benchmark::kMillisecond);

}  // namespace
