#include "walker/hal/sim_hal.hpp"

namespace walker::hal {

SimHal::SimHal(const sim::SimParams& sim, const sim::DeviceSimParams& devices,
               const protocol::MessageAuthenticator* auth, const path::Path* patient_path)
    : devices_(std::make_unique<sim::DeviceSimulator>(sim, devices, auth, patient_path)),
      faults_(auth),
      clock_(*devices_),
      imu_(*devices_, faults_, &SimFaultInjector::readImu, nullptr),
      can_(*devices_, faults_, &SimFaultInjector::readCan, &sim::DeviceSimulator::writeCan),
      udp_(*devices_, faults_) {}

IoResult SimHal::DeviceStream::read(std::span<std::uint8_t> into) noexcept {
  const std::size_t n = (f_.*read_)(d_, into);
  return n > 0 ? IoResult::done(n) : IoResult::wouldBlock();
}

IoResult SimHal::DeviceStream::write(std::span<const std::uint8_t> bytes) noexcept {
  if (write_ != nullptr) (d_.*write_)(bytes);
  return IoResult::done(bytes.size());
}

IoResult SimHal::Udp::receive(std::span<std::uint8_t> into, ReceivedDatagram& meta) noexcept {
  const std::size_t n = f_.takeDatagram(d_, into);
  if (n == 0) return IoResult::wouldBlock();
  meta.from = kSender;
  meta.truncated = false;
  return IoResult::done(n);
}

}  // namespace walker::hal
