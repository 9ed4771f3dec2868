#include "walker/hal/wakeup_event.hpp"

#include <sys/eventfd.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>

#include "walker/hal/io_result.hpp"

namespace walker::hal {

WakeupEvent::~WakeupEvent() {
  close();
}

std::string WakeupEvent::open() {
  close();
  fd_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  return fd_ < 0 ? describeErrno("eventfd", errno) : std::string();
}

void WakeupEvent::signal() noexcept {
  const std::uint64_t one = 1;
  // Only EAGAIN can fail here (the counter at its maximum), and then it is signalled already.
  [[maybe_unused]] const ssize_t n = ::write(fd_, &one, sizeof one);
}

void WakeupEvent::close() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

}  // namespace walker::hal
