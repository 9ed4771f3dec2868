#include "walker/hal/udp_socket.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>

namespace walker::hal {

namespace {

sockaddr_in toSockaddr(const Endpoint& e) noexcept {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(e.address);
  a.sin_port = htons(e.port);
  return a;
}

}  // namespace

std::optional<std::uint32_t> parseIpv4(const std::string& text) {
  in_addr a{};
  if (::inet_pton(AF_INET, text.c_str(), &a) != 1) return std::nullopt;
  return ntohl(a.s_addr);
}

std::optional<Endpoint> parseEndpoint(const std::string& text) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos) return std::nullopt;
  const auto address = parseIpv4(text.substr(0, colon));
  const std::string port = text.substr(colon + 1);
  if (!address || port.empty() || port.size() > 5 ||
      port.find_first_not_of("0123456789") != std::string::npos)
    return std::nullopt;
  const unsigned long p = std::stoul(port);
  if (p > 65535) return std::nullopt;
  return Endpoint{*address, static_cast<std::uint16_t>(p)};
}

std::string toString(const Endpoint& e) {
  in_addr a{};
  a.s_addr = htonl(e.address);
  char text[INET_ADDRSTRLEN] = {};
  ::inet_ntop(AF_INET, &a, text, sizeof text);
  return std::string(text) + ":" + std::to_string(e.port);
}

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) ::close(fd_);
}

std::string UdpSocket::create() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) return describeErrno("socket(AF_INET, SOCK_DGRAM)", errno);
  return {};
}

std::string UdpSocket::bind(const Endpoint& local) {
  if (auto e = create(); !e.empty()) return e;
  const sockaddr_in a = toSockaddr(local);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    const int e = errno;
    ::close(fd_);
    fd_ = -1;
    return describeErrno(toString(local), e);
  }
  return {};
}

std::string UdpSocket::bind(const Endpoint& local, const UdpReceiveOptions& o) {
  if (auto e = create(); !e.empty()) return e;
  const int one = 1;
  auto fail = [&](const std::string& what) {
    const int e = errno;
    ::close(fd_);
    fd_ = -1;
    return describeErrno(what, e);
  };
  if (o.share_port && ::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) != 0)
    return fail("setsockopt(SO_REUSEADDR)");
  if (o.count_drops && ::setsockopt(fd_, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one) != 0)
    return fail("setsockopt(SO_RXQ_OVFL)");
  if (o.buffer_bytes > 0) {
    // FORCE passes net.core.rmem_max with CAP_NET_ADMIN; without it the plain call is clamped
    // there (the caller compares receiveBufferBytes() with what it asked for).
    const int want = static_cast<int>(std::min<std::size_t>(o.buffer_bytes, 1U << 30));
    if (::setsockopt(fd_, SOL_SOCKET, SO_RCVBUFFORCE, &want, sizeof want) != 0 &&
        ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &want, sizeof want) != 0)
      return fail("setsockopt(SO_RCVBUF)");
  }
  const sockaddr_in a = toSockaddr(local);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0)
    return fail(toString(local));
  if (o.connect_to) {
    const sockaddr_in peer = toSockaddr(*o.connect_to);
    if (::connect(fd_, reinterpret_cast<const sockaddr*>(&peer), sizeof peer) != 0)
      return fail("connect(" + toString(*o.connect_to) + ")");
  }
  return {};
}

std::size_t UdpSocket::receiveBufferBytes() const noexcept {
  int got = 0;
  socklen_t len = sizeof got;
  if (fd_ < 0 || ::getsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &got, &len) != 0 || got < 0) return 0;
  return static_cast<std::size_t>(got) / 2;
}

std::string UdpSocket::openForSending() {
  return create();
}

IoResult UdpSocket::receive(std::span<std::uint8_t> into, ReceivedDatagram& meta) noexcept {
  if (fd_ < 0) return IoResult::closed();
  sockaddr_in from{};
  socklen_t len = sizeof from;
  // MSG_TRUNC: the return value is the datagram's real size, so an oversized one is known.
  const ssize_t n = ::recvfrom(fd_, into.data(), into.size(), MSG_DONTWAIT | MSG_TRUNC,
                               reinterpret_cast<sockaddr*>(&from), &len);
  if (n < 0) {
    if (errno == EAGAIN || errno == EINTR) return IoResult::wouldBlock();
    return IoResult::failed(errno);
  }
  meta.from = {ntohl(from.sin_addr.s_addr), ntohs(from.sin_port)};
  meta.truncated = static_cast<std::size_t>(n) > into.size();
  return IoResult::done(meta.truncated ? into.size() : static_cast<std::size_t>(n));
}

IoResult UdpSocket::sendTo(std::span<const std::uint8_t> bytes, const Endpoint& to) noexcept {
  if (fd_ < 0) return IoResult::closed();
  const sockaddr_in a = toSockaddr(to);
  const ssize_t n = ::sendto(fd_, bytes.data(), bytes.size(), MSG_DONTWAIT,
                             reinterpret_cast<const sockaddr*>(&a), sizeof a);
  if (n < 0) {
    if (errno == EAGAIN || errno == EINTR) return IoResult::wouldBlock();
    return IoResult::failed(errno);
  }
  return IoResult::done(static_cast<std::size_t>(n));
}

Endpoint UdpSocket::local() const noexcept {
  sockaddr_in a{};
  socklen_t len = sizeof a;
  if (fd_ < 0 || ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len) != 0) return {};
  return {ntohl(a.sin_addr.s_addr), ntohs(a.sin_port)};
}

}  // namespace walker::hal
