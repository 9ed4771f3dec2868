#include "fault_schedule.hpp"

#include <array>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <utility>

namespace walker::walkersim {

namespace {

struct KindInfo {
  const char* name;
  FaultKind kind;
  enum Value : std::uint8_t { kNone, kProbability, kNumber, kTypes, kFlags } value;
  bool needs_duration;  // a fault with no natural "for good"
};

constexpr std::array<KindInfo, 16> kKinds = {{
    {"imu_unplug", FaultKind::kImuUnplug, KindInfo::kNone, true},
    {"imu_stall", FaultKind::kImuStall, KindInfo::kNone, true},
    {"imu_garbage", FaultKind::kImuGarbage, KindInfo::kProbability, false},
    {"imu_checksum", FaultKind::kImuChecksum, KindInfo::kProbability, false},
    {"imu_time_jump", FaultKind::kImuTimeJump, KindInfo::kNumber, false},
    {"udp_mute", FaultKind::kUdpMute, KindInfo::kTypes, false},
    {"udp_nan", FaultKind::kUdpNan, KindInfo::kTypes, false},
    {"udp_duplicate", FaultKind::kUdpDuplicate, KindInfo::kProbability, false},
    {"udp_seq_jump", FaultKind::kUdpSeqJump, KindInfo::kNumber, false},
    {"udp_pose_jump", FaultKind::kUdpPoseJump, KindInfo::kNumber, false},
    {"udp_pose_turn", FaultKind::kUdpPoseTurn, KindInfo::kNumber, false},
    {"can_silent", FaultKind::kCanSilent, KindInfo::kNone, false},
    {"can_bus_off", FaultKind::kCanBusOff, KindInfo::kNone, false},
    {"can_flags", FaultKind::kCanFlags, KindInfo::kFlags, false},
    {"can_error", FaultKind::kCanError, KindInfo::kProbability, false},
    {"can_freeze", FaultKind::kCanFreeze, KindInfo::kNone, false},
}};

bool number(const std::string& s, double& v) {
  if (s.empty()) return false;
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(v);
}

std::string valueOf(const KindInfo& k, const std::string& text, double& v) {
  switch (k.value) {
    case KindInfo::kNone:
      if (!text.empty()) return std::string(k.name) + " takes no value";
      v = 1.0;
      return {};
    case KindInfo::kProbability:
      if (!number(text, v) || v < 0.0 || v > 1.0)
        return std::string(k.name) + ": the value must be a probability in [0, 1], got '" + text +
               "'";
      return {};
    case KindInfo::kNumber:
      if (!number(text, v)) return std::string(k.name) + ": the value must be a number";
      return {};
    case KindInfo::kTypes:
      if (text == "speed")
        v = 1;
      else if (text == "pose")
        v = 2;
      else if (text == "both")
        v = 3;
      else
        return std::string(k.name) + ": the value must be speed, pose or both, got '" + text + "'";
      return {};
    case KindInfo::kFlags: {
      char* end = nullptr;
      const unsigned long f = std::strtoul(text.c_str(), &end, 0);
      if (text.empty() || end != text.c_str() + text.size() || f > 0xFF)
        return std::string(k.name) + ": the value must be status flags 0 … 0xFF, got '" + text +
               "'";
      v = static_cast<double>(f);
      return {};
    }
  }
  return "unknown value type";
}

}  // namespace

const char* toString(FaultKind k) noexcept {
  for (const auto& i : kKinds)
    if (i.kind == k) return i.name;
  return "unknown";
}

std::string parseFault(const std::string& spec, std::int64_t now_ns, std::vector<FaultEvent>& out) {
  const auto at = spec.find('@');
  if (at == std::string::npos) return "fault '" + spec + "': expected KIND@T[+D][=V]";
  const std::string name = spec.substr(0, at);
  const KindInfo* info = nullptr;
  for (const auto& k : kKinds)
    if (name == k.name) info = &k;
  if (info == nullptr) {
    std::string known;
    for (const auto& k : kKinds)
      known += std::string(known.empty() ? "" : ", ") + k.name;
    return "fault '" + spec + "': unknown kind '" + name + "' (known: " + known + ")";
  }
  std::string rest = spec.substr(at + 1);
  std::string value_text;
  if (const auto eq = rest.find('='); eq != std::string::npos) {
    value_text = rest.substr(eq + 1);
    rest.resize(eq);
  }
  std::string duration_text;
  if (const auto plus = rest.find('+'); plus != std::string::npos) {
    duration_text = rest.substr(plus + 1);
    rest.resize(plus);
  }
  double t = 0.0, d = -1.0, v = 0.0;
  if (!number(rest, t) || t < 0.0)
    return "fault '" + spec + "': the time T must be a number of seconds >= 0";
  if (!duration_text.empty() && (!number(duration_text, d) || d <= 0.0))
    return "fault '" + spec + "': the duration D must be a number of seconds > 0";
  if (info->needs_duration && d < 0.0) return "fault '" + spec + "': " + name + " needs +D";
  if (auto e = valueOf(*info, value_text, v); !e.empty()) return "fault '" + spec + "': " + e;
  FaultEvent on;
  on.at_ns = now_ns + std::llround(t * 1e9);
  on.kind = info->kind;
  on.value = v;
  on.duration_ns = d < 0.0 ? -1 : std::llround(d * 1e9);
  on.spec = spec;
  out.push_back(on);
  if (d > 0.0 && info->kind != FaultKind::kImuStall) {  // a stall ends by itself
    FaultEvent off = on;
    off.at_ns = on.at_ns + on.duration_ns;
    off.on = false;
    out.push_back(off);
  }
  return {};
}

bool applyFault(const FaultEvent& e, sim::WireFaults& f, sim::DeviceSimulator& devices) {
  const double v = e.on ? e.value : 0.0;
  const auto bits = static_cast<std::uint8_t>(std::lround(e.value));
  auto setBits = [&](std::uint8_t& field) {
    field = e.on ? static_cast<std::uint8_t>(field | bits)
                 : static_cast<std::uint8_t>(field & static_cast<std::uint8_t>(~bits));
  };
  switch (e.kind) {
    case FaultKind::kImuUnplug:
      return false;
    case FaultKind::kImuStall:
      devices.stallImu(e.duration_ns);
      return true;
    case FaultKind::kImuGarbage:
      f.imu_garbage_probability = v;
      break;
    case FaultKind::kImuChecksum:
      f.imu_checksum_probability = v;
      break;
    case FaultKind::kImuTimeJump:
      f.imu_time_jump_ms = std::llround(v);
      break;
    case FaultKind::kUdpMute:
      setBits(f.udp_mute);
      break;
    case FaultKind::kUdpNan:
      setBits(f.udp_nonfinite);
      break;
    case FaultKind::kUdpDuplicate:
      f.udp_duplicate_probability = v;
      break;
    case FaultKind::kUdpSeqJump:
      f.udp_sequence_jump = std::llround(v);
      break;
    case FaultKind::kCanSilent:
      f.can_silent = e.on;
      break;
    case FaultKind::kCanBusOff:
      f.can_bus_off = e.on;
      break;
    case FaultKind::kCanFlags:
      f.can_status_flags = e.on ? bits : 0;
      break;
    case FaultKind::kCanError:
      f.can_error_probability = v;
      break;
    case FaultKind::kUdpPoseJump:
      f.udp_pose_offset_m = v;
      break;
    case FaultKind::kUdpPoseTurn:
      f.udp_pose_turn_rad = v * std::numbers::pi / 180.0;
      break;
    case FaultKind::kCanFreeze:
      f.can_freeze = e.on;
      break;
  }
  return devices.setFaults(f);
}

}  // namespace walker::walkersim
