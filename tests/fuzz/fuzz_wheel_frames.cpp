// The wheel-bus codec of config/walker.dbc (include/walker/protocol/wheel_frames.hpp) on
// arbitrary CAN frames: the input is the frame (identifier, format and kind, dlc, data bytes),
// decoded as each of the five messages.
// Checked: a frame is accepted by at most one message, only with its identifier and DBC length;
// accepted values are finite and inside the signal's range; re-encoding an accepted message
// gives the very frame back (every bit of every accepted frame is a defined signal or a zero
// reserved bit) — but for an int16 of −32768, which the decoders accept (the DBC's range) and the
// encoders never send (they saturate symmetrically at ±32767); a refusal is a named error.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

#include "fuzz_check.hpp"
#include "walker/protocol/wheel_frames.hpp"

namespace {

using namespace walker::protocol;

bool named(FrameError e) {
  const char* name = toString(e);
  return name != nullptr && name[0] != '\0' && std::strcmp(name, "unknown") != 0;
}

/// The frame walkerd's encoder makes of a decoded four-int16 message: −32768 becomes −32767.
CanFrame symmetric(CanFrame f) {
  for (std::size_t i = 0; i < 8; i += 2)
    if (f.data[i] == 0x00 && f.data[i + 1] == 0x80) f.data[i] = 0x01;
  return f;
}

/// Decodes `f` as message M; on success checks the re-encoding and `inRange`. Returns whether it
/// was accepted.
template <typename M, typename InRange>
bool check(const CanFrame& f, std::uint32_t id, std::uint8_t dlc, InRange inRange) {
  M m;
  const FrameError e = decode(f, m);
  FUZZ_CHECK(named(e));
  FUZZ_CHECK(e != FrameError::kNonFinite);  // encode-only
  if (e != FrameError::kOk) return false;
  FUZZ_CHECK(f.id == id && f.dlc == dlc && !f.extended && !f.remote);
  FUZZ_CHECK(inRange(m));
  CanFrame again;
  FUZZ_CHECK(encode(m, again) == FrameError::kOk);
  if constexpr (std::is_same_v<M, WheelCommandFrame> || std::is_same_v<M, DriveFeedbackFrame>) {
    FUZZ_CHECK(again == symmetric(f));
  } else {
    FUZZ_CHECK(again == f);
  }
  return true;
}

bool vec4Within(const walker::Vec4& v, double scale) {
  return v.allFinite() && (v.array().abs() <= 32768.0 * scale).all();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 5) return 0;
  CanFrame f;
  std::uint32_t id = 0;
  std::memcpy(&id, data, 4);
  f.extended = (data[4] & 0x80) != 0;
  f.remote = (data[4] & 0x40) != 0;
  f.dlc = static_cast<std::uint8_t>(data[4] & 0x0F);  // up to 15: an invalid dlc must be refused
  // Mostly the wheel bus's own identifiers, so that the decoders' value checks are reached.
  f.id = (data[4] & 0x20) != 0 ? id : id & kCanStandardIdMax;
  const std::size_t n = std::min<std::size_t>(size - 5, kCanMaxDlc);
  std::memcpy(f.data.data(), data + 5, n);

  int accepted = 0;
  accepted += check<WheelCommandFrame>(f, kWheelCommandId, 8, [](const WheelCommandFrame& m) {
    return vec4Within(m.force_n, kForceScaleN);
  });
  accepted += check<DriveFeedbackFrame>(f, kDriveFeedbackId, 8, [](const DriveFeedbackFrame& m) {
    return vec4Within(m.wheel_speed_mps, kWheelSpeedScale);
  });
  accepted += check<HeartbeatFrame>(f, kHeartbeatId, 3,
                                    [](const HeartbeatFrame& m) { return m.mode <= 4; });
  accepted += check<DriveStatusFrame>(f, kDriveStatusId, 4, [](const DriveStatusFrame& m) {
    return static_cast<std::uint8_t>(m.state) <= 2 && m.fault_wheels <= 0x0F;
  });
  accepted += check<DriveFaultFrame>(
      f, kDriveFaultId, 2, [](const DriveFaultFrame& m) { return m.wheel >= 1 && m.wheel <= 4; });
  FUZZ_CHECK(accepted <= 1);
  return 0;
}
