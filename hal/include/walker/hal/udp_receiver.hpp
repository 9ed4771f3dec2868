#pragma once
// The speed and pose datagrams received off the real-time thread (issue 22; docs/daemon.md,
// "The network off the loop"). A receiver thread sleeps in poll() until a datagram arrives,
// takes every datagram that waits with recvmmsg() (one system call for up to kBatch), checks
// each (SpeedDatagramFilter) and hands the loop only the newest valid sample of each stream
// through a sequence lock; the loop's read() is then one wait-free copy whatever the network
// does. SPEC §2 drains UDP in the cycle; this departs from it so that a flood costs the
// receiver, never the cycle.
//
// Sockets: one per configured sender role (camera, IR), bound to hal.udp.bind and connected
// to the sensor's address, so the kernel files a datagram under its sender before anything is
// read; one catch-all socket on the same port for everything else (with roles configured, only
// counted: "unknown_sender"; without, it is the only socket and carries both roles, with
// hal.udp.allow). Each role socket is drained before the catch-all on every wake-up, and no
// socket gets more than kMaxPerPass datagrams before the others have had their turn. The
// kernel's drops of a full buffer are counted per socket (SO_RXQ_OVFL).
//
// Threads: the receiver writes, the loop reads (read(), stats()); nothing else is shared.
#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "walker/hal/clock.hpp"
#include "walker/hal/speed_source.hpp"
#include "walker/hal/udp_socket.hpp"
#include "walker/hal/wakeup_event.hpp"
#include "walker/util/seqlock.hpp"

namespace walker::hal {

struct UdpReceiverOptions {
  Endpoint bind;
  std::optional<Endpoint> camera;  // the camera's address (port 0: any of its ports)
  std::optional<Endpoint> ir;      // the IR sensor's address
  std::size_t buffer_bytes = std::size_t{1} << 20;  // each socket's receive buffer
  int fifo_priority = 0;  // the thread's SCHED_FIFO priority; 0 = normal scheduling
  std::vector<int> cpus;  // the thread's CPUs; empty = the process's
  UdpSpeedOptions filter;
};

class UdpReceiver final : public SpeedSource {
 public:
  static constexpr std::size_t kBatch = 32;        // datagrams per recvmmsg()
  static constexpr std::size_t kMaxPerPass = 256;  // per socket, before the next socket
  static constexpr std::size_t kMaxSockets = 3;    // camera, IR, catch-all

  UdpReceiver(Clock& clock, UdpReceiverOptions options);
  ~UdpReceiver() override;
  UdpReceiver(const UdpReceiver&) = delete;
  UdpReceiver& operator=(const UdpReceiver&) = delete;

  /// Binds the sockets. "" or what failed, naming the endpoint.
  std::string open();
  /// Starts the thread. "" or why it cannot run (the daemon then refuses to start).
  std::string start();
  /// Stops and joins the thread (idempotent; the destructor calls it).
  void stop() noexcept;
  /// What open() and start() could not do as asked but worked around: a receive buffer the
  /// kernel clamped (with the size obtained), a priority not permitted. One line each.
  const std::vector<std::string>& warnings() const noexcept { return warnings_; }

  SpeedUpdate read(msg::PatientSpeedSample& speed, msg::RobotPoseSample& pose) noexcept override;
  const UdpSpeedStats& stats() const noexcept override { return stats_; }
  bool authenticated() const noexcept override { return filter_.authenticated(); }

  /// The receiver thread's wake-ups from poll() so far (a burst is one).
  std::uint64_t wakeups() const noexcept { return wakeups_.load(std::memory_order_relaxed); }
  /// The port the sockets are bound to (the kernel's choice for port 0).
  Endpoint local() const noexcept;

 private:
  // Plain values (Eigen's vectors are not trivially copyable, which the sequence lock needs).
  struct Latest {
    std::int64_t speed_t_ns = 0;
    std::array<double, 3> speed_velocity{};
    std::int64_t pose_t_ns = 0;
    std::array<double, 3> pose{};
    std::array<double, 3> pose_velocity{};
    std::uint64_t speed_count = 0;  // accepted samples so far, per stream
    std::uint64_t pose_count = 0;
  };
  struct Socket {
    UdpSocket socket;
    SocketRoles roles;
    UdpRole counted_as = UdpRole::kUnknown;  // whose kernel drops they are
    std::uint32_t drops_seen = 0;            // the last SO_RXQ_OVFL value
  };
  struct Batch;  // recvmmsg()'s arrays (udp_receiver.cpp)

  void run() noexcept;
  std::size_t drain(Socket& s, Batch& b) noexcept;

  Clock& clock_;
  UdpReceiverOptions options_;
  std::vector<std::unique_ptr<Socket>> sockets_;
  WakeupEvent stop_;
  std::atomic<bool> stopping_{false};
  std::thread thread_;
  std::vector<std::string> warnings_;
  // The receiver thread's own.
  SpeedDatagramFilter filter_;
  Latest latest_;
  std::unique_ptr<Batch> batch_;
  // Shared: written by the receiver, read by the loop.
  util::SeqLock<Latest> published_;
  util::SeqLock<UdpSpeedStats> published_stats_;
  std::atomic<std::uint64_t> wakeups_{0};
  // The loop's own.
  std::uint64_t read_speed_count_ = 0;
  std::uint64_t read_pose_count_ = 0;
  UdpSpeedStats stats_;
};

}  // namespace walker::hal
