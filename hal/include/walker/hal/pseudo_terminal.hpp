#pragma once
// The device side of a pseudo-terminal, for walkersim: the client (walkerd, python-can, a
// terminal program) opens slavePath() as if it were a USB serial adapter. The slave is put
// in raw mode at once and kept open here, so nothing the simulator writes is translated
// (CR→NL would break SLCAN) or echoed, and the master never sees a hang-up between clients.
// Baud rate settings on a pty do not pace anything: walkersim paces its output itself.
//
// Like a USB adapter, the slave can be given to a group (setAccess(): root:dialout 0660 is what
// walkerd.service's SupplementaryGroups=dialout expects; devpts makes it its creator's, group tty,
// 0620). And like one, a client's exclusive flag (TIOCEXCL) ends with the client: on a real
// adapter the terminal is freed at its last close, but a pty's terminal lives as long as the
// master, so the flag of a client that died holding it would refuse every later open by anyone
// but root (EBUSY: a walkerd restarted under its unit could never reconnect).
// clearAbandonedExclusive() finds such a flag and clears it.
// Non-copyable: it owns the descriptors.
#include <sys/types.h>

#include <cstdint>
#include <string>

#include "walker/hal/byte_stream.hpp"

namespace walker::hal {

class PseudoTerminal final : public ByteStream {
 public:
  PseudoTerminal() = default;
  ~PseudoTerminal() override;
  PseudoTerminal(const PseudoTerminal&) = delete;
  PseudoTerminal& operator=(const PseudoTerminal&) = delete;

  /// Creates the pair and starts following the slave's clients. Returns "" or the error.
  std::string open();
  /// /dev/pts/N
  const std::string& slavePath() const noexcept { return slave_path_; }
  /// Gives the slave to group `group` with mode `mode` (fchown, fchmod: root may choose any
  /// group, another user one of its own). Returns "" or the error naming the call.
  std::string setAccess(gid_t group, mode_t mode);
  /// Makes `path` a symbolic link to the slave (replacing an old link, never a file).
  /// Returns "" or the error naming the path. The link is removed by the destructor.
  std::string link(const std::string& path);

  /// When the exclusive flag is set (at most every kProbeIntervalNs): if no client has the slave
  /// open any more, clears it (exclusiveReleases() counts those); a client that still has it open
  /// keeps it. Only the master knows whether a client is left (POLLHUP once no slave descriptor is
  /// open), so the check closes our own slave for a moment, with the flag cleared so that we may
  /// open it again without CAP_SYS_ADMIN; a client that is still there gets its flag back. Call it
  /// often (walkersim: every tick); non-blocking, allocates nothing.
  void clearAbandonedExclusive(std::int64_t now_ns) noexcept;
  static constexpr std::int64_t kProbeIntervalNs = 100'000'000;
  /// Times clearAbandonedExclusive() found a flag left by a client gone, and cleared it.
  std::uint64_t exclusiveReleases() const noexcept { return exclusive_releases_; }
  /// Times it could not open the slave again (errno in lastReopenError()); it retries each probe.
  std::uint64_t reopenFailures() const noexcept { return reopen_failures_; }
  int lastReopenError() const noexcept { return last_reopen_error_; }

  IoResult read(std::span<std::uint8_t> into) noexcept override;
  IoResult write(std::span<const std::uint8_t> bytes) noexcept override;
  DeviceState state() const noexcept override {
    return master_ >= 0 ? DeviceState::kOpen : DeviceState::kClosed;
  }
  int fd() const noexcept { return master_; }

 private:
  int master_ = -1;
  int slave_ = -1;
  std::int64_t next_probe_ns_ = 0;
  std::uint64_t exclusive_releases_ = 0;
  std::uint64_t reopen_failures_ = 0;
  int last_reopen_error_ = 0;
  std::string slave_path_;
  std::string link_path_;
};

}  // namespace walker::hal
