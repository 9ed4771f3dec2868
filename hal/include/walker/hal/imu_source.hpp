#pragma once
// Where the loop's IMU samples come from (SPEC §2 step 1): drained once per cycle, without
// blocking, into a caller-provided span.
#include <cstddef>
#include <span>

#include "walker/hal/io_result.hpp"
#include "walker/msg/messages.hpp"

namespace walker::hal {

class ImuSource {
 public:
  virtual ~ImuSource() = default;
  /// Delivers the samples that arrived since the last call, oldest first, at most out.size();
  /// the rest wait for the next call. Never blocks, never allocates. Returns the count.
  virtual std::size_t read(std::span<msg::ImuSample> out) noexcept = 0;
  virtual DeviceState state() const noexcept = 0;
};

}  // namespace walker::hal
