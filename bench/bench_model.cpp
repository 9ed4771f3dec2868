// The robot model and the simulated plant: costs of the building blocks every controller uses.
#include <benchmark/benchmark.h>

#include "walker/model/robot_model.hpp"
#include "walker/sim/simulated_walker.hpp"

namespace {

const walker::model::RobotModel kModel{walker::model::RobotParams{}};

void BM_ModelReferenceInput(benchmark::State& state) {
  walker::Vec3 xi(0.3, -0.2, 0.1);
  const walker::Vec3 acc(0.01, 0.02, 0.0);
  double theta = 0.3;
  for (auto _ : state) {
    benchmark::DoNotOptimize(kModel.referenceInput(xi, acc, theta));
    theta += 1e-6;
  }
}
BENCHMARK(BM_ModelReferenceInput);

void BM_ModelDiscretise(benchmark::State& state) {
  const walker::Vec3 xi(0.3, -0.2, 0.1);
  double theta = 0.3;
  for (auto _ : state) {
    benchmark::DoNotOptimize(kModel.discretise(xi, theta, 0.01));
    theta += 1e-6;
  }
}
BENCHMARK(BM_ModelDiscretise);

/// One control period (10 ms) of the whole simulated walker: 20 RK4 plant steps, the patient,
/// 4 IMU samples, camera and IR.
void BM_SimulatedWalkerPeriod(benchmark::State& state) {
  walker::sim::SimulatedWalker w(walker::sim::SimParams{});
  walker::msg::ImuSample s;
  for (auto _ : state) {
    w.advanceTo(w.nowNs() + 10'000'000);
    while (w.popImu(s))
      benchmark::DoNotOptimize(s);
  }
}
BENCHMARK(BM_SimulatedWalkerPeriod);

}  // namespace
