#pragma once
// A non-blocking IPv4 UDP socket: bound for receiving (walkerd), unbound for sending
// (walkersim, tools). Non-copyable: it owns the descriptor.
#include <optional>
#include <string>

#include "walker/hal/datagram_channel.hpp"

namespace walker::hal {

/// "a.b.c.d" to an address; nullopt when it is not a dotted IPv4 address.
std::optional<std::uint32_t> parseIpv4(const std::string& text);
/// "a.b.c.d:port".
std::optional<Endpoint> parseEndpoint(const std::string& text);
std::string toString(const Endpoint& e);

class UdpSocket final : public DatagramChannel {
 public:
  UdpSocket() = default;
  ~UdpSocket() override;
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  /// Binds to `local`. Returns "" or a message naming the endpoint ("127.0.0.1:47800: Address
  /// already in use").
  std::string bind(const Endpoint& local);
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
