#pragma once
// Per-trial scoring of the fall predictor and the totals `walkerctl eval-fall` reports (issue 4;
// tools/fall/alarm.py is the same rule, so the trainer chooses its threshold by these numbers).
//
// Impact = the |acc| peak of a fall trial (SisFall has no impact labels; the field's convention).
// A fall trial is a true positive when its first alarm starts within the 3 s before impact
// (lead time = impact − that onset); a first alarm earlier than that fired during normal
// activity: a false positive; no alarm before impact: a false negative. Any alarm in an ADL
// trial is a false positive, none a true negative. Precision = TP / (TP + FP) (paper 000
// eq. 34), sensitivity = TP / fall trials, specificity = TN / ADL trials, F1 = 2PS / (P + S).
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace walker::predict {

inline constexpr std::int64_t kFallWindowNs = 3'000'000'000;

enum class TrialOutcome : std::uint8_t {
  kTruePositive,
  kFalsePositive,
  kFalseNegative,
  kTrueNegative
};
const char* toString(TrialOutcome o) noexcept;

struct TrialScore {
  TrialOutcome outcome = TrialOutcome::kTrueNegative;
  double lead_s = 0.0;  // true positives only
};

/// Times in nanoseconds from the start of the trial file.
TrialScore scoreTrial(bool is_fall, std::optional<std::int64_t> first_onset_ns,
                      std::optional<std::int64_t> impact_ns) noexcept;

/// Index of the first sample of largest |acc| (the impact of a fall trial); 0 when empty.
/// Takes |acc|² in the sensor's integer counts: exact, so ties (the same counts on permuted
/// axes are common) are broken identically here and in tools/fall/sisfall.py.
std::size_t impactIndex(std::span<const std::int64_t> squared_counts) noexcept;

/// Over the true positives; percentiles interpolate linearly between order statistics
/// (util::quantile, numpy's default), so that tools/fall/alarm.py reports the same numbers.
struct LeadTimeSummary {
  double mean = 0.0;
  double median = 0.0;
  double min = 0.0;
  double p10 = 0.0;  // one alarm in ten comes later than this
  double p25 = 0.0;
  double p75 = 0.0;
  double p90 = 0.0;
};

struct FallMetrics {
  int trials = 0;
  int falls = 0;
  int adls = 0;
  int tp = 0;
  int fp = 0;
  int fn = 0;
  int tn = 0;
  double precision = 0.0;
  double sensitivity = 0.0;
  double specificity = 0.0;
  double f1 = 0.0;
  LeadTimeSummary lead_time_s;
};

/// Accumulates trial scores; summary() computes the ratios (0 where a denominator is 0).
class FallMetricsAccumulator {
 public:
  void add(bool is_fall, const TrialScore& score);
  FallMetrics summary() const;

 private:
  FallMetrics counts_;
  std::vector<double> leads_;
};

}  // namespace walker::predict
