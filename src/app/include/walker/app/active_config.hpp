#pragma once
// The [active] section: active training (SPEC §7, paper 001) — the velocity decision, the
// iterative learning controller and its repetitions. Its keys are in the configuration table
// (config_keys_active.cpp), which also documents them in config/walkerd.toml.
#include <string>

#include "walker/app/config_reader.hpp"
#include "walker/control/ilc_controller.hpp"

namespace walker::app {

struct ActiveConfig {
  double repetition_s = 20.0;  // one training repetition: the length of η̂'s memory
  double settle_s = 5.0;       // error figures skip the approach to the path (SPEC §11 figures)
  double decision_settle_s = 2.0;           // the decision's in-step figure skips this much
  double patient_velocity_window_s = 1.05;  // one stride at a 1.9 Hz cadence; 0 = raw IR
  std::string learning_file;                // "" = learning is not persisted
  control::IlcParams ilc;
  control::VelocityDecisionParams decision;
};

/// Reads [active] into `c` through the configuration table (keys named in messages), then
/// checkActive().
void readActive(ConfigReader& r, ActiveConfig& c, double rate_hz);
/// What spans keys of [active]: a repetition must fit the learning memory, and the walking
/// velocity's window the filter, at the loop rate `rate_hz`.
void checkActive(ConfigReader& r, const ActiveConfig& c, double rate_hz);

/// The controller's parameters for a loop period and seed.
control::ActiveTrainingParams activeTrainingParams(const ActiveConfig& cfg, double rate_hz,
                                                   std::uint64_t seed);

}  // namespace walker::app
