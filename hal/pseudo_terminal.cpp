#include "walker/hal/pseudo_terminal.hpp"

#include <fcntl.h>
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
