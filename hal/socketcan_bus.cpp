#include "walker/hal/socketcan_bus.hpp"

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace walker::hal {

namespace {
// Bounded: one receive() call handles at most this many error frames before giving the loop
// back, so an error storm cannot stall a cycle.
constexpr int kMaxErrorFramesPerCall = 16;
}  // namespace

const char* toString(BusState s) noexcept {
  switch (s) {
    case BusState::kActive:
      return "active";
    case BusState::kWarning:
      return "warning";
    case BusState::kPassive:
      return "passive";
    case BusState::kBusOff:
      return "bus_off";
    case BusState::kDown:
      return "down";
    case BusState::kSilent:
      return "silent";
  }
  return "unknown";
}

SocketCanBus::~SocketCanBus() {
  close();
}

void SocketCanBus::close() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  state_ = BusState::kDown;
}

std::string SocketCanBus::open(const std::string& interface) {
  close();
  if (interface.empty() || interface.size() >= IFNAMSIZ)
    return "\"" + interface + "\": not a valid network interface name";
  fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ < 0) {
    const int e = errno;
    if (e == EAFNOSUPPORT || e == EPROTONOSUPPORT)
      return interface + ": this kernel has no SocketCAN (socket(PF_CAN, SOCK_RAW, CAN_RAW): " +
             std::strerror(e) + "; load the can and can-raw modules)";
    return describeErrno(interface + ": socket(PF_CAN)", e);
  }
  const unsigned index = ::if_nametoindex(interface.c_str());
  if (index == 0) {
    const int e = errno;
    close();
    return interface + ": no such CAN interface (" + std::strerror(e) + ")";
  }
  const can_err_mask_t errors = CAN_ERR_MASK;
  ::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &errors, sizeof errors);
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(index);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    const int e = errno;
    close();
    return describeErrno(interface + ": bind", e);
  }
  state_ = BusState::kActive;
  return {};
}

IoStatus SocketCanBus::send(const protocol::CanFrame& f) noexcept {
  if (fd_ < 0 || !f.valid()) {
    ++stats_.tx_dropped;
    return fd_ < 0 ? IoStatus::kClosed : IoStatus::kError;
  }
  can_frame cf{};
  cf.can_id = f.id | (f.extended ? CAN_EFF_FLAG : 0U) | (f.remote ? CAN_RTR_FLAG : 0U);
  cf.len = f.dlc;
  std::memcpy(cf.data, f.data.data(), f.dlc);
  const ssize_t n = ::write(fd_, &cf, sizeof cf);
  if (n == static_cast<ssize_t>(sizeof cf)) {
    ++stats_.tx_frames;
    if (state_ == BusState::kDown) state_ = BusState::kActive;
    return IoStatus::kOk;
  }
  ++stats_.tx_dropped;
  // ENOBUFS: the interface's transmit queue is full (a bus that does not acknowledge, or a
  // bus-off controller); EAGAIN likewise. ENETDOWN: the interface went down.
  if (n < 0 && (errno == EAGAIN || errno == ENOBUFS)) return IoStatus::kWouldBlock;
  if (n < 0 && errno == ENETDOWN) state_ = BusState::kDown;
  return IoStatus::kError;
}

IoStatus SocketCanBus::receive(protocol::CanFrame& frame) noexcept {
  if (fd_ < 0) return IoStatus::kClosed;
  for (int i = 0; i < kMaxErrorFramesPerCall; ++i) {
    can_frame cf{};
    const ssize_t n = ::read(fd_, &cf, sizeof cf);
    if (n < 0) {
      if (errno == EAGAIN || errno == EINTR) return IoStatus::kWouldBlock;
      if (errno == ENETDOWN) state_ = BusState::kDown;
      return IoStatus::kError;
    }
    if (n != static_cast<ssize_t>(sizeof cf)) continue;  // not a classic CAN frame
    if ((cf.can_id & CAN_ERR_FLAG) != 0) {
      onErrorFrame(cf.can_id, cf.data);
      continue;
    }
    frame.extended = (cf.can_id & CAN_EFF_FLAG) != 0;
    frame.remote = (cf.can_id & CAN_RTR_FLAG) != 0;
    frame.id = cf.can_id & (frame.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
    frame.dlc = cf.len > 8 ? 8 : cf.len;
    frame.data = {};
    if (!frame.remote) std::memcpy(frame.data.data(), cf.data, frame.dlc);
    ++stats_.rx_frames;
    if (state_ == BusState::kDown) state_ = BusState::kActive;
    return IoStatus::kOk;
  }
  return IoStatus::kWouldBlock;
}

void SocketCanBus::onErrorFrame(std::uint32_t id, const std::uint8_t* data) noexcept {
  // linux/can/error.h: the class is in can_id, details in data[].
  ++stats_.error_frames;
  if ((id & CAN_ERR_CRTL) != 0) {
    const std::uint8_t c = data[1];
    if ((c & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW)) != 0) ++stats_.rx_overflows;
    if ((c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0)
      state_ = BusState::kPassive;
    else if ((c & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0)
      state_ = BusState::kWarning;
    else if ((c & CAN_ERR_CRTL_ACTIVE) != 0)
      state_ = BusState::kActive;
  }
  if ((id & CAN_ERR_BUSOFF) != 0) {
    if (state_ != BusState::kBusOff) ++stats_.bus_off_events;
    state_ = BusState::kBusOff;
  }
  if ((id & CAN_ERR_RESTARTED) != 0) state_ = BusState::kActive;
}

}  // namespace walker::hal
