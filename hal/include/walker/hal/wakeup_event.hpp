#pragma once
// Wakes a thread that sleeps in poll(): an eventfd that another thread signals (a server's
// stop request). Non-copyable: it owns the descriptor.
#include <string>

namespace walker::hal {

class WakeupEvent {
 public:
  WakeupEvent() = default;
  ~WakeupEvent();
  WakeupEvent(const WakeupEvent&) = delete;
  WakeupEvent& operator=(const WakeupEvent&) = delete;

  /// Creates the eventfd (non-blocking, close-on-exec). Returns "" or the error.
  std::string open();
  /// Makes fd() readable; safe from any thread, async-signal-safe.
  void signal() noexcept;
  void close() noexcept;
  /// For poll(): readable once signalled (a one-shot: the server's stop).
  int fd() const noexcept { return fd_; }

 private:
  int fd_ = -1;
};

}  // namespace walker::hal
