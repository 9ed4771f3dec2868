// util::LatencyHistogram: bucket edges, exact min/max/mean, percentiles against the exact
// nearest-rank percentiles of random data within the documented bound, merge, reset, bucket
// iteration, no allocation on record().
#include "walker/util/histogram.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include "alloc_counter.hpp"
#include "walker/util/rng.hpp"

namespace walker::util {
namespace {

using H = LatencyHistogram;

static_assert(std::is_trivially_copyable_v<H>, "the loop copies the histogram into a snapshot");

TEST(LatencyHistogram, EveryLinearBucketIsAtMostOneThirtySecondOfItsLowerEdgeWide) {
  EXPECT_EQ(H::bucketIndex(-5), H::kUnderflow);
  EXPECT_EQ(H::bucketIndex(0), H::kUnderflow);
  EXPECT_EQ(H::bucketIndex(1023), H::kUnderflow);
  EXPECT_EQ(H::bucketIndex(1024), 1u);
  EXPECT_EQ(H::bucketIndex(1055), 1u);  // first octave: 32 ns wide
  EXPECT_EQ(H::bucketIndex(1056), 2u);
  EXPECT_EQ(H::bucketIndex(2047), 32u);
  EXPECT_EQ(H::bucketIndex(2048), 33u);  // second octave: 64 ns wide
  EXPECT_EQ(H::bucketIndex(H::kHighestNs - 1), H::kOverflow - 1);
  EXPECT_EQ(H::bucketIndex(H::kHighestNs), H::kOverflow);
  EXPECT_EQ(H::bucketIndex(std::numeric_limits<std::int64_t>::max()), H::kOverflow);
  EXPECT_GE(H::kHighestNs, 1'000'000'000);  // the linear range reaches past 1 s
  for (std::size_t i = 1; i < H::kOverflow; ++i) {
    const std::int64_t lo = H::lowerEdge(i);
    const std::int64_t hi = H::upperEdge(i);
    ASSERT_EQ(H::bucketIndex(lo), i);
    ASSERT_EQ(H::bucketIndex(hi - 1), i);
    ASSERT_EQ(H::lowerEdge(i + 1), hi);  // contiguous
    ASSERT_LE(32 * (hi - lo), lo) << "bucket " << i;
  }
}

TEST(LatencyHistogram, CountMinMaxAndMeanAreExact) {
  H h;
  EXPECT_EQ(h.count(), 0u);
  EXPECT_EQ(h.min(), 0);
  EXPECT_EQ(h.max(), 0);
  EXPECT_EQ(h.mean(), 0.0);
  EXPECT_EQ(h.percentile(50), 0);
  for (const std::int64_t v : {12'345, 3, 1'000'000'007, -20, 77'777})
    h.record(v);
  EXPECT_EQ(h.count(), 5u);
  EXPECT_EQ(h.min(), -20);
  EXPECT_EQ(h.max(), 1'000'000'007);
  EXPECT_DOUBLE_EQ(h.mean(), (12'345.0 + 3.0 + 1'000'000'007.0 - 20.0 + 77'777.0) / 5.0);
  EXPECT_EQ(h.percentile(0), -20);
  EXPECT_EQ(h.percentile(100), 1'000'000'007);
}

/// The exact nearest-rank percentile, by the same rank formula the histogram documents.
std::int64_t exactPercentile(const std::vector<std::int64_t>& sorted, double p) {
  if (p == 0.0) return sorted.front();
  const double n = static_cast<double>(sorted.size());
  auto rank = static_cast<std::size_t>(std::ceil(p * n / 100.0));
  rank = std::clamp<std::size_t>(rank, 1, sorted.size());
  return sorted[rank - 1];
}

TEST(LatencyHistogram, PercentilesOfRandomDataAreWithinTheDocumentedBound) {
  Rng rng(20240611);
  for (const int n : {1, 7, 1000, 100'000}) {
    H h;
    std::vector<std::int64_t> values;
    for (int i = 0; i < n; ++i) {
      // Log-uniform from 1.1 µs to 1 s: every octave of the linear range gets samples.
      const double v = 1100.0 * std::pow(1e9 / 1100.0, rng.uniform());
      values.push_back(static_cast<std::int64_t>(v));
      h.record(values.back());
    }
    std::sort(values.begin(), values.end());
    double worst = 0.0;
    for (const double p : {0.0, 0.1, 1.0, 10.0, 25.0, 50.0, 75.0, 90.0, 99.0, 99.9, 99.99, 100.0}) {
      const std::int64_t exact = exactPercentile(values, p);
      const std::int64_t got = h.percentile(p);
      ASSERT_GE(got, exact) << "n " << n << " p " << p;  // never understates
      ASSERT_LT(static_cast<double>(got), static_cast<double>(exact) * (1.0 + 1.0 / 32.0))
          << "n " << n << " p " << p;
      worst = std::max(worst, static_cast<double>(got - exact) / static_cast<double>(exact));
    }
    EXPECT_EQ(h.percentile(0), values.front());
    EXPECT_EQ(h.percentile(100), values.back());
    RecordProperty("worst_relative_error_n" + std::to_string(n), std::to_string(worst));
  }
}

TEST(LatencyHistogram, UnderflowAndOverflowAreBoundedByTheExactExtremes) {
  H h;
  for (int i = 0; i < 10; ++i)
    h.record(100 + i);               // all below 1.024 µs
  EXPECT_EQ(h.percentile(50), 109);  // the bucket's edge 1024 capped at max()
  h.record(5'000'000'000);           // 5 s: overflow
  h.record(3'000'000'000);
  EXPECT_EQ(h.bucket(H::kOverflow).count, 2u);
  EXPECT_EQ(h.bucket(H::kUnderflow).count, 10u);
  EXPECT_EQ(h.percentile(50), H::kLowestNs);   // in the underflow bucket: its upper edge
  EXPECT_EQ(h.percentile(95), 5'000'000'000);  // in the overflow bucket: max()
  EXPECT_EQ(h.percentile(100), 5'000'000'000);
}

TEST(LatencyHistogram, MergeEqualsRecordingEverythingInOne) {
  Rng rng(7);
  H a, b, all;
  for (int i = 0; i < 5000; ++i) {
    const auto v = static_cast<std::int64_t>(rng.uniform(0.0, 2e6));
    (i % 3 == 0 ? a : b).record(v);
    all.record(v);
  }
  H merged = a;
  merged.merge(b);
  EXPECT_EQ(merged.count(), all.count());
  EXPECT_EQ(merged.min(), all.min());
  EXPECT_EQ(merged.max(), all.max());
  EXPECT_EQ(merged.mean(), all.mean());
  for (std::size_t i = 0; i < H::kBuckets; ++i)
    ASSERT_EQ(merged.bucket(i).count, all.bucket(i).count);
  H empty;
  empty.merge(a);  // into an empty one: min/max come from the other
  EXPECT_EQ(empty.min(), a.min());
  EXPECT_EQ(empty.max(), a.max());
  merged.reset();
  EXPECT_EQ(merged.count(), 0u);
  EXPECT_EQ(merged.max(), 0);
  EXPECT_EQ(merged.bucket(H::bucketIndex(all.max())).count, 0u);
}

TEST(LatencyHistogram, NonEmptyBucketsHoldEveryValueBetweenTheirEdges) {
  H h;
  const std::vector<std::int64_t> values = {-1, 900, 1024, 1500, 1500, 40'000, 2'000'000'000};
  for (const auto v : values)
    h.record(v);
  std::uint64_t total = 0;
  std::vector<H::Bucket> seen;
  h.forEachNonEmptyBucket([&](const H::Bucket& b) {
    total += b.count;
    seen.push_back(b);
  });
  EXPECT_EQ(total, values.size());
  ASSERT_EQ(seen.size(), 5u);  // underflow, 1024, 1500, 40000, overflow
  EXPECT_EQ(seen[0].count, 2u);
  EXPECT_EQ(seen[2].count, 2u);
  for (const auto v : values) {
    const auto it = std::find_if(seen.begin(), seen.end(), [&](const H::Bucket& b) {
      return b.lower_ns <= v && v < b.upper_ns;
    });
    EXPECT_NE(it, seen.end()) << v;
  }
}

TEST(LatencyHistogram, RecordAllocatesNothingAndACopyIsASnapshot) {
  H h;
  std::uint64_t count = 0;
  {
    test::AllocationCounter c;
    for (std::int64_t i = 0; i < 100'000; ++i)
      h.record(i * 997);
    count = c.count();
  }
  EXPECT_EQ(count, 0u);
  const H snapshot = h;
  h.record(1);
  EXPECT_EQ(snapshot.count(), 100'000u);
  EXPECT_EQ(h.count(), 100'001u);
}

TEST(LatencyHistogram, APercentileOutsideZeroToHundredIsRefusedByName) {
  H h;
  h.record(5000);
  EXPECT_THROW(static_cast<void>(h.percentile(-1)), std::invalid_argument);
  EXPECT_THROW(static_cast<void>(h.percentile(100.5)), std::invalid_argument);
  EXPECT_THROW(static_cast<void>(h.percentile(std::nan(""))), std::invalid_argument);
  try {
    static_cast<void>(h.percentile(250));
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("percentile must be in [0, 100], got 250"),
              std::string::npos);
  }
}

}  // namespace
}  // namespace walker::util
