#pragma once
// Active training on the in-process simulated walker (paper 001 §4; `walkerctl scenario
// active`): K repetitions of the training path, each from the same start X(0) with fresh sensor
// noise and gait, the same patient and the same (uncertain) COG offset, the controller's
// learning carried from one repetition to the next — and through the learning file, when one is
// configured, across restarts of the process. Iteration numbers k count every repetition ever
// learned into that file, so a resumed run continues at the k where the last one stopped.
//
// Each repetition is a SimSession (the daemon's cycle on the simulated HAL) that starts from X(0)
// (the real walker would be walked back to the start) and enters ACTIVE; the repetition ends
// when ACTIVE does, by itself, after active.repetition_s.
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "walker/app/walker_config.hpp"

namespace walker::app {

struct ActiveIteration {
  int k = 0;
  bool completed = true;  // false: the simulation stopped with `error`
  std::string error;
  bool learned = false;                   // the controller kept this repetition's learning
  double rms_position_error_m = 0.0;      // planar |p − p_d| after active.settle_s
  double max_position_error_m = 0.0;      // the same, largest
  double rms_velocity_error_mps = 0.0;    // planar |v − v_patient| after active.settle_s, against
                                          // the patient's (simulated, true) walking velocity
  double max_force_n = 0.0;               // largest |fᵢ| commanded in the repetition
  double rms_position_error_all_m = 0.0;  // over the whole repetition, the approach included
  double max_displacement_m = 0.0;        // patient from the support point, after settle_s
  // ILC only (NaN otherwise), after active.decision_settle_s:
  double in_step_fraction = std::numeric_limits<double>::quiet_NaN();  // |V − V̂| ≤ τ_v, all axes
  Vec3 in_step_axis = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  double in_step_true_fraction = std::numeric_limits<double>::quiet_NaN();     // against the truth
  double patient_estimate_rms_mps = std::numeric_limits<double>::quiet_NaN();  // |V̂ − V_true|
  double saturated_fraction = std::numeric_limits<double>::quiet_NaN();
  // The planar position error that the velocity reference's departure from the path holds
  // (control::heldPositionError, eq. 8–9 with z = 0), RMS after active.settle_s: the floor
  // that no learning removes. 0 when the ILC tracks the path's velocity.
  double rms_held_position_error_m = std::numeric_limits<double>::quiet_NaN();
};

struct ActiveOptions {
  int iterations = 10;
  std::string controller = "ilc";
  std::string config_path;    // the configuration's file (the fall model is found beside it)
  std::string learning_file;  // overrides active.learning_file when not empty
  std::string telemetry_dir;  // one CSV per repetition (CONTROLLER_KK.csv) when not empty
  std::function<void(const ActiveIteration&)> progress;  // after each repetition (and its save)
  std::function<void(const std::string&)> notice;        // learning file loaded / refused
};

struct ActiveSession {
  std::string controller;
  std::uint64_t seed = 0;
  double true_cog_offset_m = 0.0;
  std::vector<ActiveIteration> iterations;
};

/// Runs the repetitions. `config` must carry the "active" scenario's overrides (a training path
/// and a leading patient). Throws ConfigError for a controller or configuration that cannot run,
/// std::runtime_error when the learning file cannot be written.
ActiveSession runActiveTraining(const WalkerConfig& config, const ActiveOptions& options);

/// Draws paper 001 Fig. 1–5 from the CSV files in `dir` with tools/plot_active.py (Debian's
/// /usr/bin/python3 and matplotlib). Returns the script's exit code.
int plotActiveTraining(const std::string& dir);

}  // namespace walker::app
