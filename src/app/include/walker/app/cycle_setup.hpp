#pragma once
// The configuration → a control cycle's CycleSetup (include/walker/cycle/control_cycle.hpp): the
// one place where walkerd, walkerd --sim, every scenario and hal-check build their cycle.
#include <string>

#include "walker/app/walker_config.hpp"
#include "walker/cycle/control_cycle.hpp"

namespace walker::app {

struct CycleOptions {
  std::string track_controller;  // TRACK's: mpc | tracking; "" = control.track_controller
  bool hold_idle = false;        // the supervisor never leaves IDLE (hal-check)
  bool load_fall_model = true;   // false: none (then nothing may move; hal-check)
};

/// The supervisor's parameters of a configuration (also what a reload hands the loop).
control::SupervisorParams supervisorParams(const WalkerConfig& config, bool hold_idle = false);

/// Builds the setup; loads the fall model named by fall.model_file (a relative one was taken from
/// the configuration's folder when `config` was read) unless fall.enabled is false. Throws
/// ConfigError for an unknown controller and FallModelError (naming `config_path`, the key and the
/// model file) for a model that cannot be used.
cycle::CycleSetup makeCycleSetup(const WalkerConfig& config, const std::string& config_path,
                                 const CycleOptions& options = {});

/// Controllers selectable for TRACK mode by name.
std::vector<std::string> trackControllerNames();

}  // namespace walker::app
