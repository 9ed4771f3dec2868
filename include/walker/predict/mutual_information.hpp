#pragma once
// Histogram estimators of entropy, mutual information and conditional entropy (paper 000
// eq. 12–15), the statistics that choose the PSR delay τ and embedding dimension k.
//
// Off the real-time path (start-up and the re-estimation thread): run-time sizes, allocation.
//
// Bin rule. Every coordinate is cut into `bins` equal-width bins spanning its own [min, max]
// over the samples given (the maximum falls into the last bin), the estimator of Fraser &
// Swinney and of TISEAN's `mutual`. When the caller does not choose, binsForSamples(n) =
// ⌊√(n/5)⌋ clamped to [4, 64]: the joint (x, y) histogram of n pairs then has on average at
// least 5 samples per cell, which keeps the plug-in bias of I(X;Y) small while still resolving
// the structure of long series (20 000 Lorenz samples → 63 bins). Entropies are in bits
// (log₂, as the paper writes them) and are plug-in estimates: −Σ p log₂ p over occupied cells.
//
// A series whose range is zero (constant) or non-finite carries no information; the functions
// return 0 for its entropy and mutual information, and the callers (embedding.hpp) turn that
// into an explicit "not enough information" result rather than a division by zero.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace walker::predict {

inline constexpr int kMinBins = 2;
inline constexpr int kMaxBins = 1024;

/// ⌊√(n/5)⌋ clamped to [4, 64] (see the bin rule above).
int binsForSamples(std::size_t n) noexcept;

/// Equal-width bin index of every sample of `x` (0 … bins−1), over x's own [min, max].
/// Empty when x is empty, constant or holds a non-finite value.
std::vector<std::uint32_t> binIndices(std::span<const double> x, int bins);

/// H(X) = −Σ p(x) log₂ p(x) (eq. 12–13) of the binned series.
double entropyBits(std::span<const double> x, int bins);

/// I(X;Y) = H(X) + H(Y) − H(X,Y) (eq. 14) of two series of equal length, binned per coordinate.
double mutualInformationBits(std::span<const double> x, std::span<const double> y, int bins);

/// I(τ) = I(x_n ; y_{n+τ}) for τ = 0 … max_delay (eq. 14 with the shifted series of §2.2). The
/// bin edges come from the whole of each series, so every delay is measured on one partition.
/// Entries whose overlap is shorter than 2 samples are 0.
std::vector<double> delayedMutualInformation(std::span<const double> x, std::span<const double> y,
                                             int max_delay, int bins);

/// The first local minimum of a delayed-MI curve: the smallest τ ≥ 1 with I(τ) < I(τ−1) that is
/// also the smallest value within ±half_window delays and that the curve reached by falling at
/// least min_drop × (max I − min I) from an earlier value. half_window = 1, min_drop = 0 is the
/// textbook "I(τ−1) > I(τ) ≤ I(τ+1)"; a few samples of window and a 10 % drop skip the ripples
/// that estimation noise puts on the curve of a short, noisy series (a cross-MI curve that
/// first rises from τ = 0 otherwise "has its minimum" at τ = 1). None when there is no such τ.
std::optional<int> firstLocalMinimum(std::span<const double> curve, int half_window,
                                     double min_drop = 0.0);

/// Joint-cell codes of several binned coordinates (all of the same length): the mixed-radix
/// number of each sample's bin indices. Empty if a coordinate is constant/non-finite or the code
/// would not fit in 64 bits.
std::vector<std::uint64_t> jointCodes(const std::vector<std::span<const double>>& coordinates,
                                      int bins);

/// Plug-in entropy (bits) of a sequence of cell codes; `codes` is sorted in place.
double entropyOfCodesBits(std::vector<std::uint64_t>& codes);

/// H(Y | X⁽ᵏ⁾) = H(X⁽ᵏ⁾, Y) − H(X⁽ᵏ⁾) (eq. 15), every coordinate binned with `bins` equal-width
/// bins. NaN when a coordinate is constant or the joint code does not fit in 64 bits.
double conditionalEntropyBits(std::span<const double> target,
                              const std::vector<std::span<const double>>& conditions, int bins);

}  // namespace walker::predict
