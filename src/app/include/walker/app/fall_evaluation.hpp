#pragma once
// `walkerctl eval-fall`: the shipped predictor (the code the daemon runs, one push() per
// sample) over SisFall-format trials, scored per trial (predict/fall_metrics.hpp).
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "walker/app/sisfall_reader.hpp"
#include "walker/predict/fall_metrics.hpp"
#include "walker/predict/fall_predictor.hpp"

namespace walker::app {

struct FallTrialResult {
  std::string subject;
  std::string activity;
  std::string file;
  bool fall = false;
  double duration_s = 0.0;
  double impact_s = 0.0;               // fall trials
  std::vector<double> alarm_onsets_s;  // one per alarm episode, from the start of the file
  predict::TrialScore score;
  float max_probability = 0.0F;
  std::uint64_t invalid_samples = 0;
  int malformed_lines = 0;
};

/// Runs `predictor` (reset first) over one trial at its 200 Hz sample times and scores it.
FallTrialResult evaluateTrial(predict::FallPredictor& predictor, const SisFallTrial& trial);

struct FallEvaluation {
  std::vector<FallTrialResult> trials;
  predict::FallMetrics totals;
  std::map<std::string, predict::FallMetrics> per_activity;  // "F01" → its trials' metrics
  std::vector<std::string> notes;                            // skipped files, malformed lines
};

/// Progress: (sources done, sources, trials so far).
using FallProgress = std::function<void(std::size_t, std::size_t, std::size_t)>;

/// Every trial under `dir` (archives and subject folders; `subjects` filters, empty = all).
/// Throws std::runtime_error when `dir` cannot be listed.
FallEvaluation evaluateFallDirectory(const predict::FallModel& model, const std::string& dir,
                                     const std::vector<std::string>& subjects,
                                     const FallProgress& progress = {},
                                     const SisFallNote& note = {});

}  // namespace walker::app
