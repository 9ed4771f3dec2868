#pragma once
// The device side of a pseudo-terminal, for walkersim: the client (walkerd, python-can, a
// terminal program) opens slavePath() as if it were a USB serial adapter. The slave is put
// in raw mode at once and kept open here, so nothing the simulator writes is translated
// (CR→NL would break SLCAN) or echoed, and the master never sees a hang-up between clients.
// Baud rate settings on a pty do not pace anything: walkersim paces its output itself.
// Non-copyable: it owns both descriptors.
#include <string>

#include "walker/hal/byte_stream.hpp"

namespace walker::hal {

class PseudoTerminal final : public ByteStream {
 public:
  PseudoTerminal() = default;
  ~PseudoTerminal() override;
  PseudoTerminal(const PseudoTerminal&) = delete;
  PseudoTerminal& operator=(const PseudoTerminal&) = delete;

  /// Creates the pair. Returns "" or the error.
  std::string open();
  /// /dev/pts/N
  const std::string& slavePath() const noexcept { return slave_path_; }
  /// Makes `path` a symbolic link to the slave (replacing an old link, never a file).
  /// Returns "" or the error naming the path. The link is removed by the destructor.
  std::string link(const std::string& path);

  IoResult read(std::span<std::uint8_t> into) noexcept override;
  IoResult write(std::span<const std::uint8_t> bytes) noexcept override;
  DeviceState state() const noexcept override {
    return master_ >= 0 ? DeviceState::kOpen : DeviceState::kClosed;
  }
  int fd() const noexcept { return master_; }

 private:
  int master_ = -1;
  int slave_ = -1;
  std::string slave_path_;
  std::string link_path_;
};

}  // namespace walker::hal
