#pragma once
// How the IMU sits on the patient: the rotation that takes a vector from the sensor's axes into
// the body frame the fall model consumes (x forward, y left, z up; msg::ImuSample). It is an axis
// map (which sensor axis, with which sign, is each body axis) followed by a small mounting
// rotation (roll, pitch, yaw of the sensor in the body frame, for a sensor that is not square).
// Acceleration and angular rate are rotated alike.
#include <array>
#include <string>

#include "walker/model/types.hpp"

namespace walker::predict {

/// body_i = sign_i · sensor_{axis_i}; axis 0/1/2 = x/y/z.
struct AxisMap {
  std::array<int, 3> axis{0, 1, 2};
  std::array<int, 3> sign{1, 1, 1};

  /// Parses three entries such as "x", "-z", "+y" (body x, y, z in turn). Empty on success;
  /// else a message naming the bad entry. The map must be a proper rotation (det = +1): a
  /// mirrored map would turn every rate the wrong way.
  std::string parse(const std::array<std::string, 3>& entries);
  Mat3 matrix() const noexcept;
};

/// body_from_sensor = R(rpy) · AxisMap, R = Rz(yaw) · Ry(pitch) · Rx(roll).
Mat3 bodyFromSensor(const AxisMap& map, const Vec3& rpy) noexcept;

/// The SisFall belt sensor (y down, z forward, x right) in walkerd's body frame:
/// body = (z, −x, −y). The same map as tools/fall/sisfall.py.
AxisMap sisfallAxisMap() noexcept;

}  // namespace walker::predict
