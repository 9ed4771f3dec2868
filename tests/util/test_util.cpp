// Utilities: deterministic RNG, ring buffer, angle wrapping.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "walker/util/angle.hpp"
#include "walker/util/ring_buffer.hpp"
#include "walker/util/rng.hpp"

namespace walker::util {
namespace {

TEST(Rng, IsReproducibleAndIndependentOfTheStandardLibrary) {
  Rng a(123), b(123);
  for (int i = 0; i < 1000; ++i)
    ASSERT_EQ(a.next(), b.next());
  // xoshiro256** seeded by splitmix64 from 0: a known first output (the generator is ours,
  // so this value holds on any platform).
  Rng z(0);
  EXPECT_EQ(z.next(), 11091344671253066420ULL);
}

TEST(Rng, NormalHasUnitVarianceAndUniformStaysInRange) {
  Rng r(5);
  double sum = 0, sum2 = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double x = r.normal();
    sum += x;
    sum2 += x * x;
    const double u = r.uniform(2.0, 3.0);
    ASSERT_GE(u, 2.0);
    ASSERT_LT(u, 3.0);
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sum2 / n, 1.0, 0.01);
}

TEST(RingBuffer, DropsTheOldestWhenFullAndCountsIt) {
  RingBuffer<int, 3> b;
  for (int i = 1; i <= 5; ++i)
    b.push(i);
  EXPECT_EQ(b.size(), 3u);
  EXPECT_EQ(b.overwritten(), 2u);
  EXPECT_EQ(b[0], 3);
  EXPECT_EQ(b.newest(), 5);
  int v = 0;
  ASSERT_TRUE(b.pop(v));
  EXPECT_EQ(v, 3);
  b.clear();
  EXPECT_FALSE(b.pop(v));
}

TEST(WrapAngle, MapsIntoMinusPiToPi) {
  constexpr double pi = std::numbers::pi;
  EXPECT_NEAR(wrapAngle(2 * pi + 0.3), 0.3, 1e-12);
  EXPECT_NEAR(wrapAngle(-2 * pi - 0.3), -0.3, 1e-12);
  EXPECT_NEAR(wrapAngle(pi), pi, 1e-12);
  EXPECT_NEAR(wrapAngle(-pi), pi, 1e-12);
  EXPECT_NEAR(wrapAngle(7 * pi / 2), -pi / 2, 1e-12);
}

}  // namespace
}  // namespace walker::util
