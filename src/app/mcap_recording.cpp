// readRecording(): walkerd's channels of an MCAP file decoded (mcap_reader.hpp). Each message is
// checked against its own channel's schema, as the file states it — the subset of JSON Schema
// walkerd writes: an object's required and allowed properties, a property's type(s) and enum —
// so a file from another build, or damaged messages under an intact CRC, are named channel by
// channel and message by message instead of being misread.
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "walker/app/mcap_reader.hpp"
#include "walker/app/mcap_telemetry.hpp"

namespace walker::app {

namespace {

using Json = nlohmann::ordered_json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool hasType(const Json& value, const std::string& type) {
  if (type == "number") return value.is_number();
  if (type == "integer") return value.is_number_integer() || value.is_number_unsigned();
  if (type == "string") return value.is_string();
  if (type == "array") return value.is_array();
  if (type == "null") return value.is_null();
  if (type == "object") return value.is_object();
  if (type == "boolean") return value.is_boolean();
  return false;
}

std::string kindOf(const Json& v) {
  return v.is_null()     ? "null"
         : v.is_number() ? "a number"
         : v.is_string() ? "a string"
         : v.is_array()  ? "an array"
         : v.is_object() ? "an object"
                         : "a boolean";
}

/// "" when `m` fits `schema`, else what does not.
std::string mismatch(const Json& m, const Json& schema) {
  if (!m.is_object()) return "the message is " + kindOf(m) + ", the schema says an object";
  const Json& props = schema.contains("properties") ? schema["properties"] : Json::object();
  if (schema.contains("required"))
    for (const auto& r : schema["required"])
      if (r.is_string() && !m.contains(r.get<std::string>()))
        return "field '" + r.get<std::string>() + "' is missing";
  for (const auto& [k, v] : m.items()) {
    if (!props.contains(k)) {
      const auto closed = schema.find("additionalProperties");
      if (closed != schema.end() && closed->is_boolean() && !closed->get<bool>())
        return "field '" + k + "' is not in the schema";
      continue;
    }
    const Json& p = props[k];
    if (p.contains("type")) {
      const Json& t = p["type"];
      bool ok = false;
      std::string said;
      for (const auto& one : t.is_array() ? t : Json::array({t})) {
        if (!one.is_string()) continue;  // not a type name: says nothing
        ok = ok || hasType(v, one.get<std::string>());
        if (!said.empty()) said += " or ";
        said += one.get<std::string>();
      }
      if (!ok && !said.empty()) {
        std::string why = "field '" + k + "' is ";
        why += kindOf(v);
        why += ", the schema says ";
        why += said;
        return why;
      }
    }
    if (p.contains("enum") && std::find(p["enum"].begin(), p["enum"].end(), v) == p["enum"].end())
      return "field '" + k + "' = " + v.dump() + " is not one of " + p["enum"].dump();
  }
  return "";
}

double number(const Json& m, const char* key) {
  return m.contains(key) && m[key].is_number() ? m[key].get<double>() : kNaN;
}

RecordedEvent eventOf(const Json& m, const std::string& kind) {
  RecordedEvent e;
  e.t_s = number(m, "t_s");
  e.kind = m.contains("kind") && m["kind"].is_string() ? m["kind"].get<std::string>() : kind;
  e.text = m.contains("text") && m["text"].is_string() ? m["text"].get<std::string>() : "";
  for (const auto& [k, v] : m.items()) {
    if (v.is_string()) e.fields[k] = v.get<std::string>();
    if (v.is_array()) {
      std::string joined;
      for (const auto& x : v)
        if (x.is_string()) {
          if (!joined.empty()) joined += ',';
          joined += x.get<std::string>();
        }
      e.fields[k] = joined;
    }
  }
  e.p_fall = number(m, "p_fall");
  e.at_s = number(m, "at_s");
  return e;
}

}  // namespace

double Recording::value(std::size_t i, const std::string& name) const {
  for (std::size_t f = 0; f < cycle_fields.size(); ++f)
    if (cycle_fields[f] == name)
      return i < cycles ? cycle_values[i * cycle_fields.size() + f] : kNaN;
  return kNaN;
}

std::string Recording::meta(const std::string& record, const std::string& key) const {
  const auto r = file.metadata.find(record);
  if (r == file.metadata.end()) return "";
  const auto k = r->second.find(key);
  return k == r->second.end() ? "" : k->second;
}

Recording readRecording(const std::string& path) {
  return decodeRecording(readMcap(path));
}

Recording decodeRecording(McapFile file) {
  Recording rec;
  rec.file = std::move(file);
  std::map<std::uint16_t, Json> schemas;
  std::map<std::uint16_t, std::uint64_t> counts;
  std::uint16_t cycle_channel = 0;
  for (const auto& [id, c] : rec.file.channels) {
    Json s = Json::parse(c.schema, nullptr, false);
    if (c.message_encoding != "json" || s.is_discarded() || !s.is_object()) {
      if (c.topic.rfind("/walker/", 0) == 0)
        rec.schema_errors.push_back("channel " + c.topic + ": not JSON with a JSON Schema (" +
                                    c.message_encoding + ", " + c.schema_encoding + ")");
      continue;
    }
    if (c.topic == topic::kCycle) {
      cycle_channel = id;
      if (s.contains("properties"))
        for (const auto& [k, v] : s["properties"].items())
          rec.cycle_fields.push_back(k);
    }
    schemas[id] = std::move(s);
  }
  for (const McapMessage& msg : rec.file.messages) {
    const auto ch = rec.file.channels.find(msg.channel_id);
    const auto schema = schemas.find(msg.channel_id);
    if (ch == rec.file.channels.end() || schema == schemas.end()) continue;
    const std::string& t = ch->second.topic;
    const std::uint64_t n = counts[msg.channel_id]++;
    try {
      const Json m = Json::parse(msg.data, nullptr, false);
      std::string bad = m.is_discarded() ? "not valid JSON" : mismatch(m, schema->second);
      if (!bad.empty()) {
        char when[48];
        std::snprintf(when, sizeof when, " (log time %.3f s)",
                      static_cast<double>(msg.log_time_ns) * 1e-9);
        std::string line = "channel " + t;
        line += ": message ";
        line += std::to_string(n);
        line += when;
        line += ": ";
        line += bad;
        rec.schema_errors.push_back(std::move(line));
        if (m.is_discarded() || !m.is_object()) continue;
      }
      if (msg.channel_id == cycle_channel) {
        for (const std::string& f : rec.cycle_fields)
          rec.cycle_values.push_back(number(m, f.c_str()));
        ++rec.cycles;
      } else if (t == topic::kImu) {
        msg::ImuSample s;
        const double t_s = number(m, "t_s");
        s.t_ns = std::isfinite(t_s) && std::abs(t_s) < 9e9 ? std::llround(t_s * 1e9) : 0;
        s.accel_mps2 = {number(m, "ax"), number(m, "ay"), number(m, "az")};
        s.gyro_rps = {number(m, "gx"), number(m, "gy"), number(m, "gz")};
        s.angle_rad = {number(m, "roll"), number(m, "pitch"), number(m, "yaw")};
        rec.imu.push_back(s);
        rec.imu_seq.push_back(
            m.contains("seq") && m["seq"].is_number_unsigned() ? m["seq"].get<std::uint64_t>() : 0);
      } else if (t == topic::kEvents) {
        rec.events.push_back(eventOf(m, "event"));
      } else if (t == topic::kCommands) {
        rec.commands.push_back(eventOf(m, "command"));
      } else if (t == topic::kReloads) {
        rec.reloads.push_back(eventOf(m, "reload"));
      } else if (t == topic::kMarks) {
        rec.marks.push_back(eventOf(m, "mark"));
      }
    } catch (const nlohmann::json::exception& e) {  // a schema this reader cannot follow
      std::string line = "channel " + t;
      line += ": message ";
      line += std::to_string(n);
      line += ": ";
      line += e.what();
      rec.schema_errors.push_back(std::move(line));
    }
  }
  // Decoded: only the raw messages of other channels stay (an hour is ~700 MB of JSON text).
  std::erase_if(rec.file.messages, [&](const McapMessage& msg) {
    const auto ch = rec.file.channels.find(msg.channel_id);
    return ch != rec.file.channels.end() && schemas.count(msg.channel_id) != 0 &&
           ch->second.topic.rfind("/walker/", 0) == 0;
  });
  return rec;
}

}  // namespace walker::app
