#pragma once
// The walker's devices as [hal] of the configuration names them (SPEC §9, docs/protocols.md):
// the chest IMU on a serial port (WitMotion), the IR speed and camera pose datagrams on UDP
// sockets read by their own receiver thread, the wheel drives on SocketCAN or an SLCAN adapter —
// opened, each behind the adapter the control loop reads (WitMotionImu, UdpReceiver, DriveLink).
// walkerd and `walkerctl hal-check` open them here; walkersim, or any device that speaks the
// protocols, is on the other side. The simulated walker's in-process wires are app::SimSession's
// instead.
#include <memory>
#include <stdexcept>
#include <string>

#include "walker/app/control_loop.hpp"
#include "walker/app/walker_config.hpp"
#include "walker/hal/clock.hpp"
#include "walker/hal/hmac_sha256.hpp"
#include "walker/hal/serial_port.hpp"
#include "walker/hal/udp_receiver.hpp"
#include "walker/hal/wheel_bus.hpp"

namespace walker::app {

/// A device that could not be opened; the message names the key and the device.
class DeviceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Devices {
 public:
  /// Opens every device of `cfg.hal` and starts the UDP receiver thread; throws DeviceError
  /// (ConfigError for a bad key file). Warnings of the receiver: speed().warnings().
  explicit Devices(const WalkerConfig& cfg);
  ~Devices();
  Devices(const Devices&) = delete;
  Devices& operator=(const Devices&) = delete;

  LoopDevices loopDevices() noexcept { return {clock_, *imu_, *speed_, *drives_}; }
  hal::MonotonicClock& clock() noexcept { return clock_; }
  const hal::WitMotionImu& imu() const noexcept { return *imu_; }
  const hal::UdpReceiver& speed() const noexcept { return *speed_; }
  const hal::DriveLink& drives() const noexcept { return *drives_; }

 private:
  hal::MonotonicClock clock_;
  std::unique_ptr<hal::HmacSha256> auth_;
  std::unique_ptr<hal::SerialPort> imu_port_;
  std::unique_ptr<hal::SerialPort> can_port_;
  std::unique_ptr<hal::WheelBus> bus_;
  std::unique_ptr<hal::WitMotionImu> imu_;
  std::unique_ptr<hal::UdpReceiver> speed_;  // its thread runs from construction on
  std::unique_ptr<hal::DriveLink> drives_;
};

/// The resources `cfg.hal` names, to lock against a second walkerd before anything is
/// opened (hal::InstanceLock): the IMU's serial device, "udp:ADDRESS:PORT", the CAN device or
/// interface.
std::vector<std::string> deviceResources(const WalkerConfig& cfg);

}  // namespace walker::app
