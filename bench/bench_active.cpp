// Active training (issue 7): the real-time cost of one ACTIVE cycle (walking-velocity filter +
// SARSA decision + eq. 10) beside the TRACK controller's, in one run, and what happens between
// repetitions (the η̂ Q-filter and the atomic save of the learning file).
//
// Per-call latency percentiles are counters (p50_us, p99_us, max_us) from timing every call;
// run with --benchmark_repetitions=N for medians across runs.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <numbers>
#include <vector>

#include "call_times.hpp"
#include "walker/app/ilc_store.hpp"
#include "walker/control/ilc_controller.hpp"
#include "walker/control/tracking_controller.hpp"
#include "walker/path/training_path.hpp"

namespace {

using walker::Vec3;
using walker::Vec4;
namespace control = walker::control;

const walker::model::RobotModel kModel{walker::model::RobotParams{}};
const walker::path::TrainingPath kPath(walker::Vec2(2.0, 2.0), walker::Vec2(1.0, 1.0), 0.5,
                                       std::numbers::pi / 4);

control::ControllerInput input(int i) {
  control::ControllerInput in;
  in.t_s = 0.01 * (i % 2000);
  in.desired = kPath.at(in.t_s);
  in.pose = in.desired.pose + Vec3(0.01 * std::sin(0.1 * i), 0.005, 0.001);
  in.velocity = in.desired.velocity + Vec3(0.002, -0.003, 0.0);
  in.patient_velocity = in.desired.velocity + Vec3(0.1 * std::sin(0.3 * i), 0.05, 0.0);
  return in;
}

/// Times every call of `step` and publishes p50/p99/max as counters (call_times.hpp).
template <typename Step>
void timeEachCall(benchmark::State& state, Step&& step) {
  walker::bench::CallTimes times;
  int i = 0;
  for (auto _ : state)
    times.time([&] { step(i++); });
  times.report(state);
}

void BM_ActiveCycleIlc(benchmark::State& state) {
  control::ActiveTrainingParams p;
  auto ctrl = std::make_unique<control::IlcController>(kModel, p, control::ForceLimits{});
  ctrl->reset(Vec4::Zero());
  timeEachCall(state, [&](int i) {
    if (i % 2000 == 0) ctrl->reset(Vec4::Zero());
    benchmark::DoNotOptimize(ctrl->update(input(i)));
  });
}
BENCHMARK(BM_ActiveCycleIlc);

void BM_TrackCycleTracking(benchmark::State& state) {
  control::TrackingController ctrl(kModel, {}, {});
  timeEachCall(state, [&](int i) { benchmark::DoNotOptimize(ctrl.update(input(i))); });
}
BENCHMARK(BM_TrackCycleTracking);

void BM_VelocityDecision(benchmark::State& state) {
  control::VelocityDecision d(control::VelocityDecisionParams{}, 1);
  int i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(d.decide(Vec3(0.5 + 0.03 * std::sin(0.01 * i), 0.3, 0.0)));
    ++i;
  }
}
BENCHMARK(BM_VelocityDecision);

void BM_WalkingVelocityFilter(benchmark::State& state) {
  control::WalkingVelocityFilter f(105);
  int i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.update(Vec3::Constant(0.001 * i), Vec3::Constant(0.5)));
    ++i;
  }
}
BENCHMARK(BM_WalkingVelocityFilter);

/// Between repetitions: η̂_k through the Q-filter into the memory (2000 samples, 20 s at 100 Hz).
void BM_IlcFinishRepetition(benchmark::State& state) {
  control::ActiveTrainingParams p;
  auto ctrl = std::make_unique<control::IlcController>(kModel, p, control::ForceLimits{});
  ctrl->reset(Vec4::Zero());
  ctrl->update(input(0));
  for (auto _ : state) {
    benchmark::DoNotOptimize(ctrl->finishRepetition());
  }
}
BENCHMARK(BM_IlcFinishRepetition);

/// Between repetitions: the learning file written, fsync'ed and renamed (this machine's disk).
void BM_LearningFileSave(benchmark::State& state) {
  auto learning = std::make_unique<control::ActiveLearning>();
  learning->samples = 2000;
  const auto id = walker::app::learningIdentity(kPath, 2000, 0.01);
  const std::string file =
      (std::filesystem::temp_directory_path() / "walker_bench_learning.ilc").string();
  timeEachCall(state, [&](int) { walker::app::saveLearning(file, *learning, id); });
  std::remove(file.c_str());
}
BENCHMARK(BM_LearningFileSave)->Iterations(200);

}  // namespace
