// The fall predictor's per-sample cost (issues 4 and 14: one step of both LSTM layers +
// attention + output, median ≤ 3 µs and p99 ≤ 6 µs for 2×32 on the project machine; issue 21:
// the shipped network — an ensemble — median ≤ 20 µs, p99 ≤ 40 µs). Besides Google
// Benchmark's mean time per iteration, each benchmark times every step on its own and reports the
// median and p99 of those times (counters p50_us, p99_us, max_us; call_times.hpp): a control loop
// cares about the tail, not the mean.
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <vector>

#include "call_times.hpp"
#include "walker/predict/fall_ensemble.hpp"
#include "walker/predict/fall_model.hpp"
#include "walker/predict/fall_network.hpp"
#include "walker/predict/fall_predictor.hpp"
#include "walker/util/rng.hpp"

namespace {

using walker::predict::FallNetwork;

template <typename Weights>
Weights randomWeights(std::uint64_t seed) {
  std::vector<float> flat(Weights::kCount);
  walker::util::Rng rng(seed);
  for (auto& w : flat)
    w = static_cast<float>(rng.uniform(-0.3, 0.3));
  Weights w;
  w.assign(flat);
  return w;
}

using StepTimes = walker::bench::CallTimes;

/// One step of a network: issue 14's sizes, the network this build ships (fall_model.hpp's
/// sizes: members × one network), and the issue-21 candidates beside it (ensembles of the 2×32
/// network, a convolutional front end).
template <typename Net>
void BM_Network(benchmark::State& state) {
  auto net = std::make_unique<Net>(randomWeights<typename Net::Weights>(4));
  typename Net::Input x = Net::Input::Constant(0.1F);
  StepTimes times;
  float phase = 0.0F;
  for (auto _ : state) {
    x(0) = std::sin(phase += 0.1F);
    times.time([&] { benchmark::DoNotOptimize(net->step(x)); });
  }
  times.report(state);
}
template <int H>
using Plain = FallNetwork<walker::predict::kFallInputs, H, H, H, 25>;
using Member32 = Plain<32>;
BENCHMARK(BM_Network<Member32>)->Name("BM_FallNetworkStep/2x32");
BENCHMARK(BM_Network<Plain<48>>)->Name("BM_FallNetworkStep/2x48");
BENCHMARK(BM_Network<Plain<64>>)->Name("BM_FallNetworkStep/2x64");
BENCHMARK(BM_Network<walker::predict::ShippedFallNetwork>)->Name("BM_FallNetworkStep/shipped");
BENCHMARK(BM_Network<walker::predict::FallEnsemble<2, Member32>>)
    ->Name("BM_FallNetworkStep/2x32x2members");
BENCHMARK(BM_Network<walker::predict::FallEnsemble<4, Member32>>)
    ->Name("BM_FallNetworkStep/2x32x4members");
BENCHMARK(BM_Network<FallNetwork<walker::predict::kFallInputs, 48, 48, 48, 25, 32, 5>>)
    ->Name("BM_FallNetworkStep/conv32k5+2x48");

/// The two LSTM layers alone (the reference point: 1.35 µs for 2×32 in plain Eigen).
template <int H>
void BM_LstmLayersStep(benchmark::State& state) {
  using Net = FallNetwork<walker::predict::kFallInputs, H, H, H, 25>;
  const auto w = randomWeights<typename Net::Weights>(2);
  auto l1 = std::make_unique<walker::predict::LstmLayer<walker::predict::kFallInputs, H>>(w.lstm1);
  auto l2 = std::make_unique<walker::predict::LstmLayer<H, H>>(w.lstm2);
  Eigen::Matrix<float, walker::predict::kFallInputs, 1> x =
      Eigen::Matrix<float, walker::predict::kFallInputs, 1>::Constant(0.1F);
  StepTimes times;
  float phase = 0.0F;
  for (auto _ : state) {
    x(0) = std::sin(phase += 0.1F);
    times.time([&] { benchmark::DoNotOptimize(l2->step(l1->step(x)).data()); });
  }
  times.report(state);
}
BENCHMARK(BM_LstmLayersStep<32>)->Name("BM_LstmLayersStep/2x32");
BENCHMARK(BM_LstmLayersStep<64>)->Name("BM_LstmLayersStep/2x64");

/// The input channels of one model step (issue 14's feature set 1: norms, jerk, tilt).
void BM_FallFeaturesStep(benchmark::State& state) {
  walker::predict::FallFeatures f(50.0);
  walker::predict::FallFeatures::Raw x;
  x << 0.1, 0.2, 9.81, 0.0, 0.1, 0.0;
  StepTimes times;
  double phase = 0.0;
  for (auto _ : state) {
    x(0) = std::sin(phase += 0.1);
    times.time([&] { benchmark::DoNotOptimize(f.step(x).data()); });
  }
  times.report(state);
}
BENCHMARK(BM_FallFeaturesStep);

/// What the loop pays per IMU sample at 400 Hz: mounting, checks, resampling, and on every 8th
/// sample a model step and the alarm.
void BM_FallPredictorPush400Hz(benchmark::State& state) {
  walker::predict::FallModel model;
  std::vector<float> flat(walker::predict::ShippedFallNetwork::Weights::kCount);
  walker::util::Rng rng(3);
  for (auto& w : flat)
    w = static_cast<float>(rng.uniform(-0.3, 0.3));
  model.weights = flat;
  auto p = std::make_unique<walker::predict::FallPredictor>(model,
                                                            walker::predict::FallPredictorConfig{});
  walker::msg::ImuSample s;
  s.accel_mps2 = walker::Vec3(0.1, 0.2, 9.81);
  StepTimes times;
  for (auto _ : state) {
    s.t_ns += 2'500'000;
    s.gyro_rps.x() = std::sin(1e-9 * static_cast<double>(s.t_ns));
    times.time([&] { benchmark::DoNotOptimize(p->push(s)); });
  }
  times.report(state);
}
BENCHMARK(BM_FallPredictorPush400Hz);

}  // namespace
