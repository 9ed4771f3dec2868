#include "walker/protocol/wheel_frames.hpp"

#include <algorithm>
#include <span>

#include "walker/protocol/bytes.hpp"

namespace walker::protocol {

namespace {

constexpr std::uint8_t kEnableBit = 0x01;
constexpr std::uint8_t kHeartbeatModeMax = 4;  // walker.dbc Heartbeat.Mode [0|4] (control::Mode)
// The encoders saturate symmetrically at ±32767 counts (±327.67 N): −32768, the one count the
// int16 has beyond, would make the negative limit larger than the positive one. The decoders take
// the DBC's whole range [−327.68|327.67], as another maker's encoder may send −32768.
constexpr std::int16_t kEncodeLimit = 32767;

CanFrame frame(std::uint32_t id, std::uint8_t dlc) noexcept {
  CanFrame f;
  f.id = id;
  f.dlc = dlc;
  return f;
}

FrameError expect(const CanFrame& f, std::uint32_t id, std::uint8_t dlc) noexcept {
  if (f.id != id || f.extended || f.remote) return FrameError::kWrongId;
  if (f.dlc != dlc) return FrameError::kWrongLength;
  return FrameError::kOk;
}

FrameError encodeVec4(const Vec4& v, double scale, std::uint32_t id, CanFrame& out,
                      bool* saturated) noexcept {
  if (!v.allFinite()) return FrameError::kNonFinite;
  CanFrame f = frame(id, 8);
  bool sat = false;
  for (int i = 0; i < 4; ++i) {
    const std::int16_t raw = std::max<std::int16_t>(quantizeI16(v[i], scale), -kEncodeLimit);
    sat = sat || raw == kEncodeLimit || raw == -kEncodeLimit;
    putI16(f.data, 2 * static_cast<std::size_t>(i), raw);
  }
  if (saturated != nullptr) *saturated = sat;
  out = f;
  return FrameError::kOk;
}

FrameError decodeVec4(const CanFrame& f, std::uint32_t id, double scale, Vec4& out) noexcept {
  if (auto e = expect(f, id, 8); e != FrameError::kOk) return e;
  for (int i = 0; i < 4; ++i)
    out[i] = getI16(f.data, 2 * static_cast<std::size_t>(i)) * scale;
  return FrameError::kOk;
}

}  // namespace

const char* toString(FrameError e) noexcept {
  switch (e) {
    case FrameError::kOk:
      return "ok";
    case FrameError::kWrongId:
      return "wrong_id";
    case FrameError::kWrongLength:
      return "wrong_length";
    case FrameError::kBadValue:
      return "bad_value";
    case FrameError::kNonFinite:
      return "non_finite";
  }
  return "unknown";
}

FrameError encode(const WheelCommandFrame& m, CanFrame& out, bool* saturated) noexcept {
  return encodeVec4(m.force_n, kForceScaleN, kWheelCommandId, out, saturated);
}

FrameError decode(const CanFrame& f, WheelCommandFrame& out) noexcept {
  return decodeVec4(f, kWheelCommandId, kForceScaleN, out.force_n);
}

FrameError encode(const DriveFeedbackFrame& m, CanFrame& out) noexcept {
  return encodeVec4(m.wheel_speed_mps, kWheelSpeedScale, kDriveFeedbackId, out, nullptr);
}

FrameError decode(const CanFrame& f, DriveFeedbackFrame& out) noexcept {
  return decodeVec4(f, kDriveFeedbackId, kWheelSpeedScale, out.wheel_speed_mps);
}

FrameError encode(const HeartbeatFrame& m, CanFrame& out) noexcept {
  if (m.mode > kHeartbeatModeMax) return FrameError::kBadValue;
  CanFrame f = frame(kHeartbeatId, 3);
  f.data[0] = m.counter;
  f.data[1] = m.mode;
  f.data[2] = m.enable ? kEnableBit : 0;
  out = f;
  return FrameError::kOk;
}

FrameError decode(const CanFrame& f, HeartbeatFrame& out) noexcept {
  if (auto e = expect(f, kHeartbeatId, 3); e != FrameError::kOk) return e;
  if (f.data[1] > kHeartbeatModeMax || (f.data[2] & ~kEnableBit) != 0) return FrameError::kBadValue;
  out = {f.data[0], f.data[1], (f.data[2] & kEnableBit) != 0};
  return FrameError::kOk;
}

FrameError encode(const DriveStatusFrame& m, CanFrame& out) noexcept {
  if (static_cast<std::uint8_t>(m.state) > 2 || m.fault_wheels > 0x0F) return FrameError::kBadValue;
  CanFrame f = frame(kDriveStatusId, 4);
  f.data[0] = m.counter;
  f.data[1] = static_cast<std::uint8_t>(m.state);
  f.data[2] = m.faults;
  f.data[3] = m.fault_wheels;
  out = f;
  return FrameError::kOk;
}

FrameError decode(const CanFrame& f, DriveStatusFrame& out) noexcept {
  if (auto e = expect(f, kDriveStatusId, 4); e != FrameError::kOk) return e;
  // Unknown fault bits are kept: a fault this side has no name for is still a fault.
  if (f.data[1] > 2 || f.data[3] > 0x0F) return FrameError::kBadValue;
  out = {f.data[0], static_cast<DriveState>(f.data[1]), f.data[2], f.data[3]};
  return FrameError::kOk;
}

FrameError encode(const DriveFaultFrame& m, CanFrame& out) noexcept {
  if (m.wheel < 1 || m.wheel > 4) return FrameError::kBadValue;
  CanFrame f = frame(kDriveFaultId, 2);
  f.data[0] = m.wheel;
  f.data[1] = m.faults;
  out = f;
  return FrameError::kOk;
}

FrameError decode(const CanFrame& f, DriveFaultFrame& out) noexcept {
  if (auto e = expect(f, kDriveFaultId, 2); e != FrameError::kOk) return e;
  if (f.data[0] < 1 || f.data[0] > 4) return FrameError::kBadValue;
  out = {f.data[0], f.data[1]};
  return FrameError::kOk;
}

}  // namespace walker::protocol
