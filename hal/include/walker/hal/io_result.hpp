#pragma once
// What a non-blocking device operation returns on the real-time path: a status the caller must
// look at, the byte count, and the errno behind a failure. No exceptions, no strings: the
// message is formatted off the real-time path (describe()).
#include <cstddef>
#include <cstdint>
#include <string>

namespace walker::hal {

enum class IoStatus : std::uint8_t {
  kOk = 0,      // `bytes` moved (> 0 for reads)
  kWouldBlock,  // nothing to read / no room to write now; try next cycle
  kClosed,      // end of file or hang-up: the device went away (unplugged, peer closed)
  kError,       // an I/O error (EIO, ENETDOWN, ...); `error` holds errno
};
const char* toString(IoStatus s) noexcept;

struct IoResult {
  IoStatus status = IoStatus::kOk;
  std::size_t bytes = 0;
  int error = 0;  // errno for kError (and for kClosed when the kernel said why)

  bool ok() const noexcept { return status == IoStatus::kOk; }
  static IoResult done(std::size_t n) noexcept { return {IoStatus::kOk, n, 0}; }
  static IoResult wouldBlock() noexcept { return {IoStatus::kWouldBlock, 0, 0}; }
  static IoResult closed(int err = 0) noexcept { return {IoStatus::kClosed, 0, err}; }
  static IoResult failed(int err) noexcept { return {IoStatus::kError, 0, err}; }
};

/// The lifecycle of a device handle, in the ros2_control sense: what is true in each state.
enum class DeviceState : std::uint8_t {
  kClosed = 0,  // never opened, or closed on purpose: no file descriptor
  kOpen,        // file descriptor valid, configured; reads and writes reach the device
  kBackoff,     // the device failed (or could not be opened); the next open attempt is due at
                // nextAttemptNs(): no file descriptor, reads return kClosed
};
const char* toString(DeviceState s) noexcept;

/// "path: strerror(error)" style text, for logs and start-up errors (allocates). `what` names the
/// call or the file it failed on.
std::string describeErrno(const std::string& what, int error);
/// strerror(error); for EPERM in a process under a seccomp filter (below) followed by
/// " (refused by the service's system-call filter? ...)": walkerd.service answers a call its
/// SystemCallFilter= refuses with EPERM.
std::string errnoText(int error);
/// Whether this process runs under a seccomp filter (/proc/self/status "Seccomp: 2"): a unit's
/// SystemCallFilter=, a container's. Read once; off the real-time path.
bool underSeccompFilter();

}  // namespace walker::hal
