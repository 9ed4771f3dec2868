#pragma once
// The CAN bus to the wheel drives, frame by frame (SPEC §9): SocketCAN in production
// (hal/socketcan_bus.hpp), SLCAN over a serial port for USB adapters and walkersim
// (hal/slcan_bus.hpp). DriveLink (hal/drive_link.hpp) speaks the walker's messages over it.
#include <cstdint>

#include "walker/hal/io_result.hpp"
#include "walker/protocol/can_frame.hpp"

namespace walker::hal {

/// The controller's fault-confinement state (ISO 11898-1) as far as the transport reports it.
enum class BusState : std::uint8_t {
  kActive = 0,  // normal
  kWarning,     // an error counter passed 96
  kPassive,     // an error counter passed 127: the node may no longer signal errors actively
  kBusOff,      // transmit error counter passed 255: the controller left the bus
  kDown,        // the interface / adapter is not usable (down, closed, unplugged)
  kSilent,      // open, but no frame arrived for the silence timeout: a bus at another bitrate,
                // drives that do not answer (it looks like an idle healthy bus otherwise)
};
const char* toString(BusState s) noexcept;

struct WheelBusStats {
  std::uint64_t tx_frames = 0;
  std::uint64_t tx_dropped = 0;  // send() found no room (kWouldBlock) or failed
  std::uint64_t rx_frames = 0;
  std::uint64_t error_frames = 0;  // SocketCAN error frames / SLCAN BEL replies and error flags
  std::uint64_t bus_off_events = 0;
  std::uint64_t rx_overflows = 0;   // the controller or adapter lost received frames
  std::uint64_t malformed = 0;      // bytes from the adapter that were not valid SLCAN
  std::uint64_t silent_events = 0;  // onsets of kSilent
};

class WheelBus {
 public:
  virtual ~WheelBus() = default;
  /// Queues one frame for transmission; kWouldBlock when the transmit queue is full (the frame
  /// is not sent). Never blocks.
  virtual IoStatus send(const protocol::CanFrame& frame) noexcept = 0;
  /// One received data or remote frame (kOk), or kWouldBlock when none waits. Error
  /// indications met on the way are folded into busState() and the counters.
  virtual IoStatus receive(protocol::CanFrame& frame) noexcept = 0;
  virtual BusState busState() const noexcept = 0;
  virtual const WheelBusStats& stats() const noexcept = 0;
  /// Once per cycle: reopen a failed transport when due, flush pending output.
  virtual void service(std::int64_t /*now_ns*/) noexcept {}
};

}  // namespace walker::hal
