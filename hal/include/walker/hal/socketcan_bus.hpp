#pragma once
// A raw SocketCAN socket bound to one interface (can0, vcan0), non-blocking, with every error
// class subscribed (CAN_RAW_ERR_FILTER), so error-warning, error-passive, bus-off, restarts,
// controller overflows and protocol errors reach busState() and the counters.
// Non-copyable: it owns the socket.
#include <string>

#include "walker/hal/wheel_bus.hpp"

namespace walker::hal {

class SocketCanBus final : public WheelBus {
 public:
  SocketCanBus() = default;
  ~SocketCanBus() override;
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;

  /// Opens and binds. Returns "" or a message naming the interface ("can0: no such CAN
  /// interface", or that the kernel has no SocketCAN at all).
  std::string open(const std::string& interface);
  void close() noexcept;

  IoStatus send(const protocol::CanFrame& frame) noexcept override;
  IoStatus receive(protocol::CanFrame& frame) noexcept override;
  BusState busState() const noexcept override { return state_; }
  const WheelBusStats& stats() const noexcept override { return stats_; }
  int fd() const noexcept { return fd_; }

 private:
  void onErrorFrame(std::uint32_t can_id, const std::uint8_t* data) noexcept;

  int fd_ = -1;
  BusState state_ = BusState::kDown;
  WheelBusStats stats_;
};

}  // namespace walker::hal
