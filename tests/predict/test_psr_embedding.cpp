// τ from the first mutual-information minimum, k from the conditional entropy (eq. 12–16).
#include "walker/predict/embedding.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "test_series.hpp"
#include "walker/util/rng.hpp"

namespace walker::predict {
namespace {

TEST(PsrEmbedding, LorenzDelayAndDimensionAreFoundFor16To64Bins) {
  // Acceptance: τ at 0.16–0.18 time units (16–18 samples of dt = 0.01), k = 3 ± 1.
  const std::vector<double> x = test::lorenzX(10000);
  for (const int bins : {16, 32, 64}) {
    EmbeddingOptions o;
    o.mi_bins = bins;
    const EmbeddingEstimate e = estimateEmbedding({}, x, o);
    ASSERT_TRUE(e.ok()) << e.reason;
    RecordProperty("tau_" + std::to_string(bins), e.embedding.delay);
    RecordProperty("k_" + std::to_string(bins), e.embedding.dimension);
    EXPECT_GE(e.embedding.delay, 16) << bins;
    EXPECT_LE(e.embedding.delay, 18) << bins;
    EXPECT_GE(e.embedding.dimension, 2) << bins;
    EXPECT_LE(e.embedding.dimension, 4) << bins;
  }
}

TEST(PsrEmbedding, TheDefaultBinRuleGivesTheSameLorenzResult) {
  const EmbeddingEstimate e = estimateEmbedding({}, test::lorenzX(10000), {});
  ASSERT_TRUE(e.ok()) << e.reason;
  EXPECT_EQ(e.mi_bins, 44);
  EXPECT_GE(e.embedding.delay, 16);
  EXPECT_LE(e.embedding.delay, 18);
  EXPECT_EQ(e.embedding.dimension, 3);
}

TEST(PsrEmbedding, ConditionalEntropyNeverRisesWithTheDimension) {
  // Conditioning on more coordinates cannot increase the plug-in H(Y|v) on common samples;
  // the criterion relies on that, and on the gain shrinking once the state is determined.
  const std::vector<double> x = test::henonX(20000);
  const std::vector<double> h = conditionalEntropyCurve({}, x, 1, 5, 4);
  ASSERT_EQ(h.size(), 5u);
  for (std::size_t k = 1; k < h.size(); ++k)
    EXPECT_LE(h[k], h[k - 1] + 1e-12) << k;
  EXPECT_GT(h[0] - h[1], 0.1);  // x_{n−1} matters for x_{n+1} (the map is 2-D)
}

TEST(PsrEmbedding, ConstantSeriesIsNotEnoughInformation) {
  const std::vector<double> c(3000, 0.25);
  std::vector<double> v;
  for (int i = 0; i < 3000; ++i)
    v.push_back(std::sin(0.05 * i));
  const EmbeddingEstimate e = estimateEmbedding(v, c, {});
  EXPECT_FALSE(e.ok());
  EXPECT_NE(e.reason.find("not enough information"), std::string::npos) << e.reason;
  EXPECT_NE(e.reason.find("constant"), std::string::npos) << e.reason;
  const EmbeddingEstimate f = estimateEmbedding(c, v, {});
  EXPECT_FALSE(f.ok());
  EXPECT_NE(f.reason.find("companion"), std::string::npos) << f.reason;
}

TEST(PsrEmbedding, TooShortSeriesIsNotEnoughInformation) {
  const std::vector<double> x = test::lorenzX(40);
  const EmbeddingEstimate e = estimateEmbedding({}, x, {});
  EXPECT_FALSE(e.ok());
  EXPECT_NE(e.reason.find("not enough information: 40 samples"), std::string::npos) << e.reason;
  const EmbeddingEstimate empty = estimateEmbedding({}, {}, {});
  EXPECT_FALSE(empty.ok());
}

TEST(PsrEmbedding, NonFiniteSamplesAreNotEnoughInformationNotNan) {
  std::vector<double> x = test::lorenzX(3000);
  x[100] = std::nan("");
  const EmbeddingEstimate e = estimateEmbedding({}, x, {});
  EXPECT_FALSE(e.ok());
  EXPECT_NE(e.reason.find("not finite"), std::string::npos) << e.reason;
}

TEST(PsrEmbedding, ACurveWithoutMinimumInTheSearchedDelaysIsNotEnoughInformation) {
  // A slow ramp: its auto-MI only falls within a short search range.
  std::vector<double> x;
  util::Rng rng(2);
  for (int i = 0; i < 4000; ++i)
    x.push_back(std::sin(1e-4 * i) + 1e-6 * rng.normal());
  EmbeddingOptions o;
  o.max_delay = 10;
  const EmbeddingEstimate e = estimateEmbedding({}, x, o);
  EXPECT_FALSE(e.ok());
  EXPECT_NE(e.reason.find("no first minimum"), std::string::npos) << e.reason;
}

TEST(PsrEmbedding, OptionsAreValidatedByName) {
  EmbeddingOptions o;
  EXPECT_TRUE(o.validate().empty());
  o.entropy_epsilon = 0.0;
  EXPECT_NE(o.validate().find("entropy_epsilon"), std::string::npos);
  o = {};
  o.max_dimension = 0;
  EXPECT_NE(o.validate().find("max_dimension"), std::string::npos);
  o = {};
  o.mi_bins = 1;
  EXPECT_NE(o.validate().find("mi_bins"), std::string::npos);
}

}  // namespace
}  // namespace walker::predict
