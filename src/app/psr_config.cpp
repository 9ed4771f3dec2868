#include "walker/app/psr_config.hpp"

#include <algorithm>
#include <cmath>

#include "walker/app/config_table.hpp"

namespace walker::app {

void readPsrConfig(ConfigReader& r, PsrConfig& c) {
  WalkerConfig all;
  all.psr = c;
  readConfigKeys(r, all, "psr.");
  c = all.psr;
  checkPsrConfig(r, c);
}

void checkPsrConfig(ConfigReader& r, const PsrConfig& c) {
  if (c.min_history_s > c.history_s) r.fail("psr.min_history_s: must be <= psr.history_s");
  if (c.mi_bins == 1) r.fail("psr.mi_bins: must be 0 (rule) or >= 2");
  if (c.initial_delay_s * (c.initial_dimension - 1) >= c.history_s)
    r.fail(
        "psr.initial_delay_s: (initial_dimension - 1) * initial_delay_s must be shorter than "
        "psr.history_s");
}

int samplesOf(double seconds, double rate_hz, int min) {
  return std::max(min, static_cast<int>(std::lround(seconds * rate_hz)));
}

predict::PsrOptions psrOptions(const PsrConfig& c, double rate_hz) {
  predict::PsrOptions o;
  o.fit.neighbours = c.neighbours;
  o.fit.ridge = c.ridge;
  o.fit.min_rcond = c.min_rcond;
  o.fit.method =
      c.method == "iterated" ? predict::PsrMultiStep::kIterated : predict::PsrMultiStep::kDirect;
  o.history_samples = samplesOf(c.history_s, rate_hz, 16);
  o.min_history_samples = std::min(samplesOf(c.min_history_s, rate_hz), o.history_samples);
  o.blend_alpha = c.blend_alpha;
  return o;
}

predict::EmbeddingOptions embeddingOptions(const PsrConfig& c, double rate_hz) {
  predict::EmbeddingOptions o;
  o.max_delay = samplesOf(c.max_delay_s, rate_hz);
  o.max_dimension = c.max_dimension;
  o.mi_bins = c.mi_bins;
  o.minimum_half_window = samplesOf(c.minimum_half_window_s, rate_hz);
  o.minimum_drop = c.minimum_drop;
  o.entropy_bins = c.entropy_bins;
  o.entropy_epsilon = c.entropy_epsilon;
  return o;
}

predict::PsrEmbedding initialEmbedding(const PsrConfig& c, double rate_hz) {
  return {samplesOf(c.initial_delay_s, rate_hz), c.initial_dimension};
}

predict::WalkForwardOptions walkForwardOptions(const PsrConfig& c, double rate_hz,
                                               double horizon_s) {
  if (!(rate_hz > 0.0 && std::isfinite(rate_hz)))
    throw ConfigError("rate: must be a finite number > 0 Hz");
  predict::WalkForwardOptions o;
  o.psr = psrOptions(c, rate_hz);
  o.embedding = embeddingOptions(c, rate_hz);
  o.initial = initialEmbedding(c, rate_hz);
  o.horizon = static_cast<int>(std::lround(horizon_s * rate_hz));
  if (o.horizon < 1 || o.horizon > predict::kPsrMaxHorizon)
    throw ConfigError("horizon: " + std::to_string(horizon_s) + " s is " +
                      std::to_string(o.horizon) + " samples at this rate; must be 1 to " +
                      std::to_string(predict::kPsrMaxHorizon));
  o.report_steps.clear();
  for (int i = 1; 0.1 * i <= horizon_s + 1e-9; ++i)
    o.report_steps.push_back(std::clamp(samplesOf(0.1 * i, rate_hz), 1, o.horizon));
  if (o.report_steps.empty() || o.report_steps.back() != o.horizon)
    o.report_steps.push_back(o.horizon);
  o.report_steps.erase(std::unique(o.report_steps.begin(), o.report_steps.end()),
                       o.report_steps.end());
  o.estimation_window = samplesOf(c.estimation_window_s, rate_hz, predict::kMinEmbeddingSamples);
  o.first_estimate = samplesOf(c.first_estimate_s, rate_hz);
  o.reestimate_every = samplesOf(c.reestimate_period_s, rate_hz);
  o.trend_samples = samplesOf(c.baseline_trend_s, rate_hz, 2);
  if (auto e = o.validate(); !e.empty()) throw ConfigError("psr: " + e);
  return o;
}

}  // namespace walker::app
