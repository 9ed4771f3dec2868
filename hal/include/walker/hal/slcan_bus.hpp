#pragma once
// The wheel bus through an SLCAN (Lawicel) adapter on a byte stream: a USB–CAN adapter's
// serial port, or walkersim's pseudo-terminal.
//
// open() is the start-up handshake (blocking, bounded by a timeout): C (close a channel a
// previous run left open; a strict adapter answers BEL when none was), Sn (bitrate), O (open).
// With `expect_replies` it requires the adapter to answer S and O with CR — no reply within
// the timeout is an error naming the device; without it (adapters or peers that never reply)
// the commands are only sent. After that, send() and receive() never block: frames go out
// through a fixed transmit buffer that absorbs partial writes (full → kWouldBlock, counted),
// and replies are folded into the counters: BEL = an error reply (a refused frame or
// command), z/Z = frame transmitted, Fxx = status flags (error-warning / error-passive).
#include <array>
#include <string>

#include "walker/hal/byte_stream.hpp"
#include "walker/hal/clock.hpp"
#include "walker/hal/wheel_bus.hpp"
#include "walker/protocol/slcan.hpp"

namespace walker::hal {

struct SlcanSettings {
  std::uint32_t bitrate = 500000;  // one of protocol::kSlcanBitrates
  bool expect_replies = true;
  std::int64_t open_timeout_ns = 500'000'000;
};

struct SlcanReplyStats {
  std::uint64_t ok = 0;       // CR replies
  std::uint64_t tx_acks = 0;  // z / Z
  std::uint64_t status_replies = 0;
  std::uint64_t other = 0;  // lines that were neither frames nor replies we use
  std::uint8_t last_status_flags = 0;
};

class SlcanBus final : public WheelBus {
 public:
  static constexpr std::size_t kTxBuffer = 1024;
  static constexpr std::size_t kRxChunk = 512;
  static constexpr int kMaxReadsPerCall = 8;

  SlcanBus(ByteStream& stream, SlcanSettings settings);
  SlcanBus(const SlcanBus&) = delete;
  SlcanBus& operator=(const SlcanBus&) = delete;

  /// The handshake; "" on success, else what went wrong. `clock` paces the waiting.
  std::string open(Clock& clock);
  /// Sends C (close the channel), best effort.
  void close() noexcept;
  /// Asks the adapter for its status flags (F); the reply updates busState().
  IoStatus requestStatus() noexcept;

  IoStatus send(const protocol::CanFrame& frame) noexcept override;
  IoStatus receive(protocol::CanFrame& frame) noexcept override;
  BusState busState() const noexcept override;
  const WheelBusStats& stats() const noexcept override { return stats_; }
  void service(std::int64_t now_ns) noexcept override;

  const SlcanReplyStats& replies() const noexcept { return replies_; }
  const protocol::SlcanCounters& parser() const noexcept { return parser_.counters(); }

 private:
  IoStatus queue(std::span<const char> line) noexcept;
  void flush() noexcept;
  /// Reads and parses until a message is ready; false when no complete message is available.
  bool nextMessage() noexcept;
  void onReply(const protocol::SlcanMessage& m) noexcept;

  ByteStream& stream_;
  SlcanSettings settings_;
  protocol::SlcanParser parser_;
  std::array<std::uint8_t, kTxBuffer> tx_{};
  std::size_t tx_len_ = 0;
  std::array<std::uint8_t, kRxChunk> rx_{};
  std::size_t rx_begin_ = 0;
  std::size_t rx_end_ = 0;
  int reads_left_ = 0;
  bool opened_ = false;
  BusState flags_state_ = BusState::kActive;
  WheelBusStats stats_;
  SlcanReplyStats replies_;
};

}  // namespace walker::hal
