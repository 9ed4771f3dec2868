#include "walker/predict/mutual_information.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace walker::predict {

namespace {

struct Range {
  double lo = 0.0;
  double width = 0.0;  // bin width; 0 when the series is unusable
};

Range rangeOf(std::span<const double> x, int bins) noexcept {
  if (x.empty()) return {};
  double lo = x[0];
  double hi = x[0];
  for (const double v : x) {
    if (!std::isfinite(v)) return {};
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  if (!(hi > lo)) return {};
  return {lo, (hi - lo) / bins};
}

std::uint32_t binOf(double v, const Range& r, int bins) noexcept {
  const auto b = static_cast<long>((v - r.lo) / r.width);
  return static_cast<std::uint32_t>(std::clamp(b, 0L, static_cast<long>(bins) - 1));
}

int checkedBins(int bins) noexcept {
  return std::clamp(bins, kMinBins, kMaxBins);
}

double plugInEntropy(std::span<const std::uint64_t> counts, double n) noexcept {
  double h = 0.0;
  for (const std::uint64_t c : counts) {
    if (c == 0) continue;
    const double p = static_cast<double>(c) / n;
    h -= p * std::log2(p);
  }
  return h;
}

}  // namespace

int binsForSamples(std::size_t n) noexcept {
  const auto b = static_cast<int>(std::floor(std::sqrt(static_cast<double>(n) / 5.0)));
  return std::clamp(b, 4, 64);
}

std::vector<std::uint32_t> binIndices(std::span<const double> x, int bins) {
  bins = checkedBins(bins);
  const Range r = rangeOf(x, bins);
  if (r.width == 0.0) return {};
  std::vector<std::uint32_t> out(x.size());
  for (std::size_t i = 0; i < x.size(); ++i)
    out[i] = binOf(x[i], r, bins);
  return out;
}

double entropyBits(std::span<const double> x, int bins) {
  bins = checkedBins(bins);
  const std::vector<std::uint32_t> b = binIndices(x, bins);
  if (b.empty()) return 0.0;
  std::vector<std::uint64_t> counts(static_cast<std::size_t>(bins), 0);
  for (const std::uint32_t i : b)
    ++counts[i];
  return plugInEntropy(counts, static_cast<double>(b.size()));
}

namespace {

/// I(bx[i], by[i + delay]) over the overlap, from precomputed bin indices.
double binnedMutualInformation(std::span<const std::uint32_t> bx, std::span<const std::uint32_t> by,
                               int bins, std::vector<std::uint64_t>& joint,
                               std::vector<std::uint64_t>& mx, std::vector<std::uint64_t>& my) {
  const std::size_t n = std::min(bx.size(), by.size());
  if (n < 2) return 0.0;
  const auto b = static_cast<std::size_t>(bins);
  std::fill(joint.begin(), joint.end(), 0);
  std::fill(mx.begin(), mx.end(), 0);
  std::fill(my.begin(), my.end(), 0);
  for (std::size_t i = 0; i < n; ++i) {
    ++joint[bx[i] * b + by[i]];
    ++mx[bx[i]];
    ++my[by[i]];
  }
  const double nn = static_cast<double>(n);
  // eq. 14: I = H(X) + H(Y) − H(X, Y); marginals of the overlap, not of the whole series.
  return std::max(0.0, plugInEntropy(mx, nn) + plugInEntropy(my, nn) - plugInEntropy(joint, nn));
}

}  // namespace

double mutualInformationBits(std::span<const double> x, std::span<const double> y, int bins) {
  const std::vector<double> curve = delayedMutualInformation(x, y, 0, bins);
  return curve.empty() ? 0.0 : curve[0];
}

std::vector<double> delayedMutualInformation(std::span<const double> x, std::span<const double> y,
                                             int max_delay, int bins) {
  bins = checkedBins(bins);
  max_delay = std::max(max_delay, 0);
  std::vector<double> curve(static_cast<std::size_t>(max_delay) + 1, 0.0);
  const std::size_t n = std::min(x.size(), y.size());
  const std::vector<std::uint32_t> bx = binIndices(x.first(n), bins);
  const std::vector<std::uint32_t> by = binIndices(y.first(n), bins);
  if (bx.empty() || by.empty()) return curve;  // a constant series shares no information
  const auto b = static_cast<std::size_t>(bins);
  std::vector<std::uint64_t> joint(b * b), mx(b), my(b);
  for (int tau = 0; tau <= max_delay; ++tau) {
    const auto t = static_cast<std::size_t>(tau);
    if (t + 2 > n) break;
    curve[t] = binnedMutualInformation(std::span(bx).first(n - t), std::span(by).subspan(t), bins,
                                       joint, mx, my);
  }
  return curve;
}

std::optional<int> firstLocalMinimum(std::span<const double> curve, int half_window,
                                     double min_drop) {
  half_window = std::max(half_window, 1);
  const auto n = static_cast<int>(curve.size());
  if (n < 3) return std::nullopt;
  const auto [lo, hi] = std::minmax_element(curve.begin(), curve.end());
  const double needed = std::max(min_drop, 0.0) * (*hi - *lo);
  double highest_before = curve[0];
  for (int t = 1; t + half_window < n; highest_before = std::max(highest_before, curve[t]), ++t) {
    if (!(curve[t] < curve[t - 1]) || highest_before - curve[t] < needed) continue;
    bool smallest = true;
    for (int u = std::max(0, t - half_window); u <= t + half_window && smallest; ++u)
      smallest = curve[t] <= curve[u];
    if (smallest) return t;
  }
  return std::nullopt;
}

std::vector<std::uint64_t> jointCodes(const std::vector<std::span<const double>>& coordinates,
                                      int bins) {
  bins = checkedBins(bins);
  if (coordinates.empty()) return {};
  // The code is a number in base `bins` with one digit per coordinate: it must fit in 64 bits.
  const double digits = static_cast<double>(coordinates.size()) * std::log2(bins);
  if (digits >= 63.0) return {};
  const std::size_t n = coordinates.front().size();
  std::vector<std::uint64_t> codes(n, 0);
  for (const auto& c : coordinates) {
    if (c.size() != n) return {};
    const std::vector<std::uint32_t> b = binIndices(c, bins);
    if (b.empty()) return {};
    for (std::size_t i = 0; i < n; ++i)
      codes[i] = codes[i] * static_cast<std::uint64_t>(bins) + b[i];
  }
  return codes;
}

double entropyOfCodesBits(std::vector<std::uint64_t>& codes) {
  if (codes.empty()) return 0.0;
  std::sort(codes.begin(), codes.end());
  const double n = static_cast<double>(codes.size());
  double h = 0.0;
  std::size_t run = 1;
  for (std::size_t i = 1; i <= codes.size(); ++i) {
    if (i < codes.size() && codes[i] == codes[i - 1]) {
      ++run;
      continue;
    }
    const double p = static_cast<double>(run) / n;
    h -= p * std::log2(p);
    run = 1;
  }
  return h;
}

double conditionalEntropyBits(std::span<const double> target,
                              const std::vector<std::span<const double>>& conditions, int bins) {
  constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::uint64_t> cond = jointCodes(conditions, bins);
  std::vector<std::span<const double>> all = conditions;
  all.push_back(target);
  std::vector<std::uint64_t> joint = jointCodes(all, bins);
  if (cond.empty() || joint.empty()) return kNan;
  // eq. 15: H(Y|X) = −Σ_x P(x) Σ_y P(y|x) log₂ P(y|x) = H(X, Y) − H(X).
  return std::max(0.0, entropyOfCodesBits(joint) - entropyOfCodesBits(cond));
}

}  // namespace walker::predict
