#include "walker/hal/witmotion_imu.hpp"

namespace walker::hal {

WitMotionImu::WitMotionImu(ByteStream& stream, Clock& clock,
                           const protocol::WitMotionConfig& config)
    : stream_(stream), clock_(clock), decoder_(config), last_state_(stream.state()) {}

std::size_t WitMotionImu::read(std::span<msg::ImuSample> out) noexcept {
  stream_.service(clock_.nowNs());
  if (stream_.state() == DeviceState::kOpen && last_state_ != DeviceState::kOpen) {
    // A fresh connection: nothing before it belongs to what comes now.
    decoder_.restart();
    begin_ = end_ = 0;
  }
  last_state_ = stream_.state();

  std::size_t n = 0;
  int reads = 0;
  while (n < out.size()) {
    if (begin_ == end_) {
      if (reads == kMaxReadsPerCall) {
        ++link_.budget_exhausted;
        break;
      }
      const IoResult r = stream_.read(buffer_);
      ++reads;
      if (r.status == IoStatus::kWouldBlock) break;
      if (!r.ok()) {
        if (last_state_ == DeviceState::kOpen) ++link_.disconnects;
        last_state_ = stream_.state();
        break;
      }
      ++link_.reads;
      begin_ = 0;
      end_ = r.bytes;
      received_ns_ = clock_.nowNs();
    }
    const auto res = decoder_.feed(
        std::span<const std::uint8_t>(buffer_).subspan(begin_, end_ - begin_), received_ns_);
    begin_ += res.consumed;
    if (res.sample_ready) out[n++] = decoder_.sample();
  }
  return n;
}

}  // namespace walker::hal
