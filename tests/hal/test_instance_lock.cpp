// Instance locks between real processes: a second holder (a forked child) is refused with the
// resource and the holder's name and pid; a holder's death hands the lock over; lock files
// are named per resource and never followed through a symbolic link.
#include "walker/hal/instance_lock.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <string>

#include "child_process.hpp"

namespace walker::hal {
namespace {

// The kernel's comm of this test binary: its file name cut to 15 characters.
constexpr const char* kOwnComm = "test_instance_l";

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Writes `text` to the pipe and leaves the process without running destructors or gtest.
[[noreturn]] void reportAndExit(int fd, const std::string& text, int code) {
  [[maybe_unused]] const ssize_t n = ::write(fd, text.data(), text.size());
  ::_exit(code);
}

std::string readAll(int fd) {
  std::string text;
  char buf[256];
  ssize_t n = 0;
  while ((n = ::read(fd, buf, sizeof buf)) > 0)
    text.append(buf, static_cast<std::size_t>(n));
  return text;
}

class InstanceLockTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = test::makeTempDir("instance_lock");
    ASSERT_FALSE(dir.empty());
  }
  std::string dir;
};

TEST(InstanceLockName, OneFilePerResourceKind) {
  EXPECT_EQ(InstanceLock::lockFileName("/dev/ttyWALKER_NONE"), "walkerd-ttyWALKER_NONE.lock");
  EXPECT_EQ(InstanceLock::lockFileName("can0"), "walkerd-can0.lock");
  EXPECT_EQ(InstanceLock::lockFileName("udp:127.0.0.1:47800"), "walkerd-udp-127.0.0.1-47800.lock");
  EXPECT_EQ(InstanceLock::lockFileName("/dev/pts/3x"), "walkerd-pts-3x.lock");
  EXPECT_EQ(InstanceLock::lockFileName("odd$name*"), "walkerd-odd_name_.lock");
}

TEST_F(InstanceLockTest, ASymbolicLinkToADeviceTakesTheDevicesLock) {
  const std::string device = dir + "/ttyREAL";
  std::ofstream(device) << "";
  const std::string link = dir + "/by-id-usb-imu";
  ASSERT_EQ(::symlink(device.c_str(), link.c_str()), 0);
  EXPECT_EQ(InstanceLock::lockFileName(link), InstanceLock::lockFileName(device));
  auto first = InstanceLock::acquire(dir, device);
  ASSERT_TRUE(first.lock) << first.error;
  EXPECT_FALSE(InstanceLock::acquire(dir, link).lock);
}

TEST_F(InstanceLockTest, TheHolderWritesItsPid) {
  auto r = InstanceLock::acquire(dir, "can0");
  ASSERT_TRUE(r.lock) << r.error;
  EXPECT_EQ(r.lock->path(), dir + "/walkerd-can0.lock");
  EXPECT_EQ(r.lock->resource(), "can0");
  EXPECT_EQ(readFile(r.lock->path()), std::to_string(::getpid()) + "\n");
}

TEST_F(InstanceLockTest, ASecondAcquireInAForkedChildFailsNamingTheHolder) {
  auto held = InstanceLock::acquire(dir, "/dev/ttyWALKER_TEST");
  ASSERT_TRUE(held.lock) << held.error;
  int out[2];
  ASSERT_EQ(::pipe(out), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(out[0]);
    auto second = InstanceLock::acquire(dir, "/dev/ttyWALKER_TEST");
    reportAndExit(out[1], second.error, second.lock ? 1 : 0);
  }
  ::close(out[1]);
  const std::string error = readAll(out[0]);
  ::close(out[0]);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "the child got the lock";
  EXPECT_EQ(error, "/dev/ttyWALKER_TEST is held by " + std::string(kOwnComm) + " (pid " +
                       std::to_string(::getpid()) + ")");
}

TEST_F(InstanceLockTest, TheLockOfAKilledHolderIsTakenOver) {
  int ready[2], hold[2];
  ASSERT_EQ(::pipe(ready), 0);
  ASSERT_EQ(::pipe(hold), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(ready[0]);
    ::close(hold[1]);
    auto r = InstanceLock::acquire(dir, "udp:127.0.0.1:47800");
    [[maybe_unused]] const ssize_t n = ::write(ready[1], r.lock ? "L" : "E", 1);
    char c = 0;
    [[maybe_unused]] const ssize_t m = ::read(hold[0], &c, 1);  // until killed
    ::_exit(0);
  }
  ::close(ready[1]);
  ::close(hold[0]);
  char c = 0;
  ASSERT_EQ(::read(ready[0], &c, 1), 1);
  ASSERT_EQ(c, 'L');
  auto refused = InstanceLock::acquire(dir, "udp:127.0.0.1:47800");
  EXPECT_FALSE(refused.lock);
  EXPECT_EQ(refused.error, "udp:127.0.0.1:47800 is held by " + std::string(kOwnComm) + " (pid " +
                               std::to_string(child) + ")");

  ASSERT_EQ(::kill(child, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ::close(ready[0]);
  ::close(hold[1]);
  // The dead holder's file (with its pid) is still there; flock is free again.
  const std::string path = dir + "/walkerd-udp-127.0.0.1-47800.lock";
  EXPECT_EQ(readFile(path), std::to_string(child) + "\n");
  auto taken = InstanceLock::acquire(dir, "udp:127.0.0.1:47800");
  ASSERT_TRUE(taken.lock) << taken.error;
  EXPECT_EQ(readFile(path), std::to_string(::getpid()) + "\n");
}

TEST_F(InstanceLockTest, ReleasedWhenTheLastOwnerIsDestroyedNotWhenMoved) {
  std::optional<InstanceLock> kept;
  {
    auto r = InstanceLock::acquire(dir, "can1");
    ASSERT_TRUE(r.lock);
    kept.emplace(std::move(*r.lock));
  }  // the moved-from lock is destroyed here: the lock must survive in `kept`
  EXPECT_FALSE(InstanceLock::acquire(dir, "can1").lock);
  kept.reset();
  EXPECT_TRUE(InstanceLock::acquire(dir, "can1").lock);
}

TEST_F(InstanceLockTest, APlantedSymbolicLinkIsNeitherFollowedNorTruncated) {
  const std::string victim = dir + "/precious";
  std::ofstream(victim) << "keep me";
  ASSERT_EQ(::symlink(victim.c_str(), (dir + "/walkerd-can0.lock").c_str()), 0);
  auto r = InstanceLock::acquire(dir, "can0");
  EXPECT_FALSE(r.lock);
  EXPECT_EQ(r.error, "cannot lock can0: " + dir + "/walkerd-can0.lock is a symbolic link");
  EXPECT_EQ(readFile(victim), "keep me");
}

TEST_F(InstanceLockTest, AMissingLockDirectoryIsNamed) {
  auto r = InstanceLock::acquire(dir + "/missing", "can0");
  EXPECT_FALSE(r.lock);
  EXPECT_EQ(r.error,
            "cannot lock can0: " + dir + "/missing/walkerd-can0.lock: No such file or directory");
  EXPECT_EQ(InstanceLock::acquire(dir, "").error, "instance lock: empty resource name");
}

TEST_F(InstanceLockTest, AnExplicitLockFileBesideASocket) {
  const std::string socket = dir + "/control.sock";
  auto r = InstanceLock::acquireFile(socket + ".lock", socket);
  ASSERT_TRUE(r.lock) << r.error;
  EXPECT_EQ(r.lock->path(), socket + ".lock");
  auto again = InstanceLock::acquireFile(socket + ".lock", socket);
  EXPECT_EQ(again.error, socket + " is held by " + std::string(kOwnComm) + " (pid " +
                             std::to_string(::getpid()) + ")");
}

}  // namespace
}  // namespace walker::hal
