#pragma once
// Walk-forward evaluation of the PSR predictor against persistence, constant velocity and
// AR(2) (SPEC §5; `walkerctl psr`, the acceptance tests, tools/plot_psr.py).
//
// The series is replayed sample by sample exactly as the control loop would see it: at sample
// n the predictor has been pushed x[0..n], y[0..n] and nothing else, forecasts y[n+1 … n+H],
// and the baselines forecast from the same history window. τ and k are those the daemon would
// have: `initial` until `first_estimate` samples exist, then re-estimated every
// `reestimate_every` samples on the newest `estimation_window` samples (what the
// re-estimation thread does, here synchronously so that a run is reproducible). Forecasts are
// scored at the report steps against the series itself; `score_mask`, when given, restricts the
// scoring to instants whose whole forecast span [n, n+H] is marked — the predictor still sees
// every sample.
//
// Off the real-time path: allocates (predictor objects, result vectors).
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "walker/predict/embedding.hpp"
#include "walker/predict/psr_predictor.hpp"

namespace walker::predict {

/// History capacity of the evaluator's predictor: 4 s at up to 1 kHz.
inline constexpr std::size_t kEvaluationCapacity = 4096;

struct WalkForwardOptions {
  PsrOptions psr;
  EmbeddingOptions embedding;
  PsrEmbedding initial{20, 3};  // τ, k until the first estimate (0.2 s at 100 Hz)
  int horizon = 30;             // H, steps
  std::vector<int> report_steps{10, 20, 30};
  int estimation_window = 2000;  // samples
  int first_estimate = 1000;     // samples before the first estimate
  int reestimate_every = 500;    // samples
  int trend_samples = 10;        // constant-velocity baseline's line fit
  bool univariate = false;       // x ignored: y predicts itself
  /// Empty when valid, else the first problem, naming the field.
  std::string validate() const;
};

struct ForecastErrors {
  double psr = 0.0;
  double persistence = 0.0;
  double constant_velocity = 0.0;
  double ar2 = 0.0;
};

struct WalkForwardResult {
  std::vector<int> report_steps;
  std::vector<ForecastErrors> rmse;  // one per report step
  long scored = 0;                   // forecast instants scored
  long predictions = 0;              // forecasts made (scored or not)
  long fallbacks = 0;                // forecasts that were persistence (any reason)
  double mean_persistence_weight = 0.0;
  int reestimations = 0;
  int failed_reestimations = 0;          // "not enough information": the previous τ, k stayed
  std::vector<long> reestimated_at;      // sample index of each successful estimate
  std::vector<PsrEmbedding> embeddings;  // the τ, k taken there
  /// predicted[s][i]: the PSR forecast of y[i] made report_steps[s] samples earlier (NaN where
  /// there was none) — measured against predicted in the Fig. 8–10 plots.
  std::vector<std::vector<double>> predicted;
};

/// x and y of equal length, finite (the caller drops non-finite rows); score_mask empty or of
/// the same length. Throws std::invalid_argument for invalid options or lengths.
WalkForwardResult evaluateWalkForward(std::span<const double> x, std::span<const double> y,
                                      const WalkForwardOptions& options,
                                      std::span<const std::uint8_t> score_mask = {});

}  // namespace walker::predict
