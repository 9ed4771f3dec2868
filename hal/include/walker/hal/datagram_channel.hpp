#pragma once
// A non-blocking source of datagrams with their sender: a UDP socket (hal/udp_socket.hpp) or
// the simulated sensors (hal/sim_hal.hpp).
#include <cstdint>
#include <span>

#include "walker/hal/io_result.hpp"

namespace walker::hal {

/// An IPv4 endpoint, both fields in host byte order.
struct Endpoint {
  std::uint32_t address = 0;
  std::uint16_t port = 0;
  friend bool operator==(const Endpoint&, const Endpoint&) = default;
};

struct ReceivedDatagram {
  Endpoint from;
  bool truncated = false;  // the datagram was larger than the buffer (the rest is lost)
};

class DatagramChannel {
 public:
  virtual ~DatagramChannel() = default;
  /// Receives one datagram into `into` (kOk, bytes = its size), or kWouldBlock when none waits.
  virtual IoResult receive(std::span<std::uint8_t> into, ReceivedDatagram& meta) noexcept = 0;
};

}  // namespace walker::hal
