#pragma once
// The in-process simulated HAL (SPEC §9): sim::DeviceSimulator's wires exposed as the same
// ByteStream / DatagramChannel / Clock interfaces the real devices implement, so WitMotionImu,
// UdpSpeedSource, SlcanBus and DriveLink run unchanged against the simulated walker —
// deterministically and faster than real time. The clock is virtual: sleepUntil(t) advances
// the simulation to t instead of sleeping. Every read passes through a SimFaultInjector, idle
// until a caller (the soak) starts a fault.
#include <memory>

#include "walker/hal/byte_stream.hpp"
#include "walker/hal/clock.hpp"
#include "walker/hal/datagram_channel.hpp"
#include "walker/hal/sim_fault_injector.hpp"
#include "walker/sim/device_simulator.hpp"

namespace walker::hal {

class SimHal {
 public:
  /// `auth` signs the datagrams; `patient_path` is what a leading patient walks. Both must
  /// outlive the simulated HAL.
  SimHal(const sim::SimParams& sim, const sim::DeviceSimParams& devices,
         const protocol::MessageAuthenticator* auth = nullptr,
         const path::Path* patient_path = nullptr);
  SimHal(const SimHal&) = delete;
  SimHal& operator=(const SimHal&) = delete;

  Clock& clock() noexcept { return clock_; }
  ByteStream& imu() noexcept { return imu_; }
  ByteStream& can() noexcept { return can_; }
  DatagramChannel& udp() noexcept { return udp_; }
  sim::DeviceSimulator& devices() noexcept { return *devices_; }
  /// The faults injected between the devices and the daemon's decoders.
  SimFaultInjector& faults() noexcept { return faults_; }

  /// Where the datagrams appear to come from (127.0.0.1:47801).
  static constexpr Endpoint kSender{0x7F000001, 47801};

 private:
  class VirtualClock final : public Clock {
   public:
    explicit VirtualClock(sim::DeviceSimulator& d) noexcept : d_(d) {}
    std::int64_t nowNs() noexcept override { return d_.nowNs(); }
    void sleepUntil(std::int64_t deadline_ns) noexcept override { d_.advanceTo(deadline_ns); }

   private:
    sim::DeviceSimulator& d_;
  };
  /// A device's byte queues as a stream: reads drain the device through the injector's
  /// `read`, writes go to `write` (or are swallowed, as an IMU ignores what the host sends it).
  class DeviceStream final : public ByteStream {
   public:
    using Read = std::size_t (SimFaultInjector::*)(sim::DeviceSimulator&,
                                                   std::span<std::uint8_t>) noexcept;
    using Write = void (sim::DeviceSimulator::*)(std::span<const std::uint8_t>) noexcept;
    DeviceStream(sim::DeviceSimulator& d, SimFaultInjector& f, Read from, Write to) noexcept
        : d_(d), f_(f), read_(from), write_(to) {}
    IoResult read(std::span<std::uint8_t> into) noexcept override;
    IoResult write(std::span<const std::uint8_t> bytes) noexcept override;
    DeviceState state() const noexcept override { return DeviceState::kOpen; }

   private:
    sim::DeviceSimulator& d_;
    SimFaultInjector& f_;
    Read read_;
    Write write_;
  };
  class Udp final : public DatagramChannel {
   public:
    Udp(sim::DeviceSimulator& d, SimFaultInjector& f) noexcept : d_(d), f_(f) {}
    IoResult receive(std::span<std::uint8_t> into, ReceivedDatagram& meta) noexcept override;

   private:
    sim::DeviceSimulator& d_;
    SimFaultInjector& f_;
  };

  std::unique_ptr<sim::DeviceSimulator> devices_;  // large (its queues); on the heap
  SimFaultInjector faults_;
  VirtualClock clock_;
  DeviceStream imu_;
  DeviceStream can_;
  Udp udp_;
};

}  // namespace walker::hal
