#include "walker/hal/sim_hal.hpp"

namespace walker::hal {

SimHal::SimHal(const sim::SimParams& sim, const sim::DeviceSimParams& devices,
               const protocol::MessageAuthenticator* auth, const path::Path* patient_path)
    : devices_(std::make_unique<sim::DeviceSimulator>(sim, devices, auth, patient_path)),
      clock_(*devices_),
      imu_(*devices_, &sim::DeviceSimulator::readImu, nullptr),
      can_(*devices_, &sim::DeviceSimulator::readCan, &sim::DeviceSimulator::writeCan),
      udp_(*devices_) {}

IoResult SimHal::DeviceStream::read(std::span<std::uint8_t> into) noexcept {
  const std::size_t n = (d_.*read_)(into);
  return n > 0 ? IoResult::done(n) : IoResult::wouldBlock();
}

IoResult SimHal::DeviceStream::write(std::span<const std::uint8_t> bytes) noexcept {
  if (write_ != nullptr) (d_.*write_)(bytes);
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
