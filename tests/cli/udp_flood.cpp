// udp-flood: a datagram flood at a paced rate, for the availability figures of issue 22
// (tools/udp_flood_figures.py). Python's sendto tops out near 60 000/s here; this sends in
// sendmmsg() bursts every millisecond, from a chosen source address (any 127.x.y.z is local on
// loopback, so "another sender" needs no second machine). A test tool: not installed.
//
//   udp-flood --to 127.0.0.1:47800 --from 127.0.0.2 --rate 200000 --seconds 60 --kind bad-hmac
//
// Kinds: bad-hmac (well-formed pose datagrams signed with a random key: the camera's format from
// an attacker without its key), unauthenticated (no HMAC trailer). Prints one JSON line: sent,
// failed (the sender's own buffer full), seconds, rate.
#include <netinet/in.h>
#include <sys/socket.h>
#include <time.h>

#include <CLI/CLI.hpp>
#include <array>
#include <cstdio>
#include <string>
#include <vector>

#include "walker/hal/hmac_sha256.hpp"
#include "walker/hal/udp_socket.hpp"
#include "walker/protocol/speed_datagram.hpp"

namespace {

using namespace walker;

double monotonicS() {
  timespec t{};
  ::clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_nsec) * 1e-9;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"udp-flood: paced datagram flood (issue 22's availability figures)"};
  std::string to_text, from_text = "127.0.0.2", kind = "bad-hmac";
  double rate = 50000.0, seconds = 10.0;
  app.add_option("--to", to_text, "ADDRESS:PORT")->required();
  app.add_option("--from", from_text, "source address (bound, any port)");
  app.add_option("--rate", rate, "datagrams per second")->check(CLI::PositiveNumber);
  app.add_option("--seconds", seconds, "how long")->check(CLI::PositiveNumber);
  app.add_option("--kind", kind, "bad-hmac | unauthenticated")
      ->check(CLI::IsMember({"bad-hmac", "unauthenticated"}));
  CLI11_PARSE(app, argc, argv);
  const auto to = hal::parseEndpoint(to_text);
  const auto from = hal::parseIpv4(from_text);
  if (!to || !from) {
    std::fprintf(stderr, "udp-flood: --to must be ADDRESS:PORT and --from an IPv4 address\n");
    return 2;
  }
  hal::UdpSocket s;
  if (const auto e = s.bind({*from, 0}); !e.empty()) {
    std::fprintf(stderr, "udp-flood: --from %s: %s\n", from_text.c_str(), e.c_str());
    return 1;
  }
  const hal::HmacSha256 wrong(hal::randomHmacKey());
  protocol::SpeedDatagram d;
  d.type = protocol::DatagramType::kRobotPose;
  d.sequence = 1;
  std::vector<std::uint8_t> bytes(protocol::kDatagramMaxSize);
  bytes.resize(protocol::encodeDatagram(d, kind == "bad-hmac" ? &wrong : nullptr, bytes));

  sockaddr_in peer{};
  peer.sin_family = AF_INET;
  peer.sin_addr.s_addr = htonl(to->address);
  peer.sin_port = htons(to->port);
  constexpr std::size_t kBurst = 256;
  std::array<iovec, kBurst> iov{};
  std::array<mmsghdr, kBurst> msgs{};
  for (std::size_t i = 0; i < kBurst; ++i) {
    iov[i] = {bytes.data(), bytes.size()};
    msgs[i].msg_hdr.msg_name = &peer;
    msgs[i].msg_hdr.msg_namelen = sizeof peer;
    msgs[i].msg_hdr.msg_iov = &iov[i];
    msgs[i].msg_hdr.msg_iovlen = 1;
  }
  std::uint64_t sent = 0, failed = 0;
  const double t0 = monotonicS();
  for (double now = t0; now - t0 < seconds; now = monotonicS()) {
    const auto due = static_cast<std::uint64_t>((now - t0) * rate);
    while (sent + failed < due) {
      const auto n = static_cast<unsigned>(std::min<std::uint64_t>(kBurst, due - sent - failed));
      const int r = ::sendmmsg(s.fd(), msgs.data(), n, MSG_DONTWAIT);
      if (r <= 0) {
        ++failed;  // the sender's own queue is full: this one is not sent, the next may be
        continue;
      }
      sent += static_cast<std::uint64_t>(r);
    }
    const timespec tick{0, 1'000'000};
    ::nanosleep(&tick, nullptr);
  }
  const double elapsed = monotonicS() - t0;
  std::printf("{\"sent\": %llu, \"failed\": %llu, \"seconds\": %.3f, \"rate\": %.1f}\n",
              static_cast<unsigned long long>(sent), static_cast<unsigned long long>(failed),
              elapsed, static_cast<double>(sent) / elapsed);
  return 0;
}
