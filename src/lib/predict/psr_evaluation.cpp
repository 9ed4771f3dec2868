#include "walker/predict/psr_evaluation.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "walker/predict/psr_baselines.hpp"

namespace walker::predict {

std::string WalkForwardOptions::validate() const {
  if (auto e = psr.validate(); !e.empty()) return "psr." + e;
  if (auto e = embedding.validate(); !e.empty()) return "embedding." + e;
  std::ostringstream s;
  if (psr.history_samples > static_cast<int>(kEvaluationCapacity)) {
    s << "psr.history_samples must be <= " << kEvaluationCapacity << ", got "
      << psr.history_samples;
  } else if (horizon < 1 || horizon > kPsrMaxHorizon) {
    s << "horizon must be in [1, " << kPsrMaxHorizon << "] steps, got " << horizon;
  } else if (report_steps.empty()) {
    s << "report_steps must not be empty";
  } else if (estimation_window < kMinEmbeddingSamples || first_estimate < 1 ||
             reestimate_every < 1) {
    s << "estimation_window must be >= " << kMinEmbeddingSamples
      << " and first_estimate, reestimate_every >= 1";
  } else if (trend_samples < 2) {
    s << "trend_samples must be >= 2, got " << trend_samples;
  }
  for (const int h : report_steps)
    if (s.str().empty() && (h < 1 || h > horizon))
      s << "report step " << h << " is outside the horizon [1, " << horizon << "]";
  return s.str();
}

namespace {

struct SquaredErrors {
  double psr = 0.0;
  double persistence = 0.0;
  double constant_velocity = 0.0;
  double ar2 = 0.0;
};

double rootMean(double sum, long n) {
  return n > 0 ? std::sqrt(sum / static_cast<double>(n)) : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

WalkForwardResult evaluateWalkForward(std::span<const double> x, std::span<const double> y,
                                      const WalkForwardOptions& o,
                                      std::span<const std::uint8_t> mask) {
  if (auto e = o.validate(); !e.empty()) throw std::invalid_argument(e);
  if (x.size() != y.size()) throw std::invalid_argument("x and y must have the same length");
  if (!mask.empty() && mask.size() != y.size())
    throw std::invalid_argument("the score mask must have the length of the series");
  const std::size_t n = y.size();
  const auto horizon = static_cast<std::size_t>(o.horizon);
  const auto window = static_cast<std::size_t>(o.psr.history_samples);

  auto predictor = std::make_unique<PsrAxisPredictor<kEvaluationCapacity>>(o.psr, o.univariate);
  predictor->setEmbedding(o.initial);

  WalkForwardResult r;
  r.report_steps = o.report_steps;
  r.predicted.assign(o.report_steps.size(),
                     std::vector<double>(n, std::numeric_limits<double>::quiet_NaN()));
  std::vector<SquaredErrors> sums(o.report_steps.size());
  std::array<double, kPsrMaxHorizon> psr{}, persistence{}, trend{}, ar2{};
  const std::span<double> psr_h(psr.data(), horizon);
  double weight_sum = 0.0;

  // Prefix "all marked" counts, so that a whole span [n, n+H] is checked in O(1).
  std::vector<long> marked(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i)
    marked[i + 1] = marked[i] + (mask.empty() || mask[i] != 0 ? 1 : 0);

  for (std::size_t i = 0; i < n; ++i) {
    predictor->push(x[i], y[i]);
    const std::size_t seen = i + 1;
    if (seen >= static_cast<std::size_t>(o.first_estimate) &&
        (seen - static_cast<std::size_t>(o.first_estimate)) %
                static_cast<std::size_t>(o.reestimate_every) ==
            0) {
      const std::size_t w = std::min(seen, static_cast<std::size_t>(o.estimation_window));
      const EmbeddingEstimate est =
          estimateEmbedding(o.univariate ? std::span<const double>{} : x.subspan(seen - w, w),
                            y.subspan(seen - w, w), o.embedding);
      if (est.ok() && predictor->setEmbedding(est.embedding)) {
        ++r.reestimations;
        r.reestimated_at.push_back(static_cast<long>(i));
        r.embeddings.push_back(est.embedding);
      } else {
        ++r.failed_reestimations;
      }
    }
    const PsrAxisResult res = predictor->predict(psr_h);
    ++r.predictions;
    if (res.fellBack()) ++r.fallbacks;
    weight_sum += res.persistence_weight;
    for (std::size_t s = 0; s < o.report_steps.size(); ++s) {
      const auto h = static_cast<std::size_t>(o.report_steps[s]);
      if (i + h < n) r.predicted[s][i + h] = psr[h - 1];
    }
    if (i + horizon >= n || marked[i + horizon + 1] - marked[i] != static_cast<long>(horizon + 1))
      continue;

    const std::size_t w = std::min(seen, window);
    const std::span<const double> past = y.subspan(seen - w, w);  // the predictor's window
    persistenceForecast(past, std::span(persistence.data(), horizon));
    constantVelocityForecast(past, o.trend_samples, std::span(trend.data(), horizon));
    ar2Forecast(past, std::span(ar2.data(), horizon));
    ++r.scored;
    for (std::size_t s = 0; s < o.report_steps.size(); ++s) {
      const auto h = static_cast<std::size_t>(o.report_steps[s]);
      const double truth = y[i + h];
      auto sq = [&](double v) { return (v - truth) * (v - truth); };
      sums[s].psr += sq(psr[h - 1]);
      sums[s].persistence += sq(persistence[h - 1]);
      sums[s].constant_velocity += sq(trend[h - 1]);
      sums[s].ar2 += sq(ar2[h - 1]);
    }
  }
  for (const SquaredErrors& s : sums)
    r.rmse.push_back({rootMean(s.psr, r.scored), rootMean(s.persistence, r.scored),
                      rootMean(s.constant_velocity, r.scored), rootMean(s.ar2, r.scored)});
  r.mean_persistence_weight =
      r.predictions > 0 ? weight_sum / static_cast<double>(r.predictions) : 0.0;
  return r;
}

}  // namespace walker::predict
