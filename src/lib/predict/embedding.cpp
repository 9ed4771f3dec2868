#include "walker/predict/embedding.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "walker/predict/mutual_information.hpp"

namespace walker::predict {

std::string EmbeddingOptions::validate() const {
  std::ostringstream s;
  if (max_delay < 1 || max_delay > 100000) {
    s << "max_delay must be in [1, 100000] samples, got " << max_delay;
  } else if (max_dimension < 1 || max_dimension > 16) {
    s << "max_dimension must be in [1, 16], got " << max_dimension;
  } else if (mi_bins != 0 && (mi_bins < kMinBins || mi_bins > kMaxBins)) {
    s << "mi_bins must be 0 (rule) or in [" << kMinBins << ", " << kMaxBins << "], got " << mi_bins;
  } else if (minimum_half_window < 1 || minimum_half_window > 100) {
    s << "minimum_half_window must be in [1, 100] samples, got " << minimum_half_window;
  } else if (!(minimum_drop >= 0.0 && minimum_drop < 1.0)) {
    s << "minimum_drop must be in [0, 1), got " << minimum_drop;
  } else if (entropy_bins < 2 || entropy_bins > 64) {
    s << "entropy_bins must be in [2, 64], got " << entropy_bins;
  } else if (!(entropy_epsilon > 0.0 && entropy_epsilon < 1.0)) {
    s << "entropy_epsilon must be in (0, 1), got " << entropy_epsilon;
  }
  return s.str();
}

std::vector<double> conditionalEntropyCurve(std::span<const double> x, std::span<const double> y,
                                            int delay, int max_k, int bins) {
  const bool univariate = x.empty();
  const std::size_t n = univariate ? y.size() : std::min(x.size(), y.size());
  const auto tau = static_cast<std::size_t>(std::max(delay, 1));
  const auto kmax = static_cast<std::size_t>(std::max(max_k, 1));
  std::vector<double> curve;
  // Common samples for every k: the oldest coordinate of v⁽ᵏᵐᵃˣ⁾ and the target must exist.
  const std::size_t first = (kmax - 1) * tau;
  if (n < first + tau + 2) return curve;
  const std::size_t count = n - tau - first;
  const std::span<const double> target = y.subspan(first + tau, count);
  std::vector<std::span<const double>> conditions;
  for (std::size_t k = 1; k <= kmax; ++k) {
    const std::size_t lag = (k - 1) * tau;  // coordinate y_{n−(k−1)τ}
    conditions.push_back(y.subspan(first - lag, count));
    if (!univariate) conditions.push_back(x.subspan(first - lag, count));
    curve.push_back(conditionalEntropyBits(target, conditions, bins));
  }
  return curve;
}

EmbeddingEstimate estimateEmbedding(std::span<const double> x, std::span<const double> y,
                                    const EmbeddingOptions& o) {
  EmbeddingEstimate e;
  const bool univariate = x.empty();
  const std::size_t n = univariate ? y.size() : std::min(x.size(), y.size());
  if (n < static_cast<std::size_t>(kMinEmbeddingSamples)) {
    e.reason = "not enough information: " + std::to_string(n) + " samples, need at least " +
               std::to_string(kMinEmbeddingSamples);
    return e;
  }
  y = y.first(n);
  if (!univariate) x = x.first(n);
  if (binIndices(y, 2).empty()) {
    e.reason = "not enough information: the predicted series is constant or not finite";
    return e;
  }
  if (!univariate && binIndices(x, 2).empty()) {
    e.reason = "not enough information: the companion series is constant or not finite";
    return e;
  }

  // τ: first minimum of I(x_n; y_{n+τ}) (eq. 12–14); the auto-MI of y when univariate.
  e.mi_bins = o.mi_bins > 0 ? o.mi_bins : binsForSamples(n);
  const int max_delay = std::min(o.max_delay, static_cast<int>(n / 4));
  e.mutual_information = delayedMutualInformation(univariate ? y : x, y, max_delay, e.mi_bins);
  const std::optional<int> tau =
      firstLocalMinimum(e.mutual_information, o.minimum_half_window, o.minimum_drop);
  if (!tau) {
    e.reason = "not enough information: the mutual information has no first minimum up to " +
               std::to_string(max_delay) + " samples";
    return e;
  }

  // k: eq. 15 on the largest dimension range the series supports (the gain of k needs k + 1).
  int kmax = o.max_dimension + 1;
  while (kmax > 1 && static_cast<std::size_t>(kmax + 1) * static_cast<std::size_t>(*tau) * 2 > n)
    --kmax;
  e.conditional_entropy = conditionalEntropyCurve(univariate ? std::span<const double>{} : x, y,
                                                  *tau, kmax, o.entropy_bins);
  const std::size_t first = static_cast<std::size_t>(kmax - 1) * static_cast<std::size_t>(*tau);
  const double h_y = entropyBits(y.subspan(first + static_cast<std::size_t>(*tau)), o.entropy_bins);
  if (e.conditional_entropy.size() < 2 || !(h_y > 0.0)) {
    e.reason = "not enough information: the series is too short for delay " + std::to_string(*tau) +
               " to compare embedding dimensions";
    return e;
  }
  int k = static_cast<int>(e.conditional_entropy.size());  // every coordinate still helped
  for (std::size_t i = 0; i + 1 < e.conditional_entropy.size(); ++i) {
    const double gain = e.conditional_entropy[i] - e.conditional_entropy[i + 1];
    if (!std::isfinite(gain) || gain < o.entropy_epsilon * h_y) {
      k = static_cast<int>(i) + 1;
      break;
    }
  }
  e.embedding = {*tau, std::min(k, o.max_dimension)};
  e.status = EmbeddingStatus::kOk;
  return e;
}

}  // namespace walker::predict
