// McapTelemetryWriter: walkerd's channels and their JSON Schemas (docs/telemetry.md).
#include "walker/app/mcap_telemetry.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>

#include "walker/app/csv_telemetry.hpp"
#include "walker/app/sim_session.hpp"
#include "walker/control/fall_trigger.hpp"

namespace walker::app {

namespace {

constexpr const char* kSchemaEncoding = "jsonschema";
constexpr const char* kJson = "json";

std::uint64_t nanoseconds(double t_s) {
  // The loop clock never runs backwards from 0; a negative or non-finite time is logged at 0.
  return std::isfinite(t_s) && t_s > 0.0 ? static_cast<std::uint64_t>(std::llround(t_s * 1e9)) : 0;
}

/// {"title": …, "type": "object", "properties": {…}, "required": [every property], closed}.
std::string objectSchema(const std::string& title, const std::string& description,
                         const std::vector<std::pair<std::string, std::string>>& properties,
                         const std::vector<std::string>& required) {
  std::string s = R"({"$schema":"http://json-schema.org/draft-07/schema#","title":)";
  appendJsonString(s, title);
  s += R"(,"description":)";
  appendJsonString(s, description);
  s += R"(,"type":"object","properties":{)";
  for (std::size_t i = 0; i < properties.size(); ++i) {
    if (i > 0) s += ',';
    appendJsonString(s, properties[i].first);
    s += ':' + properties[i].second;
  }
  s += R"(},"required":[)";
  for (std::size_t i = 0; i < required.size(); ++i) {
    if (i > 0) s += ',';
    appendJsonString(s, required[i]);
  }
  s += R"(],"additionalProperties":false})";
  return s;
}

const std::string kNumber = R"({"type":"number"})";
const std::string kNumberOrNull = R"({"type":["number","null"]})";
const std::string kString = R"({"type":"string"})";
const std::string kStrings = R"({"type":"array","items":{"type":"string"}})";

std::string cycleSchema(const std::vector<std::string>& names) {
  std::vector<std::pair<std::string, std::string>> p;
  p.reserve(names.size());
  for (const std::string& n : names)
    p.emplace_back(n, kNumberOrNull);
  return objectSchema("walker.CycleRecord",
                      "One control cycle: the CSV columns of docs/telemetry.md, same names and "
                      "units; null = not finite (an input's age before its first sample)",
                      p, names);
}

std::string imuSchema() {
  const std::vector<std::string> n = {"seq", "t_s", "ax",   "ay",    "az", "gx",
                                      "gy",  "gz",  "roll", "pitch", "yaw"};
  std::vector<std::pair<std::string, std::string>> p;
  p.emplace_back("seq", R"({"type":"integer","minimum":0})");
  for (std::size_t i = 1; i < n.size(); ++i)
    p.emplace_back(n[i], kNumberOrNull);
  return objectSchema("walker.ImuSample",
                      "A raw chest IMU sample as it arrived, the IMU's own axes (the mounting is "
                      "not applied): acc m/s^2, rate rad/s, attitude rad; t_s its receive time",
                      p, n);
}

std::string eventSchema() {
  return objectSchema(
      "walker.Event", "A supervisor event (docs/supervisor.md)",
      {{"t_s", kNumber},
       {"kind", R"({"enum":["transition","refused","fall_onset","learned","risk_tier"]})"},
       {"text", kString},
       {"from", kString},
       {"to", kString},
       {"cause", kString},
       {"command", kString},
       {"result", kString},
       {"refused_by", kString},
       {"tier", R"({"enum":["none","CAUTION","FALL_GUARD"]})"},
       {"p_fall", kNumberOrNull},
       {"sources", kStrings}},
      {"t_s", "kind", "text"});
}

std::string commandSchema() {
  return objectSchema("walker.Command", "An operator command through the control socket",
                      {{"t_s", kNumber},
                       {"seq", R"({"type":"integer","minimum":0})"},
                       {"command", kString},
                       {"result", kString},
                       {"refused_by", kString}},
                      {"t_s", "command", "result"});
}

std::string reloadSchema() {
  return objectSchema("walker.Reload", "A configuration reload (SIGHUP, walkerctl reload)",
                      {{"t_s", kNumber},
                       {"result", R"({"enum":["applied","failed"]})"},
                       {"applied", kStrings},
                       {"needs_restart", kStrings},
                       {"error", kString}},
                      {"t_s", "result"});
}

std::string markSchema() {
  return objectSchema("walker.Mark", "What the therapist marked: walkerctl mark",
                      {{"t_s", kNumber},
                       {"at_s", kNumber},
                       {"label", R"({"enum":["fall","near-fall","no-fall"]})"},
                       {"patient_id", kString}},
                      {"t_s", "at_s", "label"});
}

void field(std::string& out, const char* name, std::string_view value) {
  out += ',';
  appendJsonString(out, name);
  out += ':';
  appendJsonString(out, value);
}

}  // namespace

void appendJsonNumber(std::string& out, double v) {
  if (!std::isfinite(v)) {
    out += "null";
    return;
  }
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}

void appendJsonString(std::string& out, std::string_view s) {
  out += '"';
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += ch;
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += ch;
    }
  }
  out += '"';
}

std::string fallSourcesJson(unsigned bits) {
  static constexpr std::pair<unsigned, const char*> kNames[] = {
      {control::kSourceLstm, "FALL_PREDICTED"},
      {control::kSourceDisplacement, "displacement"},
      {control::kSourceSpeedGap, "speed_gap"},
      {control::kSourceLean, "lean"}};
  std::string s = "[";
  for (const auto& [bit, name] : kNames) {
    if ((bits & bit) == 0) continue;
    if (s.size() > 1) s += ',';
    appendJsonString(s, name);
  }
  return s + "]";
}

McapTelemetryWriter::McapTelemetryWriter(const std::string& path, TelemetryFileOptions options,
                                         McapWriterOptions mcap)
    : names_(telemetryFieldNames()) {
  mcap.on_error = std::move(options.on_error);
  mcap_ = std::make_unique<McapWriter>(path, std::move(mcap));
  // Metadata first: a file cut off after its first second still says where it came from.
  for (const auto& [name, m] : options.metadata)
    mcap_->addMetadata(name, m);
  auto channel = [&](const char* topic, const char* schema_name, const std::string& schema) {
    return mcap_->addChannel(mcap_->addSchema(schema_name, kSchemaEncoding, schema), topic, kJson);
  };
  cycle_ = channel(topic::kCycle, "walker.CycleRecord", cycleSchema(names_));
  imu_ = channel(topic::kImu, "walker.ImuSample", imuSchema());
  events_ = channel(topic::kEvents, "walker.Event", eventSchema());
  commands_ = channel(topic::kCommands, "walker.Command", commandSchema());
  reloads_ = channel(topic::kReloads, "walker.Reload", reloadSchema());
  marks_ = channel(topic::kMarks, "walker.Mark", markSchema());
  json_.reserve(2048);
}

McapTelemetryWriter::~McapTelemetryWriter() {
  if (!closed_) {
    drainNotes();
    mcap_->close();
  }
}

void McapTelemetryWriter::send(std::uint16_t channel, double t_s,
                               const std::string& json) noexcept {
  mcap_->message(channel, nanoseconds(t_s), json);
}

void McapTelemetryWriter::write(const telemetry::TelemetryRecord& record) {
  drainNotes();
  bool sent = false;
  try {
    telemetryValues(record, values_);
    json_ = '{';
    for (std::size_t i = 0; i < names_.size(); ++i) {
      if (i > 0) json_ += ',';
      appendJsonString(json_, names_[i]);
      json_ += ':';
      appendJsonNumber(json_, values_[i]);
    }
    json_ += '}';
    send(cycle_, record.t_s, json_);
    sent = true;
    if (record.risk_tier != tier_) {  // the graded response changed: an event of its own
      tier_ = record.risk_tier;
      static constexpr const char* kTier[] = {"none", "CAUTION", "FALL_GUARD"};
      const char* tier = tier_ >= 0 && tier_ <= 2 ? kTier[tier_] : "none";
      char text[96];
      std::snprintf(text, sizeof text, "%8.2f s  risk tier %s (P(fall) %.3f)", record.t_s, tier,
                    record.fall_probability);
      json_ = R"({"t_s":)";
      appendJsonNumber(json_, record.t_s);
      json_ += R"(,"kind":"risk_tier")";
      field(json_, "text", text);
      field(json_, "tier", tier);
      json_ += R"(,"p_fall":)";
      appendJsonNumber(json_, record.fall_probability);
      json_ += R"(,"sources":)" + fallSourcesJson(record.risk_sources) + '}';
      send(events_, record.t_s, json_);
    }
  } catch (...) {  // out of memory formatting: the record, or after it the tier's event, lost
    mcap_->lose(sent ? events_ : cycle_);
  }
}

void McapTelemetryWriter::writeImu(std::span<const msg::ImuSample> samples) {
  try {
    for (const msg::ImuSample& s : samples) {
      const double t_s = static_cast<double>(s.t_ns) * 1e-9;
      json_ = R"({"seq":)" + std::to_string(imu_seq_++) + R"(,"t_s":)";
      appendJsonNumber(json_, t_s);
      const std::pair<const char*, double> v[] = {
          {"ax", s.accel_mps2.x()},  {"ay", s.accel_mps2.y()},   {"az", s.accel_mps2.z()},
          {"gx", s.gyro_rps.x()},    {"gy", s.gyro_rps.y()},     {"gz", s.gyro_rps.z()},
          {"roll", s.angle_rad.x()}, {"pitch", s.angle_rad.y()}, {"yaw", s.angle_rad.z()}};
      for (const auto& [name, value] : v) {
        json_ += ",\"";
        json_ += name;
        json_ += "\":";
        appendJsonNumber(json_, value);
      }
      json_ += '}';
      send(imu_, t_s, json_);
    }
  } catch (...) {
    mcap_->lose(imu_);
  }
}

void McapTelemetryWriter::writeEvent(const SessionEvent& e) {
  try {
    static constexpr const char* kKinds[] = {"transition", "refused", "fall_onset", "learned"};
    json_ = R"({"t_s":)";
    appendJsonNumber(json_, e.t_s);
    json_ += R"(,"kind":)";
    appendJsonString(json_, kKinds[static_cast<int>(e.kind)]);
    field(json_, "text", describe(e));
    if (e.kind == SessionEvent::Kind::kTransition) {
      field(json_, "from", control::toString(e.transition.from));
      field(json_, "to", control::toString(e.transition.to));
      field(json_, "cause", control::toString(e.transition.cause));
    } else if (e.kind == SessionEvent::Kind::kRefused) {
      field(json_, "command", control::toString(e.command));
      field(json_, "result", control::toString(e.result));
      field(json_, "refused_by", control::toString(e.refused_by));
    }
    json_ += '}';
    send(events_, e.t_s, json_);
  } catch (...) {
    mcap_->lose(events_);
  }
}

void McapTelemetryWriter::note(RecordingNote kind, double t_s, const std::string& json) {
  notes_.push(kind, t_s, json, path());
}

void McapTelemetryWriter::drainNotes() noexcept {
  for (const RecordingNoteEntry& n : notes_.take()) {
    const std::uint16_t channel = n.kind == RecordingNote::kCommand  ? commands_
                                  : n.kind == RecordingNote::kReload ? reloads_
                                                                     : marks_;
    send(channel, n.t_s, n.json);
  }
}

void McapTelemetryWriter::flush() {
  drainNotes();
  mcap_->flush();
}

void McapTelemetryWriter::close() {
  if (closed_) return;
  closed_ = true;
  drainNotes();
  const bool ok = mcap_->close();
  if (recordsLost() > 0)
    throw std::runtime_error(path() + ": " + std::to_string(recordsLost()) +
                             " telemetry records could not be written (" + error() + ")");
  if (!ok) throw std::runtime_error(error());
}

}  // namespace walker::app
