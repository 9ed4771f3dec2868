#pragma once
// The [psr] section of walkerd.toml (PSR velocity prediction, SPEC §5; docs/psr.md): times in
// seconds, turned into samples at the rate of the series (the loop rate, or `walkerctl psr
// --rate`).
#include <string>

#include "walker/app/config_reader.hpp"
#include "walker/predict/embedding.hpp"
#include "walker/predict/psr_evaluation.hpp"
#include "walker/predict/psr_predictor.hpp"

namespace walker::app {

struct PsrConfig {
  // Real-time predictor.
  double history_s = 4.0;
  double min_history_s = 1.0;  // persistence until this much history
  int neighbours = 20;
  double ridge = 1e-6;
  double min_rcond = 1e-9;
  std::string method = "direct";  // direct | iterated
  double blend_alpha = 0.05;      // 0: no blend with persistence
  double initial_delay_s = 0.2;   // τ until the first estimate
  int initial_dimension = 3;      // k until the first estimate
  // Estimation of τ and k (off the real-time path).
  double max_delay_s = 1.0;
  int max_dimension = 6;
  int mi_bins = 0;  // 0: floor(sqrt(N/5)) in [4, 64]
  double minimum_half_window_s = 0.02;
  double minimum_drop = 0.1;
  int entropy_bins = 4;
  double entropy_epsilon = 0.05;
  double estimation_window_s = 20.0;
  double first_estimate_s = 10.0;
  double reestimate_period_s = 5.0;
  // Evaluation: the constant-velocity baseline's line fit.
  double baseline_trend_s = 0.1;
};

/// Reads [psr] through the configuration table (every key optional; problems are collected by
/// the reader, naming the key), then checkPsrConfig().
void readPsrConfig(ConfigReader& r, PsrConfig& c);
/// What spans keys of [psr]: min_history_s <= history_s, mi_bins 0 or >= 2, the initial
/// embedding's span shorter than the history.
void checkPsrConfig(ConfigReader& r, const PsrConfig& c);

/// Samples of `seconds` at `rate_hz`, at least `min`.
int samplesOf(double seconds, double rate_hz, int min = 1);

predict::PsrOptions psrOptions(const PsrConfig& c, double rate_hz);
predict::EmbeddingOptions embeddingOptions(const PsrConfig& c, double rate_hz);
predict::PsrEmbedding initialEmbedding(const PsrConfig& c, double rate_hz);
/// Walk-forward options for a series at `rate_hz` with a horizon of `horizon_s`, scored every
/// 0.1 s of the horizon (and at the horizon). Throws ConfigError naming what does not fit.
predict::WalkForwardOptions walkForwardOptions(const PsrConfig& c, double rate_hz,
                                               double horizon_s);

}  // namespace walker::app
