#include "walker/predict/fall_metrics.hpp"

#include <algorithm>
#include <numeric>

#include "walker/util/quantile.hpp"

namespace walker::predict {

const char* toString(TrialOutcome o) noexcept {
  switch (o) {
    case TrialOutcome::kTruePositive:
      return "TP";
    case TrialOutcome::kFalsePositive:
      return "FP";
    case TrialOutcome::kFalseNegative:
      return "FN";
    case TrialOutcome::kTrueNegative:
      return "TN";
  }
  return "?";
}

TrialScore scoreTrial(bool is_fall, std::optional<std::int64_t> first_onset_ns,
                      std::optional<std::int64_t> impact_ns) noexcept {
  TrialScore s;
  if (!is_fall || !impact_ns) {
    s.outcome = first_onset_ns ? TrialOutcome::kFalsePositive : TrialOutcome::kTrueNegative;
    return s;
  }
  if (!first_onset_ns || *first_onset_ns >= *impact_ns) {
    s.outcome = TrialOutcome::kFalseNegative;
  } else if (*first_onset_ns < *impact_ns - kFallWindowNs) {
    s.outcome = TrialOutcome::kFalsePositive;  // fired during the activity before the fall
  } else {
    s.outcome = TrialOutcome::kTruePositive;
    s.lead_s = static_cast<double>(*impact_ns - *first_onset_ns) * 1e-9;
  }
  return s;
}

std::size_t impactIndex(std::span<const std::int64_t> squared_counts) noexcept {
  // std::max_element keeps the first of equal maxima, as numpy's argmax does.
  return static_cast<std::size_t>(std::max_element(squared_counts.begin(), squared_counts.end()) -
                                  squared_counts.begin());
}

void FallMetricsAccumulator::add(bool is_fall, const TrialScore& score) {
  ++counts_.trials;
  ++(is_fall ? counts_.falls : counts_.adls);
  switch (score.outcome) {
    case TrialOutcome::kTruePositive:
      ++counts_.tp;
      leads_.push_back(score.lead_s);
      break;
    case TrialOutcome::kFalsePositive:
      ++counts_.fp;
      break;
    case TrialOutcome::kFalseNegative:
      ++counts_.fn;
      break;
    case TrialOutcome::kTrueNegative:
      ++counts_.tn;
      break;
  }
}

FallMetrics FallMetricsAccumulator::summary() const {
  FallMetrics m = counts_;
  auto ratio = [](int a, int b) { return b > 0 ? static_cast<double>(a) / b : 0.0; };
  m.precision = ratio(m.tp, m.tp + m.fp);
  m.sensitivity = ratio(m.tp, m.falls);
  m.specificity = ratio(m.tn, m.adls);
  m.f1 = m.precision + m.sensitivity > 0.0
             ? 2.0 * m.precision * m.sensitivity / (m.precision + m.sensitivity)
             : 0.0;
  if (!leads_.empty()) {
    const auto n = static_cast<double>(leads_.size());
    m.lead_time_s.mean = std::accumulate(leads_.begin(), leads_.end(), 0.0) / n;
    m.lead_time_s.median = util::quantile(leads_, 0.5);
    m.lead_time_s.min = *std::min_element(leads_.begin(), leads_.end());
    m.lead_time_s.p10 = util::quantile(leads_, 0.10);
    m.lead_time_s.p25 = util::quantile(leads_, 0.25);
    m.lead_time_s.p75 = util::quantile(leads_, 0.75);
    m.lead_time_s.p90 = util::quantile(leads_, 0.90);
  }
  return m;
}

}  // namespace walker::predict
