#include "walker/hal/sim_hal.hpp"

namespace walker::hal {

SimHal::SimHal(const sim::SimParams& sim, const sim::DeviceSimParams& devices,
               const protocol::MessageAuthenticator* auth)
    : devices_(std::make_unique<sim::DeviceSimulator>(sim, devices, auth)),
      clock_(*devices_),
      imu_(*devices_),
      can_(*devices_),
      udp_(*devices_) {}

IoResult SimHal::ImuStream::read(std::span<std::uint8_t> into) noexcept {
  const std::size_t n = d_.readImu(into);
  return n > 0 ? IoResult::done(n) : IoResult::wouldBlock();
}

IoResult SimHal::ImuStream::write(std::span<const std::uint8_t> bytes) noexcept {
  return IoResult::done(bytes.size());  // the IMU ignores what the host sends it
}

IoResult SimHal::CanStream::read(std::span<std::uint8_t> into) noexcept {
  const std::size_t n = d_.readCan(into);
  return n > 0 ? IoResult::done(n) : IoResult::wouldBlock();
}

IoResult SimHal::CanStream::write(std::span<const std::uint8_t> bytes) noexcept {
  d_.writeCan(bytes);
  return IoResult::done(bytes.size());
}

IoResult SimHal::Udp::receive(std::span<std::uint8_t> into, ReceivedDatagram& meta) noexcept {
  const std::size_t n = d_.takeDatagram(into);
  if (n == 0) return IoResult::wouldBlock();
  meta.from = kSender;
  meta.truncated = false;
  return IoResult::done(n);
}

}  // namespace walker::hal
