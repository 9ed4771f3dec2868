#include "walker/app/recording_metadata.hpp"

#include <unistd.h>

#include <cstdio>
#include <ctime>
#include <fstream>
#include <iterator>
#include <vector>

#include "walker/app/config_table.hpp"
#include "walker/app/fall_model_file.hpp"
#include "walker/app/recorded_trials.hpp"
#include "walker/app/walker_config.hpp"
#include "walker/protocol/crc32.hpp"

namespace walker::app {

namespace {

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

/// The model file's CRC and format, and the operating points it carries (or why not).
McapMetadata fallModelRecord(const WalkerConfig& c) {
  McapMetadata m{{"file", c.fall.model_file}, {"enabled", c.fall.enabled ? "true" : "false"}};
  std::ifstream in(c.fall.model_file, std::ios::binary);
  const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)),
                                         std::istreambuf_iterator<char>());
  if (bytes.empty()) {
    m["error"] = "cannot read the model file";
    return m;
  }
  char crc[16];
  std::snprintf(crc, sizeof crc, "%08x", protocol::crc32(bytes));
  m["crc32"] = crc;
  m["bytes"] = std::to_string(bytes.size());
  if (bytes.size() >= 10) m["format_version"] = std::to_string(bytes[8] | (bytes[9] << 8));
  try {
    const predict::FallModel model = parseFallModel(bytes, c.fall.model_file);
    m["model_rate_hz"] = number(model.rate_hz);
    m["guard_threshold"] =
        number(c.fall.guard_threshold > 0.0 ? c.fall.guard_threshold : model.guard.threshold);
    m["caution_threshold"] =
        number(c.fall.caution_threshold > 0.0 ? c.fall.caution_threshold : model.caution.threshold);
  } catch (const FallModelError& e) {
    m["error"] = e.what();
  }
  return m;
}

}  // namespace

std::string utcNow(const char* format) {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[64];
  return std::strftime(buf, sizeof buf, format, &tm) > 0 ? buf : "";
}

std::string softwareVersion() {
  return WALKER_VERSION;
}

std::string walkerId(const WalkerConfig& c) {
  if (!c.daemon.recording.walker_id.empty()) return c.daemon.recording.walker_id;
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0) return "unknown";
  return host;
}

std::string effectiveConfigText(const WalkerConfig& c) {
  const ConfigTable& table = configTable();
  std::string text;
  std::string section;
  for (const ConfigKey& key : table.keys) {
    if (!key.alias_of.empty()) continue;
    if (key.section() != section) {
      section = key.section();
      text += (text.empty() ? "[" : "\n[") + section + "]\n";
    }
    text += key.leaf() + " = " + formatConfigValue(key, c) + "\n";
  }
  return text;
}

std::map<std::string, McapMetadata> recordingMetadata(const WalkerConfig& c,
                                                      const RecordingSource& s) {
  std::map<std::string, McapMetadata> out;
  std::string patient = c.daemon.recording.patient_id;
  if (patient.empty() && s.playback != nullptr) patient = s.playback->subject;
  out["walkerd"] = {{"version", softwareVersion()},
                    {"started_utc", utcNow("%Y-%m-%dT%H:%M:%SZ")},
                    {"source", s.source},
                    {"config_path", s.config_path},
                    {"loop_rate_hz", number(c.loop.rate_hz)},
                    {"imu_rate_hz", number(c.sim.sensors.imu.rate_hz)},
                    {"walker_id", walkerId(c)},
                    {"patient_id", patient},
                    {"clock", s.source == "sim" ? "simulation time, from 0 (s)"
                                                : "CLOCK_MONOTONIC of the walker's computer"}};
  out["config"] = {{"toml", effectiveConfigText(c)}};
  out["fall_model"] = fallModelRecord(c);
  const Vec3& rpy = c.fall.mount_rpy_rad;
  out["imu_mounting"] = {{"axis_map", c.fall.axis_map},
                         {"mount_rpy_rad", "[" + number(rpy.x()) + ", " + number(rpy.y()) + ", " +
                                               number(rpy.z()) + "]"}};
  if (s.playback != nullptr) {
    const RecordedCase& p = *s.playback;
    out["sim_playback"] = {{"subject", p.subject},
                           {"activity", p.activity},
                           {"trial", std::to_string(p.trial)},
                           {"fall", p.fall ? "true" : "false"},
                           {"event_start_s", number(p.event_start_s)},
                           {"onset_s", number(p.onset_s)},
                           {"impact_s", number(p.impact_s)},
                           {"event_source", p.event_source}};
  }
  return out;
}

}  // namespace walker::app
