#pragma once
// walkerd (SPEC §10): the controller daemon. One real-time thread runs the control loop
// (ControlLoop over the devices of [hal], or a SimSession with --sim); a housekeeping thread
// writes the telemetry, logs the loop's events and talks to systemd; the control socket has its
// own thread, PSR re-estimation its own; the main thread waits for signals. They share only
// Channels (channels.hpp). docs/daemon.md describes the whole of it.
#include <optional>
#include <string>
#include <vector>

namespace walker::daemon {

struct DaemonOptions {
  std::string config = "/etc/walkerd/walkerd.toml";
  std::vector<std::string> overrides;         // --set KEY=VALUE
  bool sim = false;                           // the in-process simulated walker
  bool fast = false;                          // --sim only: as fast as the CPU allows
  double duration_s = 0.0;                    // 0: until SIGTERM / SIGINT
  std::optional<std::string> control_socket;  // overrides daemon.control_socket
  std::optional<std::string> telemetry_file;  // overrides daemon.telemetry_file
};

/// Runs the daemon; returns the exit code: 0 after a clean stop, 1 for a runtime failure
/// (a device that cannot be opened, a socket that is held), 2 for a bad configuration, model
/// or command line. Errors are one line on stderr naming the key, file or device.
int runDaemon(const DaemonOptions& options);

}  // namespace walker::daemon
