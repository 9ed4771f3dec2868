#pragma once
// Phase-space reconstruction parameters of one axis (paper 000 §2.2, SPEC §5): the delay τ from
// the first minimum of the delayed mutual information (eq. 12–14) and the embedding dimension
// k from the conditional entropy (eq. 15), for the delay vectors of eq. 16.
//
// Delay vector at sample n (eq. 16, written newest first — the same vectors as the paper's
// forward form):
//     v_n = [y_n, y_{n−τ}, …, y_{n−(k−1)τ},  x_n, x_{n−τ}, …, x_{n−(k−1)τ}]
// with y the series to predict (patient velocity along the axis) and x its companion (IMU
// angular rate about the axis). The univariate case (x and y the same series) drops the x half.
//
// Criterion for k (eq. 15): the target is the next delay coordinate, Y = y_{n+τ}; k is the
// smallest dimension whose extra coordinate gains little, H(Y|v⁽ᵏ⁾) − H(Y|v⁽ᵏ⁺¹⁾) < ε·H(Y). The
// plug-in conditional entropy keeps falling as the cells get sparse, so the estimator uses a
// coarse partition (entropy_bins per coordinate, default 4) and a gain relative to H(Y); ε is
// the paper's "very small quantity", made scale-free. All k are compared on the same samples.
//
// Off the real-time path (run-time sizes, allocation); the real-time predictor only receives
// the resulting PsrEmbedding.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace walker::predict {

/// τ (samples) and k of one axis.
struct PsrEmbedding {
  int delay = 1;
  int dimension = 1;
  bool operator==(const PsrEmbedding&) const = default;
};

struct EmbeddingOptions {
  int max_delay = 100;            // samples searched for the first MI minimum
  int max_dimension = 6;          // k ≤ this
  int mi_bins = 0;                // 0: binsForSamples(n)
  int minimum_half_window = 2;    // firstLocalMinimum's ±window (samples)
  double minimum_drop = 0.1;      // firstLocalMinimum's drop, fraction of the curve's range
  int entropy_bins = 4;           // per coordinate, for H(Y|v⁽ᵏ⁾)
  double entropy_epsilon = 0.05;  // ε as a fraction of H(Y)
  /// Empty when valid, else the first problem, naming the field.
  std::string validate() const;
};

/// Fewer samples than this is "not enough information" whatever the options.
inline constexpr int kMinEmbeddingSamples = 64;

enum class EmbeddingStatus : std::uint8_t { kOk = 0, kNotEnoughInformation = 1 };

struct EmbeddingEstimate {
  EmbeddingStatus status = EmbeddingStatus::kNotEnoughInformation;
  PsrEmbedding embedding;
  int mi_bins = 0;
  std::vector<double> mutual_information;   // I(τ) for τ = 0 … max_delay (bits)
  std::vector<double> conditional_entropy;  // H(Y|v⁽ᵏ⁾) for k = 1, 2, … (bits)
  std::string reason;                       // why not, when status is not kOk
  bool ok() const noexcept { return status == EmbeddingStatus::kOk; }
};

/// Estimates τ and k of y (to predict) with its companion x. An empty `x` is the univariate
/// case (auto mutual information of y). Series of unequal length are cut to the shorter.
/// Constant, non-finite or too-short series give kNotEnoughInformation with a reason.
EmbeddingEstimate estimateEmbedding(std::span<const double> x, std::span<const double> y,
                                    const EmbeddingOptions& options);

/// H(Y|v⁽ᵏ⁾) for k = 1 … max_k, target Y = y_{n+τ}, on the common samples
/// n ∈ [max_k·τ, N−1−τ] (see the criterion above). Empty x: univariate. NaN entries where the
/// estimate is undefined.
std::vector<double> conditionalEntropyCurve(std::span<const double> x, std::span<const double> y,
                                            int delay, int max_k, int bins);

}  // namespace walker::predict
