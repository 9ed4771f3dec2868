#pragma once
// `walkerctl eval-fall`: the shipped predictor (the code the daemon runs, one push() per
// sample) over SisFall-format trials, and the daemon's own tier logic on top of it — the fall
// trigger (FALL_GUARD's sources) and the risk tier (CAUTION), updated at the control rate with
// what a recording can drive: P and the trunk's lean (no walker, no IR speed: the lag and the
// speed gap stay 0) — scored per trial and per tier (predict/fall_metrics.hpp).
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "walker/app/sisfall_reader.hpp"
#include "walker/control/fall_trigger.hpp"
#include "walker/control/risk_tier.hpp"
#include "walker/predict/fall_metrics.hpp"
#include "walker/predict/fall_predictor.hpp"

namespace walker::app {

struct FallTrialResult {
  std::string subject;
  std::string activity;
  std::string file;
  bool fall = false;
  double duration_s = 0.0;
  double impact_s = 0.0;                 // fall trials
  std::vector<double> alarm_onsets_s;    // FALL_GUARD tier: one per episode, from the file's start
  std::vector<double> caution_onsets_s;  // CAUTION or higher: one per episode
  predict::TrialScore score;             // by the FALL_GUARD tier's first onset
  predict::TrialScore caution_score;     // by the first onset of CAUTION or higher
  float max_probability = 0.0F;
  std::uint64_t invalid_samples = 0;
  int malformed_lines = 0;
};

/// The daemon's tier logic as eval-fall runs it (walkerd.toml's [trigger], [caution], loop rate).
struct TierLogic {
  control::FallTriggerParams trigger;
  control::CautionParams caution;
  double cycle_hz = 100.0;  // loop.rate_hz: the trigger and the tier run once per cycle
};

/// Runs `predictor` (reset first) over one trial at its 200 Hz sample times, the tier logic at
/// the control rate (a cycle ends at the first sample at or after each cycle boundary — model
/// steps are decided on cycle boundaries, so the tiers' onsets are the predictor's), and scores
/// both tiers.
FallTrialResult evaluateTrial(predict::FallPredictor& predictor, const SisFallTrial& trial,
                              const TierLogic& logic = {});

struct FallEvaluation {
  std::vector<FallTrialResult> trials;
  predict::FallMetrics totals;                               // the FALL_GUARD tier
  std::map<std::string, predict::FallMetrics> per_activity;  // "F01" → its trials' metrics
  predict::FallMetrics caution_totals;                       // CAUTION or higher
  std::map<std::string, predict::FallMetrics> caution_per_activity;
  std::vector<std::string> notes;  // skipped files, malformed lines
};

/// Progress: (sources done, sources, trials so far).
using FallProgress = std::function<void(std::size_t, std::size_t, std::size_t)>;

/// Every trial under `dir` (archives and subject folders; `subjects` filters, empty = all).
/// Throws std::runtime_error when `dir` cannot be listed.
FallEvaluation evaluateFallDirectory(const predict::FallModel& model, const std::string& dir,
                                     const std::vector<std::string>& subjects,
                                     const FallProgress& progress = {},
                                     const SisFallNote& note = {}, const TierLogic& logic = {});

}  // namespace walker::app
