#pragma once
// A non-blocking IPv4 UDP socket: bound for receiving (walkerd), unbound for sending
// (walkersim, tools). Non-copyable: it owns the descriptor.
//
// walkerd's receiver binds one socket per sender role on the same port (share_port), each
// connected to its sensor's address: the kernel delivers a datagram to the socket whose
// connection matches its source (a connected socket scores above an unbound one), so a flood
// from elsewhere never queues in front of a sensor's datagrams. SO_REUSEADDR, not
// SO_REUSEPORT: with REUSEPORT the kernel's choice within the group depends on the order the
// sockets were made (measured here, kernel 6.1 and later), with REUSEADDR it is the score.
#include <optional>
#include <string>

#include "walker/hal/datagram_channel.hpp"

namespace walker::hal {

/// "a.b.c.d" to an address; nullopt when it is not a dotted IPv4 address.
std::optional<std::uint32_t> parseIpv4(const std::string& text);
/// "a.b.c.d:port".
std::optional<Endpoint> parseEndpoint(const std::string& text);
std::string toString(const Endpoint& e);

struct UdpReceiveOptions {
  bool share_port = false;             // SO_REUSEADDR: other sockets of this daemon bind it too
  std::optional<Endpoint> connect_to;  // only this sender (port 0: any of its ports)
  std::size_t buffer_bytes = 0;        // SO_RCVBUF(FORCE); 0 = the kernel's default
  bool count_drops = false;            // SO_RXQ_OVFL: each datagram carries the drop count
};

class UdpSocket final : public DatagramChannel {
 public:
  UdpSocket() = default;
  ~UdpSocket() override;
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  /// Binds to `local`. Returns "" or a message naming the endpoint ("127.0.0.1:47800: Address
  /// already in use").
  std::string bind(const Endpoint& local);
  /// bind() with the options above (connect_to after the bind).
  std::string bind(const Endpoint& local, const UdpReceiveOptions& options);
  /// The datagram payload the receive buffer holds as the kernel granted it (SO_RCVBUF reads
  /// back twice that: the kernel's own bookkeeping is the other half). 0 when unknown.
  std::size_t receiveBufferBytes() const noexcept;
  /// An unbound socket for sending. Returns "" or the error.
  std::string openForSending();

  IoResult receive(std::span<std::uint8_t> into, ReceivedDatagram& meta) noexcept override;
  IoResult sendTo(std::span<const std::uint8_t> bytes, const Endpoint& to) noexcept;
  /// The bound endpoint (the port the kernel chose when binding port 0).
  Endpoint local() const noexcept;
  int fd() const noexcept { return fd_; }

 private:
  std::string create();
  int fd_ = -1;
};

}  // namespace walker::hal
