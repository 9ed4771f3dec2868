#include "daemon_settings.hpp"

#include <filesystem>

#include <spdlog/spdlog.h>

#include "walker/app/logging.hpp"

namespace walker::daemon {

namespace {
/// A relative path is taken from the configuration file's folder (as fall.model_file is).
std::string besideConfig(const std::string& path, const std::string& config) {
  if (path.empty() || std::filesystem::path(path).is_absolute()) return path;
  return (std::filesystem::path(config).parent_path() / path).string();
}
}  // namespace

DaemonSettings daemonSettings(const app::WalkerConfig& c, const DaemonOptions& o) {
  DaemonSettings s;
  (void)c;
  if (o.fast && !o.sim) throw app::ConfigError("--fast: only a simulated walker (--sim) runs faster than real time");
  s.telemetry_file = o.telemetry_file ? *o.telemetry_file : std::string();
  s.control_socket = o.control_socket ? *o.control_socket : std::string("/run/walkerd/control.sock");
  s.control_group = "walkerd";
  s.lock_dir = "/run/lock";
  s.log_level = "info";
  s.telemetry_file = o.telemetry_file ? *o.telemetry_file : besideConfig("", o.config);
  if (o.sim) s.auto_start = control::Mode::kTrack;  // TODO(config merge): supervisor.auto_arm
  return s;
}

void reloadConfig(const DaemonOptions& o, Channels&) {
  try {
    app::loadConfig(o.config, o.overrides);
    spdlog::info("SIGHUP: {} reloaded", o.config);
  } catch (const std::exception& e) {
    spdlog::error("SIGHUP: reload refused, the running configuration stays: {}", e.what());
  }
}

}  // namespace walker::daemon
