// Histogram entropy / mutual information / conditional entropy (paper 000 eq. 12–15).
#include "walker/predict/mutual_information.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "test_series.hpp"
#include "walker/util/rng.hpp"

namespace walker::predict {
namespace {

TEST(MutualInformation, BinRuleKeepsFiveSamplesPerJointCellWithinFourToSixtyFour) {
  EXPECT_EQ(binsForSamples(0), 4);
  EXPECT_EQ(binsForSamples(80), 4);
  EXPECT_EQ(binsForSamples(2000), 20);
  EXPECT_EQ(binsForSamples(20000), 63);
  EXPECT_EQ(binsForSamples(1000000), 64);
}

TEST(MutualInformation, EntropyOfEquallyFilledBinsIsLogTwoOfTheBins) {
  std::vector<double> x;
  for (int i = 0; i < 1600; ++i)
    x.push_back(i % 16);
  EXPECT_NEAR(entropyBits(x, 16), 4.0, 1e-12);
  EXPECT_NEAR(entropyBits(x, 2), 1.0, 1e-12);
}

TEST(MutualInformation, ConstantOrNonFiniteSeriesCarryNoInformationAndNoNan) {
  const std::vector<double> c(500, 3.0);
  std::vector<double> v;
  for (int i = 0; i < 500; ++i)
    v.push_back(std::sin(0.1 * i));
  EXPECT_TRUE(binIndices(c, 16).empty());
  EXPECT_EQ(entropyBits(c, 16), 0.0);
  EXPECT_EQ(mutualInformationBits(c, v, 16), 0.0);
  EXPECT_EQ(mutualInformationBits(v, c, 16), 0.0);
  std::vector<double> bad = v;
  bad[10] = std::nan("");
  EXPECT_EQ(mutualInformationBits(bad, v, 16), 0.0);
  for (const double i : delayedMutualInformation(c, v, 20, 16))
    EXPECT_EQ(i, 0.0);
  EXPECT_TRUE(std::isnan(conditionalEntropyBits(v, {c}, 4)));
}

TEST(MutualInformation, IdenticalSeriesShareAllTheirEntropyIndependentOnesAlmostNone) {
  util::Rng rng(7);
  std::vector<double> a, b;
  for (int i = 0; i < 50000; ++i) {
    a.push_back(rng.normal());
    b.push_back(rng.normal());
  }
  EXPECT_NEAR(mutualInformationBits(a, a, 16), entropyBits(a, 16), 1e-12);
  // Plug-in bias of independent series ≈ (B−1)² / (2 N ln 2) = 0.003 bits.
  EXPECT_LT(mutualInformationBits(a, b, 16), 0.01);
  EXPECT_NEAR(mutualInformationBits(a, b, 16), mutualInformationBits(b, a, 16), 1e-12);
}

TEST(MutualInformation, GaussianPairMatchesTheAnalyticValue) {
  // I = −½ log₂(1 − ρ²) for a bivariate normal; ρ = 0.8 gives 0.737 bits.
  util::Rng rng(11);
  std::vector<double> x, y;
  const double rho = 0.8;
  for (int i = 0; i < 200000; ++i) {
    const double u = rng.normal();
    const double w = rng.normal();
    x.push_back(u);
    y.push_back(rho * u + std::sqrt(1 - rho * rho) * w);
  }
  const double exact = -0.5 * std::log2(1 - rho * rho);
  EXPECT_NEAR(mutualInformationBits(x, y, 64), exact, 0.05);
}

TEST(MutualInformation, DelayedCurveStartsAtTheUndelayedValue) {
  const std::vector<double> x = test::lorenzX(5000);
  const std::vector<double> i = delayedMutualInformation(x, x, 30, 32);
  ASSERT_EQ(i.size(), 31u);
  EXPECT_NEAR(i[0], entropyBits(x, 32), 1e-12);
  EXPECT_LT(i[10], i[0]);
}

TEST(MutualInformation, FirstLocalMinimumSkipsShallowNoiseDips) {
  // Rises from τ = 0 with a 1 % dip at τ = 1, then falls to a real valley at τ = 6.
  const std::vector<double> c{1.0, 0.99, 1.1, 1.2, 1.0, 0.7, 0.5, 0.6, 0.9, 1.0, 1.1};
  EXPECT_EQ(firstLocalMinimum(c, 1, 0.0), 1);
  EXPECT_EQ(firstLocalMinimum(c, 1, 0.1), 6);
  EXPECT_EQ(firstLocalMinimum(std::vector<double>{3, 2, 1, 0.5}, 1, 0.1), std::nullopt);
}

TEST(MutualInformation, LorenzFirstMinimumLiesAt016To018TimeUnitsFor16To64Bins) {
  // SPEC §5 acceptance: Lorenz x, σ=10, ρ=28, β=8/3, dt = 0.01, RK4, 100 time units.
  const std::vector<double> x = test::lorenzX(10000);
  for (const int bins : {16, 24, 32, 48, 64}) {
    const std::vector<double> curve = delayedMutualInformation(x, x, 60, bins);
    for (const int window : {1, 2}) {  // textbook ±1 and the default ±2
      const std::optional<int> tau = firstLocalMinimum(curve, window, 0.1);
      ASSERT_TRUE(tau.has_value()) << bins;
      RecordProperty("tau_bins_" + std::to_string(bins) + "_w" + std::to_string(window), *tau);
      EXPECT_GE(*tau, 16) << bins << " bins";
      EXPECT_LE(*tau, 18) << bins << " bins";
    }
  }
}

TEST(MutualInformation, ConditionalEntropyOfADeterminedTargetIsZero) {
  util::Rng rng(3);
  std::vector<double> x, y, noise;
  for (int i = 0; i < 5000; ++i) {
    x.push_back(rng.uniform());
    y.push_back(2.0 * x.back());  // a function of x on the same partition
    noise.push_back(rng.uniform());
  }
  EXPECT_NEAR(conditionalEntropyBits(y, {x}, 8), 0.0, 1e-12);
  // Independent target: conditioning leaves (almost) all of H(Y) = 3 bits.
  EXPECT_NEAR(conditionalEntropyBits(noise, {x}, 8), entropyBits(noise, 8), 0.02);
}

TEST(MutualInformation, JointCodesThatWouldOverflowAreRefused) {
  const std::vector<double> v{0.0, 1.0, 2.0, 3.0};
  std::vector<std::span<const double>> many(16, std::span<const double>(v));
  EXPECT_TRUE(jointCodes(many, 64).empty());  // 16 × 6 bits = 96 bits
  EXPECT_EQ(jointCodes(many, 4).size(), 4u);  // 32 bits
}

}  // namespace
}  // namespace walker::predict
