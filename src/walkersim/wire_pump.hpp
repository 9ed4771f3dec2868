#pragma once
// Moves bytes from a simulated device's queue to a non-blocking stream without losing any:
// what the stream does not take now (a full pty buffer) stays pending for the next call.
#include <array>
#include <cstdint>
#include <functional>

#include "walker/hal/byte_stream.hpp"

namespace walker::walkersim {

class WirePump {
 public:
  using Source = std::function<std::size_t(std::span<std::uint8_t>)>;
  explicit WirePump(Source source) : source_(std::move(source)) {}

  /// Writes pending bytes, refilling from the source until the stream stops taking them.
  /// Returns false on a stream error.
  bool pump(hal::ByteStream& out) {
    for (int i = 0; i < 64; ++i) {
      if (begin_ == end_) {
        begin_ = 0;
        end_ = source_(buffer_);
        if (end_ == 0) return true;
      }
      const hal::IoResult r =
          out.write(std::span<const std::uint8_t>(buffer_).subspan(begin_, end_ - begin_));
      if (r.status == hal::IoStatus::kWouldBlock) return true;
      if (!r.ok()) return false;
      begin_ += r.bytes;
      written_ += r.bytes;
    }
    return true;
  }
  std::uint64_t written() const noexcept { return written_; }

 private:
  Source source_;
  std::array<std::uint8_t, 4096> buffer_{};
  std::size_t begin_ = 0;
  std::size_t end_ = 0;
  std::uint64_t written_ = 0;
};

}  // namespace walker::walkersim
