#pragma once
// The q-quantile of a sample, interpolated linearly between order statistics (the "linear"
// method of numpy.quantile): q = 0.5 is the median, the mean of the middle two for an even
// count. For reports of measured figures (fall-predictor lead times, Monte-Carlo leads), not for
// the real-time path: it sorts a copy.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace walker::util {

/// NaN for an empty sample; q is clamped to [0, 1].
inline double quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const double pos = std::clamp(q, 0.0, 1.0) * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  const double f = pos - static_cast<double>(lo);
  // (1 − f)·a + f·b: exactly a at f = 0, exactly (a + b)/2 at f = 1/2.
  return (1.0 - f) * v[lo] + f * v[hi];
}

}  // namespace walker::util
