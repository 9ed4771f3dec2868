// Serial port (termios) and the WitMotion IMU over it, against a real pseudo-terminal: raw
// bytes both ways, clear errors for missing / forbidden / non-terminal paths, hang-up detected,
// reopened with back-off and never a busy loop.
#include "walker/hal/serial_port.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/ioctl.h>
#include <sys/wait.h>
#include <termios.h>
#include <unistd.h>

#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "walker/hal/pseudo_terminal.hpp"
#include "walker/hal/witmotion_imu.hpp"

namespace walker::hal {
namespace {

constexpr std::int64_t kMs = 1'000'000;

std::string tempPath(const std::string& name) {
  return ::testing::TempDir() + "walker_" + name + "_" + std::to_string(::getpid());
}

std::vector<std::uint8_t> drain(ByteStream& s, std::size_t want) {
  std::vector<std::uint8_t> got;
  std::array<std::uint8_t, 256> buf{};
  for (int i = 0; i < 2000 && got.size() < want; ++i) {
    const IoResult r = s.read(buf);
    if (r.ok())
      got.insert(got.end(), buf.begin(), buf.begin() + static_cast<long>(r.bytes));
    else
      ::usleep(500);
  }
  return got;
}

TEST(SerialPort, MissingDeviceIsAClearErrorNamingThePath) {
  SerialPort port({"/dev/ttyWALKER_NOPE", 921600, {}});
  const std::string e = port.open();
  EXPECT_EQ(e, "/dev/ttyWALKER_NOPE: No such file or directory");
  EXPECT_EQ(port.state(), DeviceState::kBackoff);
  EXPECT_EQ(port.stats().open_failures, 1u);
  std::array<std::uint8_t, 8> b{};
  EXPECT_EQ(port.read(b).status, IoStatus::kClosed);
}

TEST(SerialPort, APathThatIsNotATerminalIsRefused) {
  const std::string path = tempPath("plain_file");
  std::ofstream(path) << "not a tty";
  SerialPort port({path, 115200, {}});
  EXPECT_EQ(port.open(), path + ": Inappropriate ioctl for device (not a serial device)");
  ::unlink(path.c_str());
}

TEST(SerialPort, UnsupportedBaudRateIsRefused) {
  PseudoTerminal pty;
  ASSERT_EQ(pty.open(), "");
  SerialPort port({pty.slavePath(), 12345, {}});
  EXPECT_EQ(port.open(), pty.slavePath() + ": unsupported baud rate 12345");
  EXPECT_TRUE(SerialPort::supportedBaud(921600));
  EXPECT_FALSE(SerialPort::supportedBaud(0));
}

TEST(SerialPort, PermissionDeniedNamesThePathAndTheGroup) {
  // Root may open anything, so the check runs in a child that dropped to "nobody".
  PseudoTerminal pty;
  ASSERT_EQ(pty.open(), "");
  ::chmod(pty.slavePath().c_str(), 0600);
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(fds[0]);
    if (::geteuid() == 0 && (::setgid(65534) != 0 || ::setuid(65534) != 0)) ::_exit(3);
    SerialPort port({pty.slavePath(), 921600, {}});
    const std::string e = port.open();
    const ssize_t w = ::write(fds[1], e.data(), e.size());
    ::_exit(w == static_cast<ssize_t>(e.size()) ? 0 : 4);
  }
  ::close(fds[1]);
  std::string msg;
  char c;
  while (::read(fds[0], &c, 1) == 1)
    msg += c;
  ::close(fds[0]);
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  EXPECT_EQ(msg, pty.slavePath() +
                     ": Permission denied (is the user in the device's group, e.g. dialout?)");
}

TEST(SerialPort, MovesRawBytesBothWaysUntranslated) {
  PseudoTerminal pty;
  ASSERT_EQ(pty.open(), "");
  SerialPort port({pty.slavePath(), 921600, {}});
  ASSERT_EQ(port.open(), "");
  ASSERT_EQ(port.state(), DeviceState::kOpen);
  termios tio{};
  ASSERT_EQ(::tcgetattr(port.fd(), &tio), 0);
  EXPECT_EQ(cfgetispeed(&tio), static_cast<speed_t>(B921600));
  EXPECT_EQ(tio.c_cflag & CSIZE, static_cast<tcflag_t>(CS8));
  EXPECT_EQ(tio.c_cflag & (PARENB | CSTOPB | CRTSCTS), 0u);
  // Every byte value, CR, LF, XON/XOFF and ^C included, arrives as sent, both ways.
  std::vector<std::uint8_t> all(256);
  for (int i = 0; i < 256; ++i)
    all[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(i);
  ASSERT_EQ(pty.write(all).bytes, 256u);
  EXPECT_EQ(drain(port, 256), all);
  ASSERT_EQ(port.write(all).bytes, 256u);
  EXPECT_EQ(drain(pty, 256), all);
  std::array<std::uint8_t, 16> b{};
  EXPECT_EQ(port.read(b).status, IoStatus::kWouldBlock);  // nothing more: does not block
}

TEST(SerialPort, HangUpIsReportedThenReopenedWithBackoffAndNoBusyLoop) {
  // The device is reached through a symbolic link, as udev names USB adapters
  // (/dev/serial/by-id/...); unplugging removes it, replugging creates a new tty.
  const std::string link = tempPath("imu_link");
  auto pty = std::make_unique<PseudoTerminal>();
  ASSERT_EQ(pty->open(), "");
  ASSERT_EQ(pty->link(link), "");
  SerialPort port({link, 921600, {100 * kMs, 400 * kMs}});
  ASSERT_EQ(port.open(0), "");
  pty.reset();  // unplug: the slave now reads EIO / EOF, and the link is gone
  std::array<std::uint8_t, 16> b{};
  const IoResult r = port.read(b);
  EXPECT_TRUE(r.status == IoStatus::kClosed || r.status == IoStatus::kError);
  EXPECT_EQ(port.state(), DeviceState::kBackoff);
  EXPECT_EQ(port.stats().disconnects, 1u);

  // Before the back-off is due nothing is attempted, however often the loop asks.
  for (int i = 0; i < 10000; ++i)
    port.service(50 * kMs);
  EXPECT_EQ(port.stats().open_failures, 0u);
  port.service(100 * kMs);  // due: the device is still missing
  EXPECT_EQ(port.stats().open_failures, 1u);
  EXPECT_EQ(port.backoff().nextAttemptNs(), 300 * kMs);  // the wait doubled to 200 ms
  port.service(299 * kMs);
  EXPECT_EQ(port.stats().open_failures, 1u);

  PseudoTerminal replugged;
  ASSERT_EQ(replugged.open(), "");
  ASSERT_EQ(replugged.link(link), "");
  port.service(300 * kMs);
  ASSERT_EQ(port.state(), DeviceState::kOpen);
  EXPECT_EQ(port.stats().opens, 2u);
  const std::vector<std::uint8_t> hello = {'o', 'k'};
  replugged.write(hello);
  EXPECT_EQ(drain(port, 2), hello);
}

TEST(SerialPort, GivesUpItsExclusiveFlagWhenItCloses) {
  PseudoTerminal pty;
  ASSERT_EQ(pty.open(), "");
  SerialPort port({pty.slavePath(), 921600, {}});
  ASSERT_EQ(port.open(), "");
  // Exclusive while open: a second opener (not root) would get EBUSY.
  const auto exclusive = [&] {
    const int fd = ::open(pty.slavePath().c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) return errno == EBUSY;  // not root: refused because it is exclusive
    int flag = 0;
    ::ioctl(fd, TIOCGEXCL, &flag);
    ::close(fd);
    return flag != 0;
  };
  EXPECT_TRUE(exclusive());
  // Given up before the close: a pty's terminal outlives this descriptor (walkersim holds the
  // other side), and a flag left on it would refuse the next walkerd that is not root.
  port.close();
  EXPECT_FALSE(exclusive());
  ASSERT_EQ(port.open(), "");
  EXPECT_TRUE(exclusive());
}

TEST(WitMotionImu, DeliversEverySampleInOrderOverAPtyWithoutAllocating) {
  PseudoTerminal pty;
  ASSERT_EQ(pty.open(), "");
  SerialPort port({pty.slavePath(), 921600, {}});
  ASSERT_EQ(port.open(), "");
  MonotonicClock clock;
  WitMotionImu imu(port, clock);
  std::array<msg::ImuSample, 16> out{};
  std::vector<double> got;
  got.reserve(4000);
  test::AllocationCounter c;
  for (int i = 0; i < 2000; ++i) {
    msg::ImuSample s;
    s.accel_mps2 = {0.01 * i, 0, 9.8};  // numbered through x
    std::array<std::uint8_t, protocol::kWitCycleMaxSize> bytes{};
    const std::size_t n = protocol::encodeWitMotionCycle(s, i * 5 / 2, bytes);
    ASSERT_EQ(pty.write(std::span(bytes).first(n)).bytes, n);
    if (i % 4 == 3) {  // the daemon drains every 4 samples (100 Hz loop, 400 Hz IMU)
      const std::size_t k = imu.read(out);
      for (std::size_t j = 0; j < k; ++j)
        got.push_back(out[j].accel_mps2.x());
    }
  }
  EXPECT_EQ(c.count(), 0u);
  for (int tries = 0; tries < 100 && got.size() < 2000; ++tries) {
    const std::size_t k = imu.read(out);
    for (std::size_t j = 0; j < k; ++j)
      got.push_back(out[j].accel_mps2.x());
  }
  ASSERT_EQ(got.size(), 2000u);
  for (std::size_t i = 0; i < got.size(); ++i)
    ASSERT_NEAR(got[i], 0.01 * static_cast<double>(i), 0.003);
  EXPECT_EQ(imu.decoder().gaps, 0u);
  EXPECT_EQ(imu.decoder().checksum_errors, 0u);
}

TEST(WitMotionImu, AReconnectRestartsTheDecoderSoHalfPacketsNeverJoin) {
  const std::string link = tempPath("imu_reconnect");
  auto pty = std::make_unique<PseudoTerminal>();
  ASSERT_EQ(pty->open(), "");
  ASSERT_EQ(pty->link(link), "");
  SerialPort port({link, 921600, {1, 2}});  // reopen at once
  ASSERT_EQ(port.open(), "");
  MonotonicClock clock;
  WitMotionImu imu(port, clock);
  std::array<std::uint8_t, protocol::kWitCycleMaxSize> bytes{};
  const std::size_t n = protocol::encodeWitMotionCycle(msg::ImuSample{}, -1, bytes);
  pty->write(std::span(bytes).first(20));  // a cycle cut off by the unplug
  std::array<msg::ImuSample, 4> out{};
  for (int i = 0; i < 20; ++i)
    imu.read(out);
  pty.reset();
  for (int i = 0; i < 5; ++i)
    EXPECT_EQ(imu.read(out), 0u);
  EXPECT_EQ(imu.link().disconnects, 1u);
  PseudoTerminal again;
  ASSERT_EQ(again.open(), "");
  ASSERT_EQ(again.link(link), "");
  std::size_t got = 0;
  for (int i = 0; i < 200 && got == 0; ++i) {
    if (i == 10) again.write(std::span(bytes).subspan(20, n - 20));
    if (i == 20) again.write(std::span(bytes).first(n));
    got += imu.read(out);
    ::usleep(1000);
  }
  // The old cycle's tail completed neither its gyro packet nor a sample: only its angle packet
  // decoded, alone (one incomplete cycle), and the one sample is the new full cycle's.
  EXPECT_EQ(got, 1u);
  EXPECT_EQ(imu.decoder().incomplete_samples, 1u);
}

}  // namespace
}  // namespace walker::hal
