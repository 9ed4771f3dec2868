#include "daemon_settings.hpp"

#include <filesystem>

#include <spdlog/spdlog.h>

#include "walker/app/config_table.hpp"
#include "walker/app/logging.hpp"
#include "walker/app/mcap_telemetry.hpp"

namespace walker::daemon {

DaemonSettings daemonSettings(const app::WalkerConfig& c, const DaemonOptions& o) {
  if (o.fast && !o.sim)
    throw app::ConfigError("--fast: only a simulated walker (--sim) runs faster than real time");
  if (c.supervisor.auto_arm && !o.sim)
    throw app::ConfigError(
        "supervisor.auto_arm: only a simulated walker (--sim) may arm itself; a real walker is "
        "armed by its operator (walkerctl arm)");
  DaemonSettings s;
  const app::DaemonConfig& d = c.daemon;
  // An option of its own (--telemetry, --control-socket) is the shell's, from the working
  // directory; a path key of the configuration was taken from the file's folder when read.
  s.telemetry_file = o.telemetry_file ? *o.telemetry_file : d.telemetry_file;
  s.control_socket = o.control_socket ? *o.control_socket : d.control_socket;
  s.control_group = d.control_group;
  s.lock_dir = d.lock_dir;
  s.log_level = d.log_level;
  s.fault_injection = d.fault_injection;
  s.metrics_dir = d.metrics.textfile_dir;
  s.metrics_interval_s = d.metrics.interval_s;
  const app::RealtimeConfig& rt = d.realtime;
  s.realtime.lock_memory = rt.lock_memory;
  s.realtime.prefault_stack_kib = static_cast<std::size_t>(rt.prefault_stack_kib);
  s.realtime.prefault_heap_kib = static_cast<std::size_t>(rt.prefault_heap_kib);
  s.realtime.fifo_priority = rt.fifo_priority;
  s.realtime.cpus = rt.cpu_affinity;
  if (auto e = hal::checkRealtimeOptions(s.realtime); !e.empty())
    throw app::ConfigError("daemon.realtime." + e);
  s.stop_limit_s = c.stop.timeout_s + 2.0;  // braking, then the release at the rate limit
  if (o.sim && c.supervisor.auto_arm)
    s.auto_start = c.supervisor.start_mode == "track"    ? control::Mode::kTrack
                   : c.supervisor.start_mode == "active" ? control::Mode::kActive
                                                         : control::Mode::kIdle;
  return s;
}

namespace {

/// {"t_s":…,"result":…,"applied":[…],"needs_restart":[…],"error":…} for /walker/reloads.
void noteReload(app::TelemetryFileWriter* recording, Channels& ch, const char* result,
                const std::vector<std::string>& applied, const std::vector<std::string>& restart,
                const std::string& error) {
  if (recording == nullptr) return;
  StatusSnapshot s;
  const double t_s = ch.status.tryLoad(s) ? s.t_s : 0.0;
  auto list = [](const std::vector<std::string>& keys) {
    std::string out = "[";
    for (const std::string& k : keys) {
      if (out.size() > 1) out += ',';
      app::appendJsonString(out, k);
    }
    return out + "]";
  };
  std::string json = R"({"t_s":)";
  app::appendJsonNumber(json, t_s);
  json += R"(,"result":)";
  app::appendJsonString(json, result);
  json +=
      R"(,"applied":)" + list(applied) + R"(,"needs_restart":)" + list(restart) + R"(,"error":)";
  app::appendJsonString(json, error);
  json += '}';
  recording->note(app::RecordingNote::kReload, t_s, json);
}

}  // namespace

void reloadConfig(const DaemonOptions& o, const app::WalkerConfig& running, Channels& ch,
                  app::TelemetryFileWriter* recording) {
  app::WalkerConfig next;
  try {
    next = app::loadConfig(o.config, o.overrides);
  } catch (const std::exception& e) {
    spdlog::error("SIGHUP: reload refused, the running configuration stays: {}", e.what());
    noteReload(recording, ch, "failed", {}, {}, e.what());
    return;
  }
  std::string reloaded, restart;
  std::vector<std::string> applied_keys, restart_keys;
  for (const app::ConfigChange& change : app::diffConfig(running, next)) {
    std::string& list = change.reloadable ? reloaded : restart;
    list += (list.empty() ? "" : ", ") + change.key + " = " + change.to;
    (change.reloadable ? applied_keys : restart_keys).push_back(change.key + " = " + change.to);
  }
  noteReload(recording, ch, "applied", applied_keys, restart_keys, "");
  if (reloaded.empty() && restart.empty()) {
    spdlog::info("SIGHUP: {} unchanged", o.config);
    return;
  }
  ch.supervisor.store(app::supervisorParams(next));
  spdlog::set_level(spdlog::level::from_str(next.daemon.log_level));
  if (!reloaded.empty()) spdlog::info("SIGHUP: reloaded {}", reloaded);
  if (!restart.empty())
    spdlog::warn("SIGHUP: not reloaded (needs a restart of walkerd): {}", restart);
}

}  // namespace walker::daemon
