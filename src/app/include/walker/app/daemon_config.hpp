#pragma once
// The daemon's own sections of walkerd.toml (SPEC §8, §10): which controller TRACK mode runs,
// the supervisor's timeouts and fault streaks, how the reference joins the path and how the
// walker stops, and the process set-up (sockets, locks, logging, real-time). Keys, ranges and
// documentation are in the configuration table (src/app/config_keys_daemon.cpp); the defaults
// here are the documented ones.
#include <string>
#include <vector>

#include "walker/control/fall_trigger.hpp"
#include "walker/control/input_plausibility.hpp"
#include "walker/control/paced_reference.hpp"
#include "walker/control/reference_join.hpp"
#include "walker/control/risk_tier.hpp"

namespace walker::app {

struct ControlConfig {
  std::string track_controller = "mpc";  // TRACK mode's wheel controller: mpc | tracking
};

/// SPEC §8: every input has an age and a timeout; streaks and storms of faults stop the walker.
struct SupervisorConfig {
  double imu_timeout_s = 0.1;    // chest IMU
  double speed_timeout_s = 0.2;  // IR patient speed
  double pose_timeout_s = 0.1;   // camera pose
  double drive_timeout_s = 0.1;  // drive feedback
  int solver_failure_streak = 3;
  int crc_storm_errors = 20;  // checksum/CRC/error frames within crc_storm_window_s → SAFE_STOP
  double crc_storm_window_s = 1.0;
  bool fall_guard = true;           // false: fall alarms are only counted
  bool auto_arm = false;            // --sim only: arm and enter start_mode at start
  std::string start_mode = "idle";  // with auto_arm: idle | track | active
  double at_rest_speed_mps = 0.02;  // standing still below this
  double at_rest_rate_rps = 0.02;
  double fall_guard_stop_hold_s = 1.0;  // FALL_GUARD ends after both stood still this long
  // What FALL_GUARD follows over the horizon: psr | persistence | blend | decel
  // (docs/fall_prevention.md measures each).
  std::string fall_guard_reference = "psr";
  double fall_guard_decel_mps2 = 0.1;  // the gentle stop's envelope (and decel's deceleration)
};

/// [trigger]: what enters FALL_GUARD besides the fall predictor (control/fall_trigger.hpp).
using TriggerConfig = control::FallTriggerParams;
/// [caution]: the graded response's first tier (control/risk_tier.hpp).
using CautionConfig = control::CautionParams;
/// [plausibility]: implausible camera poses, drive feedback against the camera
/// (control/input_plausibility.hpp).
using PlausibilityConfig = control::PlausibilityParams;
/// [pacing]: the prescription waits for a patient who lags (control/paced_reference.hpp).
using PacingConfig = control::PacingParams;

/// Entering TRACK/ACTIVE: the reference joins the path from the walker's own state within these
/// limits instead of stepping onto it (the paper's step start): the pure library's own parameters
/// (control/reference_join.hpp), read straight from [join].
using JoinConfig = control::JoinLimits;

/// Controlled stops (SAFE_STOP, stop/disarm, SIGTERM).
struct StopConfig {
  double decel_mps2 = 0.5;
  double angular_decel_rps2 = 0.5;
  double timeout_s = 3.0;  // braking lasts at most this long, then the forces ramp to zero
};

struct RealtimeConfig {
  bool lock_memory = true;  // mlockall
  int prefault_stack_kib = 512;
  int prefault_heap_kib = 4096;
  int fifo_priority = 80;         // SCHED_FIFO priority of the loop thread (0 = normal scheduling)
  std::vector<int> cpu_affinity;  // CPUs for the loop thread; empty = any
};

/// [daemon.metrics]: the Prometheus textfile (docs/metrics.md), written by the housekeeping thread.
struct MetricsConfig {
  // Where walkerd.prom goes ("" = no metrics): the folder the package's tmpfiles.d makes and
  // links into node_exporter's textfile directory.
  std::string textfile_dir = "/run/walkerd-metrics";
  double interval_s = 5.0;  // written every this many seconds
};

/// [daemon.recording]: the MCAP recordings a walker keeps (docs/telemetry.md, "MCAP recordings"),
/// rotated by size and time, the folder held under a quota.
struct RecordingConfig {
  // Where they go on a walker when daemon.telemetry_file is "" ("" = none): the StateDirectory.
  std::string dir = "/var/lib/walkerd/recordings";
  int max_file_mib = 256;  // a file is closed and the next one begun at this size ...
  int max_file_s = 3600;   // ... or after this long
  int quota_mib = 4096;    // the oldest files are removed to keep the folder under this
  int zstd_level = 3;
  std::string walker_id;   // "" = the host's name
  std::string patient_id;  // who walks (the trainer's subject split); "" = unknown
};

struct DaemonConfig {
  std::string telemetry_file;  // "" = none; relative paths from the configuration's folder
  // The crash-proof ring of the last records on tmpfs (app/flight_recorder.hpp); "" = none;
  // its copy on the disk every second, for a power cut ("" = none).
  std::string flight_recorder = "/run/walkerd/flight.wfr";
  std::string flight_recorder_copy = "/var/lib/walkerd/flight.wfr";
  double flight_recorder_s = 30.0;
  std::string control_socket = "/run/walkerd/control.sock";
  std::string control_group = "walkerd";  // this group (and root) may send moving commands
  std::string lock_dir = "/run/walkerd";  // instance locks of the devices (created if missing)
  std::string log_level = "info";         // trace | debug | info | warn | error
  // `walkerctl inject` may fail the QP or overrun the loop (docs/daemon.md, "Fault injection");
  // off on a walker with a patient, as PX4's SYS_FAILURE_EN.
  bool fault_injection = false;
  RealtimeConfig realtime;
  MetricsConfig metrics;
  RecordingConfig recording;
};

}  // namespace walker::app
