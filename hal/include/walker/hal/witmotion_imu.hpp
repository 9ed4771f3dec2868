#pragma once
// The chest IMU over a byte stream speaking the WitMotion protocol (SPEC §9): a serial port on
// the walker, a pseudo-terminal to walkersim, or the in-process simulated IMU. Each read()
// drains the stream in bounded chunks (at most kMaxReadsPerCall reads of kChunk bytes — more
// than a 921600-baud line delivers in 50 ms), decodes, and stamps every sample with the
// monotonic time its bytes were read. A stream that fails is serviced (reopened with back-off)
// and the decoder restarted, so half a packet from before a disconnect never joins one after.
#include <array>
#include <cstdint>

#include "walker/hal/byte_stream.hpp"
#include "walker/hal/clock.hpp"
#include "walker/hal/imu_source.hpp"
#include "walker/protocol/witmotion.hpp"

namespace walker::hal {

struct ImuLinkStats {
  std::uint64_t reads = 0;             // read() calls that returned bytes
  std::uint64_t disconnects = 0;       // the stream reported EOF or an error
  std::uint64_t budget_exhausted = 0;  // a call stopped at kMaxReadsPerCall with data left
};

class WitMotionImu final : public ImuSource {
 public:
  static constexpr std::size_t kChunk = 512;
  static constexpr int kMaxReadsPerCall = 8;

  WitMotionImu(ByteStream& stream, Clock& clock, const protocol::WitMotionConfig& config = {});
  WitMotionImu(const WitMotionImu&) = delete;
  WitMotionImu& operator=(const WitMotionImu&) = delete;

  std::size_t read(std::span<msg::ImuSample> out) noexcept override;
  DeviceState state() const noexcept override { return stream_.state(); }

  const protocol::WitMotionCounters& decoder() const noexcept { return decoder_.counters(); }
  const ImuLinkStats& link() const noexcept { return link_; }
  /// The device time of the newest sample (protocol::WitMotionDecoder::deviceTimeMs()).
  std::int64_t deviceTimeMs() const noexcept { return decoder_.deviceTimeMs(); }

 private:
  ByteStream& stream_;
  Clock& clock_;
  protocol::WitMotionDecoder decoder_;
  std::array<std::uint8_t, kChunk> buffer_{};
  std::size_t begin_ = 0;  // undecoded bytes are buffer_[begin_, end_)
  std::size_t end_ = 0;
  std::int64_t received_ns_ = 0;
  DeviceState last_state_ = DeviceState::kClosed;
  ImuLinkStats link_;
};

}  // namespace walker::hal
