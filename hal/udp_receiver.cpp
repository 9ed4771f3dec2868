#include "walker/hal/udp_receiver.hpp"

#include <netinet/in.h>
#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <sys/socket.h>

#include <cerrno>
#include <cstring>
#include <utility>

#include "walker/hal/io_result.hpp"
#include "walker/hal/thread_start.hpp"

namespace walker::hal {

namespace {

// One byte more than the largest valid datagram: anything that fills it is oversize.
constexpr std::size_t kSlot = protocol::kDatagramMaxSize + 1;

void toArray(const Vec3& v, std::array<double, 3>& a) noexcept {
  for (int i = 0; i < 3; ++i)
    a[static_cast<std::size_t>(i)] = v[i];
}

Vec3 toVec(const std::array<double, 3>& a) noexcept {
  return {a[0], a[1], a[2]};
}

}  // namespace

struct UdpReceiver::Batch {
  std::array<std::array<std::uint8_t, kSlot>, kBatch> data{};
  std::array<iovec, kBatch> iov{};
  std::array<sockaddr_in, kBatch> from{};
  std::array<std::array<char, CMSG_SPACE(sizeof(std::uint32_t))>, kBatch> control{};
  std::array<mmsghdr, kBatch> msgs{};

  /// Re-arms the headers recvmmsg() overwrites (lengths in and out).
  void arm() noexcept {
    for (std::size_t i = 0; i < kBatch; ++i) {
      iov[i] = {data[i].data(), kSlot};
      msghdr& h = msgs[i].msg_hdr;
      h = {};
      h.msg_name = &from[i];
      h.msg_namelen = sizeof(sockaddr_in);
      h.msg_iov = &iov[i];
      h.msg_iovlen = 1;
      h.msg_control = control[i].data();
      h.msg_controllen = control[i].size();
      msgs[i].msg_len = 0;
    }
  }
};

UdpReceiver::UdpReceiver(Clock& clock, UdpReceiverOptions options)
    : clock_(clock),
      options_(std::move(options)),
      filter_(options_.filter),
      batch_(std::make_unique<Batch>()) {}

UdpReceiver::~UdpReceiver() {
  stop();
}

std::string UdpReceiver::open() {
  const bool roles = options_.camera || options_.ir;
  auto add = [&](std::optional<Endpoint> peer, SocketRoles r, UdpRole counted_as) -> std::string {
    auto s = std::make_unique<Socket>();
    s->roles = r;
    s->counted_as = counted_as;
    UdpReceiveOptions o;
    o.share_port = roles;
    o.connect_to = peer;
    o.buffer_bytes = options_.buffer_bytes;
    o.count_drops = true;
    Endpoint at = options_.bind;
    if (!sockets_.empty()) at.port = sockets_.front()->socket.local().port;  // bound port 0
    if (auto e = s->socket.bind(at, o); !e.empty()) return e;
    const std::size_t got = s->socket.receiveBufferBytes();
    if (options_.buffer_bytes > 0 && got < options_.buffer_bytes && warnings_.empty())
      warnings_.push_back("hal.udp.receive_buffer_kib: asked for " +
                          std::to_string(options_.buffer_bytes / 1024) + " KiB, the kernel gave " +
                          std::to_string(got / 1024) +
                          " KiB (raise net.core.rmem_max, or grant CAP_NET_ADMIN)");
    sockets_.push_back(std::move(s));
    return {};
  };
  // The catch-all first: it fixes the port (hal.udp.bind may name port 0 in a test).
  if (auto e =
          add(std::nullopt, roles ? SocketRoles::none() : SocketRoles::any(), UdpRole::kUnknown);
      !e.empty())
    return e;
  if (options_.camera && options_.ir && *options_.camera == *options_.ir)
    return add(options_.camera, SocketRoles::any(), UdpRole::kCamera);  // one sensor box, both
  if (options_.camera)
    if (auto e = add(options_.camera, {true, false}, UdpRole::kCamera); !e.empty()) return e;
  if (options_.ir)
    if (auto e = add(options_.ir, {false, true}, UdpRole::kIr); !e.empty()) return e;
  return {};
}

Endpoint UdpReceiver::local() const noexcept {
  return sockets_.empty() ? Endpoint{} : sockets_.front()->socket.local();
}

std::string UdpReceiver::start() {
  if (sockets_.empty()) return "the UDP receiver has no socket (open() first)";
  if (auto e = stop_.open(); !e.empty()) return "the UDP receiver's stop event: " + e;
  try {
    thread_ = startThread("the UDP receiver thread", [this] { run(); });
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  if (!options_.cpus.empty()) {
    cpu_set_t set;
    CPU_ZERO(&set);
    for (const int c : options_.cpus)
      CPU_SET(c, &set);
    if (const int e = pthread_setaffinity_np(thread_.native_handle(), sizeof set, &set); e != 0)
      warnings_.push_back("hal.udp.receiver_cpus: " + describeErrno("pthread_setaffinity_np", e) +
                          ": the receiver runs on any CPU");
  }
  if (options_.fifo_priority > 0) {
    // Set from here, so the result is known before start() returns (one warning, as the loop's
    // own real-time set-up degrades: hal/realtime.hpp).
    sched_param p{};
    p.sched_priority = options_.fifo_priority;
    if (const int e = pthread_setschedparam(thread_.native_handle(), SCHED_FIFO, &p); e != 0)
      warnings_.push_back("hal.udp.receiver_priority: SCHED_FIFO " +
                          std::to_string(options_.fifo_priority) + " not permitted (" +
                          describeErrno("pthread_setschedparam", e) +
                          "): the receiver runs at normal priority");
  }
  return {};
}

void UdpReceiver::stop() noexcept {
  if (!thread_.joinable()) return;
  stopping_.store(true, std::memory_order_relaxed);
  stop_.signal();
  thread_.join();
}

std::size_t UdpReceiver::drain(Socket& s, Batch& b) noexcept {
  std::size_t taken = 0;
  bool stored = false;
  while (taken < kMaxPerPass) {
    b.arm();
    const int n =
        ::recvmmsg(s.socket.fd(), b.msgs.data(), kBatch, MSG_DONTWAIT | MSG_TRUNC, nullptr);
    if (n < 0) {
      if (errno != EAGAIN && errno != EINTR) filter_.channelError();
      break;
    }
    const std::int64_t now = clock_.nowNs();
    for (int i = 0; i < n; ++i) {
      const auto k = static_cast<std::size_t>(i);
      msghdr& h = b.msgs[k].msg_hdr;
      for (cmsghdr* c = CMSG_FIRSTHDR(&h); c != nullptr; c = CMSG_NXTHDR(&h, c)) {
        if (c->cmsg_level != SOL_SOCKET || c->cmsg_type != SO_RXQ_OVFL) continue;
        std::uint32_t drops = 0;
        std::memcpy(&drops, CMSG_DATA(c), sizeof drops);
        filter_.kernelDropped(s.counted_as, drops - s.drops_seen);  // modulo 2^32
        s.drops_seen = drops;
      }
      // MSG_TRUNC in recvmmsg's flags: msg_len is the datagram's real size.
      const std::size_t size = b.msgs[k].msg_len;
      const Endpoint from{ntohl(b.from[k].sin_addr.s_addr), ntohs(b.from[k].sin_port)};
      protocol::SpeedDatagram d;
      if (!filter_.accept(std::span<const std::uint8_t>(b.data[k]).first(std::min(size, kSlot)),
                          size, from, s.roles, now, d))
        continue;
      stored = true;
      if (d.type == protocol::DatagramType::kPatientSpeed) {
        latest_.speed_t_ns = now;
        toArray(d.velocity, latest_.speed_velocity);
        ++latest_.speed_count;
      } else {
        latest_.pose_t_ns = now;
        toArray(d.pose, latest_.pose);
        toArray(d.velocity, latest_.pose_velocity);
        ++latest_.pose_count;
      }
    }
    taken += static_cast<std::size_t>(n);
    if (static_cast<std::size_t>(n) < kBatch) break;  // the queue is empty
  }
  if (stored) published_.store(latest_);  // the newest of the pass, as soon as it is known
  return taken;
}

void UdpReceiver::run() noexcept {
  std::array<pollfd, kMaxSockets + 1> fds{};
  const std::size_t n = sockets_.size();
  for (std::size_t i = 0; i < n; ++i)
    fds[i] = {sockets_[i]->socket.fd(), POLLIN, 0};
  fds[n] = {stop_.fd(), POLLIN, 0};
  // Role sockets first (they were opened after the catch-all).
  while (!stopping_.load(std::memory_order_relaxed)) {
    if (::poll(fds.data(), n + 1, -1) < 0) {
      if (errno == EINTR) continue;
      filter_.channelError();
      published_stats_.store(filter_.stats());
      return;
    }
    wakeups_.fetch_add(1, std::memory_order_relaxed);
    if (fds[n].revents != 0) break;
    // Round robin until every socket is empty: a flood on one never keeps the others waiting
    // longer than one pass of kMaxPerPass datagrams.
    for (bool more = true; more && !stopping_.load(std::memory_order_relaxed);) {
      more = false;
      for (std::size_t i = n; i-- > 0;)
        more = drain(*sockets_[i], *batch_) == kMaxPerPass || more;
      published_stats_.store(filter_.stats());
    }
  }
}

SpeedUpdate UdpReceiver::read(msg::PatientSpeedSample& speed, msg::RobotPoseSample& pose) noexcept {
  SpeedUpdate u;
  Latest l;
  // One attempt each: a store in progress means "next cycle" (the loop never spins).
  if (published_.tryLoad(l)) {
    if (l.speed_count != read_speed_count_) {
      read_speed_count_ = l.speed_count;
      speed.t_ns = l.speed_t_ns;
      speed.velocity = toVec(l.speed_velocity);
      u.patient_speed = true;
    }
    if (l.pose_count != read_pose_count_) {
      read_pose_count_ = l.pose_count;
      pose.t_ns = l.pose_t_ns;
      pose.pose = toVec(l.pose);
      pose.velocity = toVec(l.pose_velocity);
      u.robot_pose = true;
    }
  }
  published_stats_.tryLoad(stats_);
  return u;
}

}  // namespace walker::hal
