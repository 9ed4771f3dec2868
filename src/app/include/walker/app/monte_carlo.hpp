#pragma once
// Monte-Carlo fall-prevention runs on the in-process simulated walker (issue 12):
// `walkerctl scenario incoordination|normal|recorded --controller psr-mpc|mpc|tracking --runs N`.
//
// Run i of seed S simulates seed S + i: the same patient, the same event, the same noise
// whatever the controller (every random draw comes from the simulator's seed, none from the
// controller), so controllers compare run by run. A run's figures come from the daemon's own
// output (its mode, its alarm, its forces) and the simulator's truth (the patient's balance and
// distance from the support point), never from the daemon's own estimates.
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "walker/app/scenario.hpp"

namespace walker::app {

inline constexpr double kNoTime = std::numeric_limits<double>::quiet_NaN();

struct FallRun {
  std::uint64_t seed = 0;
  std::string event = "none";        // the incoordination's kind (none, fatigue, stumble, recorded)
  double event_s = kNoTime;          // its onset
  double alarm_s = kNoTime;          // the first cycle the fall trigger was active (any mode)
  std::uint8_t alarm_sources = 0;    // control::FallSource bits at that cycle
  double guard_s = kNoTime;          // FALL_GUARD entered
  double caution_s = kNoTime;        // the first cycle at CAUTION or higher (issue 21)
  std::uint8_t caution_sources = 0;  // the risk tier's sources at that cycle
  // The graded response while the walker tracks (TRACK or ACTIVE), from event_start_s on (a
  // recorded case: its event trial, not the walking played before it; else the whole run).
  double tracked_s = 0.0;                     // time in TRACK or ACTIVE
  double caution_time_s = 0.0;                // of which at CAUTION
  int caution_entries = 0;                    // CAUTION episodes begun
  bool guard_after_start = false;             // FALL_GUARD entered after event_start_s
  bool fell = false;                          // the simulator's ground truth: balance lost
  double onset_s = kNoTime;                   // balance lost
  double impact_s = kNoTime;                  // chest on the ground
  double max_relative_displacement_m = 0.0;   // |patient − support point|, the whole run
  double displacement_at_impact_m = kNoTime;  // recorded: at the recording's impact
  double max_force_n = 0.0;
  double max_force_rate_nps = 0.0;
  double rms_position_error_m = 0.0;  // TRACK against the prescription, after the settle time
  long force_violations = 0;          // cycles with a command beyond the force or force-rate limit
  // FALL_GUARD: the walker's true velocity against the patient's measured (IR) velocity.
  long guard_cycles = 0;
  double guard_sq_error = 0.0;  // Σ |v_walker − v_patient|² over guard_cycles (m²/s², planar)
  double guard_sq_error_walking = 0.0;  // the same against his walking velocity (sway removed)
  // Following: the FALL_GUARD cycles after the walker first reached its reference (within
  // 0.05 m/s) in which the gentle stop's envelope did not hold the reference below the patient.
  long follow_cycles = 0;
  double follow_sq_error = 0.0;
  bool completed = true;
  std::string error;   // a simulation that stopped, a start that failed
  std::string source;  // recorded: the trials played
};

struct FallRunOptions {
  std::string scenario;    // for the record
  std::string controller;  // psr-mpc | mpc | tracking
  double seconds = 60.0;
  double impact_s = kNoTime;   // recorded: where to read the displacement at impact
  double event_start_s = 0.0;  // recorded: the event trial's start (the tiers' figures from it)
  std::string telemetry_file;  // "": none (else the daemon's telemetry and the truth beside it)
};

/// The configuration overrides a controller name stands for: psr-mpc is the product (MPC,
/// FALL_GUARD on the trigger, pacing); mpc and tracking follow the prescription whatever the
/// patient does (the paper's baselines): alarms are counted, FALL_GUARD and pacing are off.
/// Throws ConfigError for another name.
std::vector<std::string> fallControllerOverrides(const std::string& controller);
std::vector<std::string> fallControllerNames();

/// One run of `config` (scenario and controller overrides applied, sim.seed set).
FallRun runFallScenario(const WalkerConfig& config, const std::string& config_path,
                        const FallRunOptions& options);

struct FallSummary {
  int runs = 0;
  int skipped = 0;  // runs that could not be run (a recording that could not be read)
  int falls = 0;
  int prevented = 0;             // runs with an incoordination event and no fall
  int alarms = 0;                // runs with an alarm
  int false_alarms = 0;          // runs with an alarm and no event
  double mean_lead_s = kNoTime;  // alarm before the loss of balance (the baseline's, if given)
  double velocity_rmse_after_alarm = kNoTime;          // pooled over every FALL_GUARD cycle
  double walking_velocity_rmse_after_alarm = kNoTime;  // against the walking velocity (truth)
  double following_velocity_rmse = kNoTime;  // against the IR measurement, following cycles
  double max_relative_displacement_m = 0.0;
  double max_force_n = 0.0;
  long force_violations = 0;
  double max_rms_position_error_m = 0.0;  // the worst run's TRACK error against the prescription
  // recorded: the relative displacement at the recording's impact (fall trials), FALL_GUARD
  // in the activity trials.
  int impact_runs = 0;
  int within_radius = 0;  // displacement at impact within the support radius
  double median_displacement_at_impact_m = kNoTime;
  double baseline_median_displacement_at_impact_m = kNoTime;
  int activity_runs = 0;     // recorded runs without a fall in the recording
  int activity_guard = 0;    // of which entered FALL_GUARD
  int activity_caution = 0;  // of which reached CAUTION (or higher) in their event trial
  // The tiers over every run (issue 21): runs with CAUTION or higher, those without an event;
  // the tracked time from each run's event start, the CAUTION time and episodes in it, and the
  // FALL_GUARD entries in it of runs without a fall in the recording (false ones).
  int caution_alarms = 0;
  int false_caution_alarms = 0;
  double tracked_s = 0.0;
  double caution_time_s = 0.0;
  int caution_entries = 0;
  int false_guard_after_start = 0;
  // Against a baseline controller on the same runs (empty when none was run):
  std::string baseline;
  int baseline_falls = 0;
  int prevented_of_baseline_falls = 0;
  int caused_falls = 0;  // falls where the baseline had none
  double lead_median_s = kNoTime;
  double lead_p5_s = kNoTime;
  int leads = 0;  // runs with both a baseline fall and an alarm
};

/// `baseline` may be empty, else one run per entry of `runs`, in the same order.
/// `support_radius_m` judges the displacement at a recorded impact.
FallSummary summarize(const std::vector<FallRun>& runs, const std::vector<FallRun>& baseline,
                      const std::string& baseline_name, int skipped,
                      double support_radius_m = 0.25);

}  // namespace walker::app
