#pragma once
// Local linear prediction in the reconstructed phase space (paper 000 eq. 16–18, SPEC §5): the
// real-time core of the PSR velocity predictor. Allocation-free and bounded: compile-time
// maxima below, a brute-force scan of the history for the nearest neighbours, one small
// Cholesky factorisation per fit.
//
// Given a window of the history (x, y oldest first, newest last, N samples), τ and k:
//  1. Delay vectors v_j (embedding.hpp) with every coordinate scaled by its series' standard
//     deviation over the window, so that m/s and rad/s weigh alike in the Euclidean distance.
//  2. The `neighbours` vectors nearest to the newest one, v_{N−1} (SPEC: at least d + 1; the
//     default 20 averages the sensor noise). Candidates must have their successors inside the
//     window: j ≤ N−1−H, which also keeps the query's own recent past (a Theiler window of H
//     samples) out of its neighbour set.
//  3. Least squares (eq. 17–18) of the neighbours' successors on the y coordinates of their
//     delay vectors, ŷ = c₀ y_j + c₁ y_{j−τ} + … + c_{k−1} y_{j−(k−1)τ} + c_k, solved centred
//     (c_k from the means) with the regressors scaled to unit variance and a relative Tikhonov
//     term `ridge`, by Cholesky.
//  4. Multi-step over the horizon H:
//     - direct: one fit per step h on the neighbours' h-step successors y_{j+h}. The normal
//       matrix is the same for every h, so this costs one factorisation and H solves.
//     - iterated: the one-step map of y (and of x, which the next delay vector needs) applied H
//       times, with a fresh neighbour search around every predicted state.
// Every forecast step is limited to the range of the neighbours' successors at that step: the
// local map interpolates what the analogues did and never extrapolates beyond it (a wild
// extrapolation is not a reference the MPC may follow). Falls back to persistence (every step
// = the newest y) and says why when the window is too short for the neighbours, when the
// neighbours' regressors are constant or (nearly) collinear, or when the arithmetic produced a
// non-finite value.
#include <cstdint>
#include <span>
#include <string>

#include "walker/predict/embedding.hpp"

namespace walker::predict {

inline constexpr int kPsrMaxDimension = 6;    // k
inline constexpr int kPsrMaxNeighbours = 64;  // K
inline constexpr int kPsrMaxHorizon = 64;     // H (the MPC horizon N_p, default 30)

enum class PsrMultiStep : std::uint8_t { kDirect = 0, kIterated = 1 };
const char* toString(PsrMultiStep m) noexcept;

enum class PsrStatus : std::uint8_t {
  kPredicted = 0,
  kShortHistory = 1,    // fewer candidate delay vectors than neighbours (persistence)
  kIllConditioned = 2,  // collinear or constant regressors (persistence)
  kNonFinite = 3,       // the fit produced a non-finite value (persistence)
  kNoEmbedding = 4,     // no valid τ, k yet (persistence)
};
const char* toString(PsrStatus s) noexcept;

struct PsrFitOptions {
  int neighbours = 20;
  double ridge = 1e-6;      // Tikhonov term relative to the unit-scaled normal matrix
  double min_rcond = 1e-9;  // smallest Cholesky pivot² of the unit-scaled normal matrix
  PsrMultiStep method = PsrMultiStep::kDirect;
  /// Empty when valid, else the first problem, naming the field.
  std::string validate() const;
};

/// Predicts y one to out.size() steps past the newest sample: out[h−1] is ŷ(N−1+h). x empty
/// is the univariate case. On a fallback `out` holds persistence (0 for an empty window).
/// Requires out.size() ≤ kPsrMaxHorizon and a valid embedding (k ≤ kPsrMaxDimension);
/// anything else returns kNoEmbedding with persistence.
PsrStatus predictLocalLinear(std::span<const double> x, std::span<const double> y,
                             const PsrEmbedding& embedding, const PsrFitOptions& options,
                             std::span<double> out) noexcept;

/// Samples a window needs before predictLocalLinear can predict (direct: (k−1)τ + H + K).
int minimumHistory(const PsrEmbedding& embedding, int horizon, int neighbours) noexcept;

}  // namespace walker::predict
