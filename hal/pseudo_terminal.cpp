#include "walker/hal/pseudo_terminal.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdlib>

namespace walker::hal {

PseudoTerminal::~PseudoTerminal() {
  if (!link_path_.empty()) ::unlink(link_path_.c_str());
  if (slave_ >= 0) ::close(slave_);
  if (master_ >= 0) ::close(master_);
}

std::string PseudoTerminal::open() {
  master_ = ::posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (master_ < 0) return describeErrno("posix_openpt", errno);
  std::array<char, 128> name{};
  if (::grantpt(master_) != 0 || ::unlockpt(master_) != 0 ||
      ::ptsname_r(master_, name.data(), name.size()) != 0)
    return describeErrno("pseudo-terminal set-up", errno);
  slave_path_ = name.data();
  slave_ = ::open(slave_path_.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (slave_ < 0) return describeErrno(slave_path_, errno);
  termios tio{};
  if (::tcgetattr(slave_, &tio) != 0) return describeErrno(slave_path_ + ": tcgetattr", errno);
  ::cfmakeraw(&tio);
  if (::tcsetattr(slave_, TCSANOW, &tio) != 0)
    return describeErrno(slave_path_ + ": tcsetattr", errno);
  return {};
}

std::string PseudoTerminal::setAccess(gid_t group, mode_t mode) {
  if (::fchown(slave_, static_cast<uid_t>(-1), group) != 0)
    return describeErrno("fchown(" + slave_path_ + ", gid " + std::to_string(group) + ")", errno);
  if (::fchmod(slave_, mode) != 0)
    return describeErrno("fchmod(" + slave_path_ + ", " + std::to_string(mode) + ")", errno);
  return {};
}

std::string PseudoTerminal::link(const std::string& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0) {
    if (!S_ISLNK(st.st_mode)) return path + ": exists and is not a symbolic link; not replacing it";
    if (::unlink(path.c_str()) != 0) return describeErrno(path, errno);
  }
  if (::symlink(slave_path_.c_str(), path.c_str()) != 0) return describeErrno(path, errno);
  link_path_ = path;
  return {};
}

void PseudoTerminal::clearAbandonedExclusive(std::int64_t now_ns) noexcept {
  if (master_ < 0 || now_ns < next_probe_ns_) return;
  next_probe_ns_ = now_ns + kProbeIntervalNs;
  if (slave_ < 0) {  // a reopen failed last time: the master sees a hang-up until a client opens
    slave_ = ::open(slave_path_.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (slave_ < 0) {
      ++reopen_failures_;
      last_reopen_error_ = errno;
    }
    return;
  }
  int exclusive = 0;
  if (::ioctl(slave_, TIOCGEXCL, &exclusive) != 0 || exclusive == 0) return;
  // Cleared first: reopening an exclusive terminal takes CAP_SYS_ADMIN, which a walkersim run by
  // a member of dialout does not have. Then ours closed: POLLHUP on the master now means that no
  // descriptor of the slave is left anywhere (the kernel's own count; inotify's open and close
  // events cannot be counted, identical ones in a row are merged). The raw mode stays with the
  // terminal; bytes written meanwhile wait for the next reader, as they do between clients.
  ::ioctl(slave_, TIOCNXCL);
  ::close(slave_);
  pollfd p{master_, POLLIN, 0};
  const bool abandoned = ::poll(&p, 1, 0) == 1 && (p.revents & POLLHUP) != 0;
  slave_ = ::open(slave_path_.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (slave_ < 0) {
    ++reopen_failures_;
    last_reopen_error_ = errno;
  } else if (!abandoned) {
    ::ioctl(slave_, TIOCEXCL);  // a client still has it open: its flag, back
  }
  if (abandoned) ++exclusive_releases_;
}

IoResult PseudoTerminal::read(std::span<std::uint8_t> into) noexcept {
  if (master_ < 0) return IoResult::closed();
  const ssize_t n = ::read(master_, into.data(), into.size());
  if (n > 0) return IoResult::done(static_cast<std::size_t>(n));
  if (n < 0 && (errno == EAGAIN || errno == EINTR)) return IoResult::wouldBlock();
  // EIO would mean no slave is open; ours always is, so treat anything else as an error.
  return n == 0 ? IoResult::wouldBlock() : IoResult::failed(errno);
}

IoResult PseudoTerminal::write(std::span<const std::uint8_t> bytes) noexcept {
  if (master_ < 0) return IoResult::closed();
  const ssize_t n = ::write(master_, bytes.data(), bytes.size());
  if (n > 0) return IoResult::done(static_cast<std::size_t>(n));
  if (n < 0 && (errno == EAGAIN || errno == EINTR)) return IoResult::wouldBlock();
  return n == 0 ? IoResult::wouldBlock() : IoResult::failed(errno);
}

}  // namespace walker::hal
