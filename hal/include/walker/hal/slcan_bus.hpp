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
//
// The adapter's answer to the first C is never an error: a strict adapter answers BEL when
// no channel was open, which is the normal case at start-up. Without `expect_replies` that
// answer arrives later, among the replies receive() folds in; it is the first CR or BEL after
// open() (adapters answer in order), recognised as long as no z/Z came before it.
//
// service() asks for the status flags (F) every `status_period_ns`, because an adapter
// reports error-passive and overruns only when asked; and it declares the bus kSilent when
// no frame arrived for `silence_timeout_ns` (from open, or from the last frame): an adapter
// at another bitrate than the bus acknowledges everything and receives nothing, which would
// otherwise read as a healthy, idle bus.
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
  std::int64_t status_period_ns = 100'000'000;  // F requests; 0 = never
  std::int64_t silence_timeout_ns =
      100'000'000;  // kSilent after this long without a frame; 0 = never
};

struct SlcanReplyStats {
  std::uint64_t ok = 0;       // CR replies
  std::uint64_t tx_acks = 0;  // z / Z
  std::uint64_t status_replies = 0;
  std::uint64_t other = 0;          // lines that were neither frames nor replies we use
  std::uint64_t close_refused = 0;  // BEL to the start-up C: no channel was open (not an error)
  std::uint64_t status_requests = 0;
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
  /// service()'s once-per-cycle part on an open channel: the silence watch and the F request.
  void watch(std::int64_t now_ns) noexcept;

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
  bool close_reply_pending_ = false;  // the start-up C's answer has not been seen yet
  BusState flags_state_ = BusState::kActive;
  std::int64_t next_status_ns_ = -1;     // −1: on the first service() after open
  std::int64_t last_frame_ns_ = -1;      // service() time at which a new frame was seen
  std::uint64_t frames_at_service_ = 0;  // rx_frames at the last service()
  bool silent_ = false;
  bool bel_since_status_ = false;  // an error reply counted since the last F reply
  WheelBusStats stats_;
  SlcanReplyStats replies_;
};

}  // namespace walker::hal
