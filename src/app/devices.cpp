#include "walker/app/devices.hpp"

#include "walker/hal/drive_link.hpp"
#include "walker/hal/slcan_bus.hpp"
#include "walker/hal/socketcan_bus.hpp"
#include "walker/hal/udp_speed_source.hpp"
#include "walker/hal/witmotion_imu.hpp"

namespace walker::app {

namespace {
void require(const std::string& error, const std::string& what) {
  if (!error.empty()) throw DeviceError(what + ": " + error);
}
}  // namespace

Devices::Devices(const WalkerConfig& cfg) {
  auth_ = loadAuthenticator(cfg.hal.udp.hmac_key_file);
  imu_port_ = std::make_unique<hal::SerialPort>(imuSerialSettings(cfg.hal.imu));
  require(imu_port_->open(clock_.nowNs()), "hal.imu.device");
  socket_ = std::make_unique<hal::UdpSocket>();
  require(socket_->bind(udpEndpoint(cfg.hal.udp.bind, "hal.udp.bind")), "hal.udp.bind");
  if (cfg.hal.can.transport == "slcan") {
    can_port_ = std::make_unique<hal::SerialPort>(canSerialSettings(cfg.hal.can));
    require(can_port_->open(clock_.nowNs()), "hal.can.device");
    hal::SlcanSettings st;
    st.bitrate = static_cast<std::uint32_t>(cfg.hal.can.bitrate);
    st.expect_replies = cfg.hal.can.slcan_replies;
    auto slcan = std::make_unique<hal::SlcanBus>(*can_port_, st);
    require(slcan->open(clock_), "hal.can.device " + cfg.hal.can.device);
    bus_ = std::move(slcan);
  } else {
    auto sc = std::make_unique<hal::SocketCanBus>();
    require(sc->open(cfg.hal.can.interface), "hal.can.interface");
    bus_ = std::move(sc);
  }
  imu_ = std::make_unique<hal::WitMotionImu>(*imu_port_, clock_, witMotionConfig(cfg.hal.imu));
  speed_ =
      std::make_unique<hal::UdpSpeedSource>(*socket_, clock_, udpOptions(cfg.hal.udp, auth_.get()));
  drives_ = std::make_unique<hal::DriveLink>(*bus_, clock_);
}

Devices::~Devices() = default;

std::vector<std::string> deviceResources(const WalkerConfig& cfg) {
  return {cfg.hal.imu.device, "udp:" + cfg.hal.udp.bind,
          cfg.hal.can.transport == "slcan" ? cfg.hal.can.device : cfg.hal.can.interface};
}

}  // namespace walker::app
