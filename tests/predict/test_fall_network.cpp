// The streaming fall network (LSTM 1 → LSTM 2 → attention ring → FC → softmax) against an
// independent double-precision reference of the same equations, and its real-time properties.
#include <gtest/gtest.h>

#include <memory>

#include "alloc_counter.hpp"
#include "fall_fixtures.hpp"
#include "walker/predict/fall_ensemble.hpp"
#include "walker/predict/fall_network.hpp"

namespace walker::predict {
namespace {

std::vector<std::vector<double>> randomInputs(std::size_t n, std::uint64_t seed) {
  util::Rng rng(seed);
  std::vector<std::vector<double>> xs(n, std::vector<double>(kFallInputs));
  for (auto& x : xs)
    for (std::size_t i = 0; i < x.size(); ++i)
      x[i] = (i == 2 ? 9.8 : 0.0) + 4.0 * rng.normal();
  return xs;
}

ShippedFallNetwork::Input normalised(const FallModel& m, const std::vector<double>& x) {
  ShippedFallNetwork::Input in;
  for (int i = 0; i < kFallInputs; ++i)
    in(i) = static_cast<float>((x[i] - m.mean[i]) / m.std[i]);
  return in;
}

TEST(FallNetwork, StreamingStepsEqualTheDoubleReferencePastTheRingWrap) {
  const FallModel model = testing::randomModel(7);
  ASSERT_EQ(model.validate(), "");
  auto net = std::make_unique<ShippedFallNetwork>(model.networkWeights());
  // 4 windows long: the attention ring fills, wraps and overwrites its oldest slot three times.
  const auto xs = randomInputs(4 * kFallWindow + 3, 11);
  const auto ref = testing::referenceProbabilities(model, xs);
  double worst = 0.0;
  for (std::size_t t = 0; t < xs.size(); ++t)
    worst = std::max(worst, std::abs(net->step(normalised(model, xs[t])) - ref[t]));
  EXPECT_LT(worst, 1e-5);
}

TEST(FallNetwork, ResetReturnsToTheStartOfSequenceState) {
  const FallModel model = testing::randomModel(8);
  auto a = std::make_unique<ShippedFallNetwork>(model.networkWeights());
  auto b = std::make_unique<ShippedFallNetwork>(model.networkWeights());
  const auto xs = randomInputs(60, 12);
  for (const auto& x : xs)
    a->step(normalised(model, x));
  a->reset();
  EXPECT_EQ(a->probability(), 0.0F);
  for (const auto& x : xs)
    EXPECT_EQ(a->step(normalised(model, x)), b->step(normalised(model, x)));
}

TEST(FallNetwork, AStepAllocatesNothing) {
  const FallModel model = testing::randomModel(9);
  auto net = std::make_unique<ShippedFallNetwork>(model.networkWeights());
  const ShippedFallNetwork::Input x = ShippedFallNetwork::Input::Constant(0.3F);
  walker::test::AllocationCounter counter;
  float sink = 0.0F;
  for (int i = 0; i < 200; ++i)
    sink += net->step(x);
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(FallNetwork, SaturatingInputsGiveAProbabilityInsideZeroOne) {
  FallModel model = testing::randomModel(10, 2.0);
  auto net = std::make_unique<ShippedFallNetwork>(model.networkWeights());
  for (int i = 0; i < 100; ++i) {
    const float p = net->step(ShippedFallNetwork::Input::Constant(i % 2 ? 1e4F : -1e4F));
    ASSERT_TRUE(p >= 0.0F && p <= 1.0F) << p;
  }
}

TEST(FallNetworkWeights, AssignRefusesABlockOfTheWrongSize) {
  ShippedFallNetwork::Weights w;
  std::vector<float> flat(ShippedFallNetwork::Weights::kCount - 1, 0.0F);
  EXPECT_NE(w.assign(flat).find("ensemble needs"), std::string::npos) << w.assign(flat);
  FallMemberNetwork::Weights one;
  std::vector<float> short_one(FallMemberNetwork::Weights::kCount - 1, 0.0F);
  EXPECT_NE(one.assign(short_one).find("the network needs"), std::string::npos);
}

TEST(FallNetworkWeights, RowMajorBlocksLandInTheirMatrices) {
  using Net = FallNetwork<kFallInputs, 32, 32, 32, 25>;
  std::vector<float> flat(Net::Weights::kCount);
  for (std::size_t i = 0; i < flat.size(); ++i)
    flat[i] = static_cast<float>(i);
  Net::Weights w;
  ASSERT_EQ(w.assign(flat), "");
  EXPECT_EQ(w.lstm1.w_ih(0, 1), 1.0F);                // row 0, column 1 is the second value
  EXPECT_EQ(w.lstm1.w_ih(1, 0), float(kFallInputs));  // row 1 starts after one row
  EXPECT_EQ(w.fc_b(1), float(flat.size() - 1));       // the last value is the last fc bias
}

// Issue 21's shapes, whatever this build ships: a convolutional front end (PyTorch's
// weight[c][i][k] order, causal, zero before the start) and an ensemble of three.
using ConvNet = FallNetwork<kFallInputs, 8, 8, 8, 5, 6, 3>;
constexpr testing::NetShape kConvShape{kFallInputs, 8, 8, 8, 5, 6, 3};

std::vector<float> randomWeights(std::size_t n, std::uint64_t seed) {
  util::Rng rng(seed);
  std::vector<float> w(n);
  for (auto& v : w)
    v = static_cast<float>(rng.uniform(-0.4, 0.4));
  return w;
}

std::vector<std::vector<double>> normalisedInputs(std::size_t n, std::uint64_t seed) {
  util::Rng rng(seed);
  std::vector<std::vector<double>> xs(n, std::vector<double>(kFallInputs));
  for (auto& x : xs)
    for (auto& v : x)
      v = rng.normal();
  return xs;
}

ShippedFallNetwork::Input asInput(const std::vector<double>& x) {
  ShippedFallNetwork::Input in;
  for (int i = 0; i < kFallInputs; ++i)
    in(i) = static_cast<float>(x[i]);
  return in;
}

/// The largest |P − reference| over a sequence streamed through `net`.
template <typename Net>
double worstAgainst(Net& net, const std::vector<std::vector<double>>& xs,
                    const std::vector<double>& ref) {
  double worst = 0.0;
  for (std::size_t t = 0; t < xs.size(); ++t)
    worst = std::max(worst, std::abs(net.step(asInput(xs[t])) - ref[t]));
  return worst;
}

TEST(FallNetwork, AConvolutionalFrontEndEqualsTheDoubleReference) {
  const auto flat = randomWeights(ConvNet::Weights::kCount, 21);
  ConvNet::Weights w;
  ASSERT_EQ(w.assign(flat), "");
  EXPECT_EQ(w.conv.taps[2](0, 1), flat[1 * 3 + 2]);  // c 0, i 1, k 2
  auto net = std::make_unique<ConvNet>(w);
  const auto xs = normalisedInputs(40, 22);
  const auto ref = testing::referenceEnsemble(flat, kConvShape, 1, xs);
  EXPECT_LT(worstAgainst(*net, xs, ref), 1e-5);
  net->reset();  // the ring is zero again: the same sequence gives the same outputs
  for (std::size_t t = 0; t < 5; ++t)
    EXPECT_NEAR(net->step(asInput(xs[t])), ref[t], 1e-5);
}

TEST(FallEnsemble, ThreeMembersSumTheirLogOddsInTheDoubleReference) {
  using Ensemble = FallEnsemble<3, ConvNet>;
  const auto flat = randomWeights(Ensemble::Weights::kCount, 23);
  Ensemble::Weights w;
  ASSERT_EQ(w.assign(flat), "");
  auto e = std::make_unique<Ensemble>(w);
  const auto xs = normalisedInputs(30, 24);
  const auto ref = testing::referenceEnsemble(flat, kConvShape, 3, xs);
  EXPECT_LT(worstAgainst(*e, xs, ref), 1e-5);
  walker::test::AllocationCounter counter;
  for (int i = 0; i < 100; ++i)
    e->step(asInput(xs[static_cast<std::size_t>(i) % xs.size()]));
  EXPECT_EQ(counter.count(), 0u);
}

TEST(FallEnsemble, OneMemberIsTheNetworkBitForBit) {
  using Net = FallNetwork<kFallInputs, 8, 8, 8, 5>;
  const auto flat = randomWeights(Net::Weights::kCount, 25);
  Net::Weights nw;
  ASSERT_EQ(nw.assign(flat), "");
  FallEnsemble<1, Net>::Weights ew;
  ASSERT_EQ(ew.assign(flat), "");
  auto net = std::make_unique<Net>(nw);
  auto one = std::make_unique<FallEnsemble<1, Net>>(ew);
  for (const auto& x : normalisedInputs(30, 26))
    ASSERT_EQ(net->step(asInput(x)), one->step(asInput(x)));
}

}  // namespace
}  // namespace walker::predict
