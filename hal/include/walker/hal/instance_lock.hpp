#pragma once
// One walkerd per resource: a second daemon on the same control socket, serial port, CAN
// interface or UDP port must refuse to start and say who holds it, instead of stealing bytes
// from the first (two readers of one tty each get half the IMU packets).
//
// A lock is flock(LOCK_EX | LOCK_NB) on a lock file, held for as long as the InstanceLock lives
// (the daemon keeps its locks for its lifetime). The holder writes its pid into the file so a
// refused second instance can name it: "/dev/ttyUSB0 is held by walkerd (pid 1234)". flock is
// released by the kernel when the holder dies, however it dies, so a stale lock file of a dead
// process is simply taken over; the file itself is never removed (removing it would let two
// processes lock two different inodes of the same name).
//
// flock belongs to the open file description: a forked child shares its parent's lock (walkerd
// does not fork); the descriptor is close-on-exec, so exec'd programs never hold it.
#include <optional>
#include <string>

namespace walker::hal {

class InstanceLock {
 public:
  struct Result;

  /// Locks `resource` ("/dev/ttyUSB0", "can0", "udp:127.0.0.1:47800") with the lock file
  /// `lock_dir`/lockFileName(resource). On conflict `error` names the resource and the holder.
  static Result acquire(const std::string& lock_dir, const std::string& resource);
  /// Locks `resource` with an explicit lock file (the control socket's "<socket path>.lock").
  static Result acquireFile(const std::string& lock_path, const std::string& resource);
  /// "walkerd-ttyUSB0.lock" for "/dev/ttyUSB0" (and for a symbolic link to it, such as
  /// /dev/serial/by-id/…: a device path is resolved first, so both names take the same lock);
  /// "walkerd-can0.lock"; "walkerd-udp-127.0.0.1-47800.lock" for "udp:127.0.0.1:47800".
  static std::string lockFileName(const std::string& resource);

  InstanceLock(InstanceLock&& other) noexcept;
  InstanceLock& operator=(InstanceLock&& other) noexcept;
  InstanceLock(const InstanceLock&) = delete;  // one owner of the lock's descriptor
  InstanceLock& operator=(const InstanceLock&) = delete;
  /// Releases the lock (closes the descriptor).
  ~InstanceLock();

  const std::string& path() const noexcept { return path_; }
  const std::string& resource() const noexcept { return resource_; }

 private:
  InstanceLock(int fd, const std::string& path, const std::string& resource);
  void release() noexcept;

  int fd_ = -1;
  std::string path_;
  std::string resource_;
};

struct InstanceLock::Result {
  std::optional<InstanceLock> lock;  // set on success
  std::string error;                 // set on failure
};

}  // namespace walker::hal
