#pragma once
// A non-blocking byte pipe to a device: a serial port (hal/serial_port.hpp), a pseudo-terminal,
// or the in-process simulated devices (hal/sim_hal.hpp). The protocol adapters (WitMotion IMU,
// SLCAN bus) are written against this, so the simulated walker goes through exactly the code
// the real devices do.
#include <cstdint>
#include <span>

#include "walker/hal/io_result.hpp"

namespace walker::hal {

class ByteStream {
 public:
  virtual ~ByteStream() = default;
  /// Reads what is available now, at most into.size() bytes; never blocks.
  virtual IoResult read(std::span<std::uint8_t> into) noexcept = 0;
  /// Writes what fits now (possibly fewer bytes than given); never blocks.
  virtual IoResult write(std::span<const std::uint8_t> bytes) noexcept = 0;
  virtual DeviceState state() const noexcept = 0;
  /// Called once per cycle: a device in kBackoff tries to reopen when its attempt is due.
  /// Does nothing for a stream that cannot fail.
  virtual void service(std::int64_t /*now_ns*/) noexcept {}
};

}  // namespace walker::hal
