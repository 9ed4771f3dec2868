#pragma once
// The in-process simulated HAL (SPEC §9): sim::DeviceSimulator's wires exposed as the same
// ByteStream / DatagramChannel / Clock interfaces the real devices implement, so WitMotionImu,
// UdpSpeedSource, SlcanBus and DriveLink run unchanged against the simulated walker —
// deterministically and faster than real time. The clock is virtual: sleepUntil(t) advances
// the simulation to t instead of sleeping.
#include <memory>

#include "walker/hal/byte_stream.hpp"
#include "walker/hal/clock.hpp"
#include "walker/hal/datagram_channel.hpp"
#include "walker/sim/device_simulator.hpp"

namespace walker::hal {

class SimHal {
 public:
  SimHal(const sim::SimParams& sim, const sim::DeviceSimParams& devices,
         const protocol::MessageAuthenticator* auth = nullptr);
  SimHal(const SimHal&) = delete;
  SimHal& operator=(const SimHal&) = delete;

  Clock& clock() noexcept { return clock_; }
  ByteStream& imu() noexcept { return imu_; }
  ByteStream& can() noexcept { return can_; }
  DatagramChannel& udp() noexcept { return udp_; }
  sim::DeviceSimulator& devices() noexcept { return *devices_; }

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
  class ImuStream final : public ByteStream {
   public:
    explicit ImuStream(sim::DeviceSimulator& d) noexcept : d_(d) {}
    IoResult read(std::span<std::uint8_t> into) noexcept override;
    IoResult write(std::span<const std::uint8_t> bytes) noexcept override;
    DeviceState state() const noexcept override { return DeviceState::kOpen; }

   private:
    sim::DeviceSimulator& d_;
  };
  class CanStream final : public ByteStream {
   public:
    explicit CanStream(sim::DeviceSimulator& d) noexcept : d_(d) {}
    IoResult read(std::span<std::uint8_t> into) noexcept override;
    IoResult write(std::span<const std::uint8_t> bytes) noexcept override;
    DeviceState state() const noexcept override { return DeviceState::kOpen; }

   private:
    sim::DeviceSimulator& d_;
  };
  class Udp final : public DatagramChannel {
   public:
    explicit Udp(sim::DeviceSimulator& d) noexcept : d_(d) {}
    IoResult receive(std::span<std::uint8_t> into, ReceivedDatagram& meta) noexcept override;

   private:
    sim::DeviceSimulator& d_;
  };

  std::unique_ptr<sim::DeviceSimulator> devices_;  // large (its queues); on the heap
  VirtualClock clock_;
  ImuStream imu_;
  CanStream can_;
  Udp udp_;
};

}  // namespace walker::hal
