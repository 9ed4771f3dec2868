#pragma once
// walkerd's figures in the Prometheus text exposition format (version 0.0.4), for node_exporter's
// textfile collector (docs/metrics.md lists every metric). A pure function of the loop's status
// snapshot and of what the daemon's other threads count: no clock, no I/O, so its output is
// tested byte for byte (tests/daemon/test_metrics.cpp) and checked by `promtool check metrics`.
//
// Conventions (https://prometheus.io/docs/practices/naming/): every name starts with walkerd_,
// counters end in _total, times are in seconds, what varies is a label, never part of a name. A
// state (mode, stop phase, risk tier, bus state, latched fault) is a state set: one gauge series
// per possible value, the current one 1, the others 0, so that every value is always present.
// An input never received has the age +Inf: it is older than any timeout, which is what the
// supervisor makes of it too. No sample carries a timestamp (the textfile collector refuses
// them); node_exporter reports the file's modification time beside it.
#include <array>
#include <cstdint>
#include <string>

#include "status.hpp"

namespace walker::daemon {

/// What the metrics show besides the loop's snapshot.
struct MetricsContext {
  std::string version;
  bool running = true;  // false in the last file, written as walkerd exits cleanly
  /// The supervisor's timeouts (s), in the order of kMetricsInputs: the running configuration's,
  /// a reload's once there was one.
  std::array<double, 4> input_timeout_s{};
  std::uint64_t telemetry_written = 0;  // records written to the telemetry file
  std::uint64_t telemetry_lost = 0;     // records the telemetry file could not take
  std::uint64_t metrics_write_failures = 0;
};

/// The inputs' label values, in the order of MetricsContext::input_timeout_s (the names of
/// `walkerctl status`'s "inputs").
inline constexpr const char* kMetricsInputs[] = {"imu", "patient_speed", "robot_pose", "drives"};

/// The whole file: every family with its # HELP and # TYPE lines, ending in a newline.
std::string renderMetrics(const StatusSnapshot& s, const MetricsContext& c);

}  // namespace walker::daemon
