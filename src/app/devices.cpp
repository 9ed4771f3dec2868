#include "walker/app/devices.hpp"

#include <cmath>

#include "walker/hal/drive_link.hpp"
#include "walker/hal/slcan_bus.hpp"
#include "walker/hal/socketcan_bus.hpp"
#include "walker/hal/udp_receiver.hpp"
#include "walker/hal/witmotion_imu.hpp"

namespace walker::app {

namespace {

void require(const std::string& error, const std::string& what) {
  if (!error.empty()) throw DeviceError(what + ": " + error);
}

std::unique_ptr<hal::SerialPort> openSerial(const hal::SerialSettings& settings, hal::Clock& clock,
                                            const std::string& key) {
  auto port = std::make_unique<hal::SerialPort>(settings);
  require(port->open(clock.nowNs()), key);
  return port;
}

/// The receiver thread with its sockets, running (hal/udp_receiver.hpp).
std::unique_ptr<hal::UdpReceiver> startUdp(const UdpConfig& udp, hal::Clock& clock,
                                           const protocol::MessageAuthenticator* auth) {
  auto r = std::make_unique<hal::UdpReceiver>(clock, udpReceiverOptions(udp, auth));
  require(r->open(), "hal.udp.bind");
  if (auto e = r->start(); !e.empty()) throw DeviceError("hal.udp: " + e);
  return r;
}

/// SLCAN over `port` (when the transport is slcan), else SocketCAN.
std::unique_ptr<hal::WheelBus> openBus(const CanConfig& can, double drive_timeout_s,
                                       hal::SerialPort* port, hal::Clock& clock) {
  if (port != nullptr) {
    hal::SlcanSettings st;
    st.bitrate = static_cast<std::uint32_t>(can.bitrate);
    st.expect_replies = can.slcan_replies;
    // A bus that has delivered nothing for as long as the supervisor allows the drives' feedback
    // to be old is named silent (bitrate mismatch, drives not answering), not "active".
    st.silence_timeout_ns = std::llround(drive_timeout_s * 1e9);
    auto slcan = std::make_unique<hal::SlcanBus>(*port, st);
    require(slcan->open(clock), "hal.can.device " + can.device);
    return slcan;
  }
  auto sc = std::make_unique<hal::SocketCanBus>();
  require(sc->open(can.interface), "hal.can.interface");
  return sc;
}

}  // namespace

Devices::Devices(const WalkerConfig& cfg)
    : auth_(udpAuthenticator(cfg.hal.udp)),
      imu_port_(openSerial(imuSerialSettings(cfg.hal.imu), clock_, "hal.imu.device")),
      can_port_(cfg.hal.can.transport == "slcan"
                    ? openSerial(canSerialSettings(cfg.hal.can), clock_, "hal.can.device")
                    : nullptr),
      bus_(openBus(cfg.hal.can, cfg.supervisor.drive_timeout_s, can_port_.get(), clock_)),
      imu_(std::make_unique<hal::WitMotionImu>(*imu_port_, clock_, witMotionConfig(cfg.hal.imu))),
      speed_(startUdp(cfg.hal.udp, clock_, auth_.get())),
      drives_(std::make_unique<hal::DriveLink>(*bus_, clock_)) {}

Devices::~Devices() = default;

std::vector<std::string> deviceResources(const WalkerConfig& cfg) {
  return {cfg.hal.imu.device, "udp:" + cfg.hal.udp.bind,
          cfg.hal.can.transport == "slcan" ? cfg.hal.can.device : cfg.hal.can.interface};
}

}  // namespace walker::app
