#pragma once
// The daemon's own settings, from the configuration and the command line: where its socket,
// locks and telemetry live, how it sets up real time, how a simulated run starts — and the
// SIGHUP reload of what may change while the walker runs.
#include <string>

#include "channels.hpp"
#include "daemon.hpp"
#include "walker/app/cycle_setup.hpp"
#include "walker/app/telemetry_file.hpp"
#include "walker/app/walker_config.hpp"
#include "walker/hal/realtime.hpp"

namespace walker::daemon {

struct DaemonSettings {
  app::CycleOptions cycle;
  control::Mode auto_start = control::Mode::kIdle;  // --sim with supervisor.auto_arm
  std::string telemetry_file;                       // "" = none
  std::string control_socket;                       // "" = none
  std::string control_group;
  std::string lock_dir;
  std::string log_level;
  std::string metrics_dir;  // "" = no Prometheus textfile
  double metrics_interval_s = 5.0;
  hal::RealtimeOptions realtime;
  double stop_limit_s = 5.0;     // a controlled stop lasts at most this long before the exit
  bool fault_injection = false;  // daemon.fault_injection
};

/// Throws app::ConfigError for settings that cannot run: auto_arm without --sim (a real walker
/// never arms itself), --fast without --sim.
DaemonSettings daemonSettings(const app::WalkerConfig& config, const DaemonOptions& options);

/// SIGHUP: reads the configuration again; hands the reloadable values to the loop and the
/// logger, and logs (by key) what changed but needs a restart. A configuration that does not
/// load is refused and logged; the running one stays.
/// What the reload did goes to `recording` too (its /walker/reloads channel), when there is one.
void reloadConfig(const DaemonOptions& options, const app::WalkerConfig& running,
                  Channels& channels, app::TelemetryFileWriter* recording = nullptr);

}  // namespace walker::daemon
