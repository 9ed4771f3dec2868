#pragma once
// Reopen scheduling for a device that failed: the first retry after `min_ns`, each further
// failure doubles the wait up to `max_ns`, success resets it. A dead device therefore costs a
// few syscalls per `max_ns`, never a busy loop, and a device that comes back is found quickly.
#include <algorithm>
#include <cstdint>

namespace walker::hal {

struct BackoffPolicy {
  std::int64_t min_ns = 100'000'000;    // 0.1 s
  std::int64_t max_ns = 5'000'000'000;  // 5 s
};

class Backoff {
 public:
  explicit Backoff(const BackoffPolicy& policy = {}) noexcept
      : policy_(policy), wait_ns_(policy.min_ns) {}

  /// A failure at `now_ns`: the next attempt is due one wait later; the wait doubles.
  void failed(std::int64_t now_ns) noexcept {
    next_ns_ = now_ns + wait_ns_;
    wait_ns_ = std::min(2 * wait_ns_, policy_.max_ns);
  }
  void succeeded() noexcept { wait_ns_ = policy_.min_ns; }
  bool due(std::int64_t now_ns) const noexcept { return now_ns >= next_ns_; }
  std::int64_t nextAttemptNs() const noexcept { return next_ns_; }
  std::int64_t currentWaitNs() const noexcept { return wait_ns_; }

 private:
  BackoffPolicy policy_;
  std::int64_t wait_ns_;
  std::int64_t next_ns_ = 0;
};

}  // namespace walker::hal
