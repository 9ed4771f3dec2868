// walkersim: the plant and patient of the simulated walker in real time, behind the protocols
// the real devices speak (docs/walkersim.md): the chest IMU as a pseudo-terminal speaking
// WitMotion, the wheel drives behind a pseudo-terminal speaking SLCAN, and the IR speed and
// camera pose sensors as UDP datagrams. walkerd (or `walkerctl hal-check`) runs unchanged
// against it: point hal.imu.device and hal.can.device at the printed (or linked) names.
#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "walker/app/walker_config.hpp"
#include "walker/hal/clock.hpp"
#include "walker/hal/pseudo_terminal.hpp"
#include "walker/hal/udp_socket.hpp"
#include "walker/sim/device_simulator.hpp"
#include "wire_pump.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void onSignal(int) {
  g_stop = 1;
}

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;

struct Options {
  std::string config = "config/walkerd.toml";
  std::vector<std::string> overrides;
  double seconds = 0.0;  // 0: until SIGINT / SIGTERM
  bool json = false;
};

nlohmann::json statsJson(const walker::sim::DeviceSimulator& d, double elapsed_s,
                         std::uint64_t udp_sent, std::uint64_t udp_send_errors, long overruns) {
  const auto& s = d.stats();
  return {{"elapsed_s", elapsed_s},
          {"simulated_s", d.walker().nowS()},
          {"overruns", overruns},
          {"imu",
           {{"samples", s.imu_samples},
            {"dropped", s.imu_dropped},
            {"garbage_bursts", s.imu_garbage_bursts},
            {"garbage_bytes", s.imu_garbage_bytes},
            {"stalls", s.imu_stalls},
            {"overflow_bytes", s.imu_overflow_bytes}}},
          {"udp",
           {{"datagrams", s.udp_datagrams},
            {"sent", udp_sent},
            {"send_errors", udp_send_errors},
            {"lost", s.udp_lost},
            {"duplicated", s.udp_duplicated},
            {"reordered", s.udp_reordered},
            {"overflow", s.udp_overflow}}},
          {"can",
           {{"rx_frames", s.can_rx_frames},
            {"tx_frames", s.can_tx_frames},
            {"error_replies", s.can_error_replies},
            {"refused", s.can_refused},
            {"malformed", s.can_malformed},
            {"overflow_bytes", s.can_overflow_bytes},
            {"commands", s.commands},
            {"heartbeats", s.heartbeats},
            {"drive_timeouts", s.drive_timeouts}}}};
}

int run(const Options& o) {
  using namespace walker;
  const app::WalkerConfig cfg = app::loadConfig(o.config, o.overrides);
  const auto auth = app::walkersimSigner(cfg.hal.udp, cfg.walkersim);
  const hal::Endpoint target =
      cfg.walkersim.udp_target.empty()
          ? app::udpEndpoint(cfg.hal.udp.bind, "hal.udp.bind")
          : app::udpEndpoint(cfg.walkersim.udp_target, "walkersim.udp_target");
  auto devices = std::make_unique<sim::DeviceSimulator>(cfg.sim, cfg.walkersim.devices, auth.get());

  hal::PseudoTerminal imu, can;
  hal::UdpSocket udp;
  for (auto* e : {&imu, &can})
    if (auto err = e->open(); !err.empty()) {
      std::cerr << "walkersim: " << err << "\n";
      return kExitFailure;
    }
  if (auto err = udp.openForSending(); !err.empty()) {
    std::cerr << "walkersim: " << err << "\n";
    return kExitFailure;
  }
  for (const auto& [pty, link] :
       {std::pair{&imu, cfg.walkersim.imu_link}, std::pair{&can, cfg.walkersim.can_link}})
    if (!link.empty())
      if (auto err = pty->link(link); !err.empty()) {
        std::cerr << "walkersim: " << err << "\n";
        return kExitFailure;
      }

  std::printf("walkersim: imu %s (WitMotion, %.0f Hz)%s%s\n", imu.slavePath().c_str(),
              cfg.sim.sensors.imu.rate_hz, cfg.walkersim.imu_link.empty() ? "" : " linked as ",
              cfg.walkersim.imu_link.c_str());
  std::printf("walkersim: can %s (SLCAN)%s%s\n", can.slavePath().c_str(),
              cfg.walkersim.can_link.empty() ? "" : " linked as ", cfg.walkersim.can_link.c_str());
  std::printf("walkersim: udp -> %s (IR speed %.0f Hz, camera pose %.0f Hz%s)\n",
              hal::toString(target).c_str(), cfg.sim.sensors.ir_rate_hz,
              cfg.sim.sensors.camera_rate_hz, auth ? ", HMAC-SHA256" : "");
  std::printf("walkersim: running%s\n", o.seconds > 0 ? "" : " (Ctrl-C to stop)");
  std::fflush(stdout);

  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  std::signal(SIGPIPE, SIG_IGN);

  walkersim::WirePump imu_pump([&](std::span<std::uint8_t> b) { return devices->readImu(b); });
  walkersim::WirePump can_pump([&](std::span<std::uint8_t> b) { return devices->readCan(b); });
  std::array<std::uint8_t, protocol::kDatagramMaxSize> datagram{};
  std::array<std::uint8_t, 1024> from_host{};
  std::uint64_t udp_sent = 0, udp_errors = 0;
  long overruns = 0;

  // 1 ms ticks on absolute deadlines: the simulation follows the monotonic clock, and every
  // sample is on its wire within a millisecond of its simulated time.
  hal::MonotonicClock clock;
  constexpr std::int64_t kTick = 1'000'000;
  const std::int64_t start = clock.nowNs();
  std::int64_t deadline = start;
  const auto end = static_cast<std::int64_t>(o.seconds * 1e9);
  int rc = kExitOk;
  while (g_stop == 0 && (o.seconds <= 0 || deadline - start < end)) {
    deadline += kTick;
    clock.sleepUntil(deadline);
    const std::int64_t now = clock.nowNs();
    if (now - deadline > 100 * kTick) {  // the machine stalled us: do not replay the backlog
      ++overruns;
      deadline = now;
    }
    if (!devices->advanceTo(now - start)) {
      std::cerr << "walkersim: simulation stopped: " << devices->walker().error() << "\n";
      rc = kExitFailure;
      break;
    }
    for (;;) {  // host → adapter
      const hal::IoResult r = can.read(from_host);
      if (!r.ok()) break;
      devices->writeCan(std::span<const std::uint8_t>(from_host).first(r.bytes));
    }
    if (!imu_pump.pump(imu) || !can_pump.pump(can)) {
      std::cerr << "walkersim: pseudo-terminal write failed\n";
      rc = kExitFailure;
      break;
    }
    while (const std::size_t n = devices->takeDatagram(datagram)) {
      if (udp.sendTo(std::span<const std::uint8_t>(datagram).first(n), target).ok())
        ++udp_sent;
      else
        ++udp_errors;
    }
  }
  const double elapsed = static_cast<double>(clock.nowNs() - start) * 1e-9;
  const auto stats = statsJson(*devices, elapsed, udp_sent, udp_errors, overruns);
  if (o.json)
    std::printf("%s\n", stats.dump(2).c_str());
  else
    std::printf("walkersim: stopped after %.1f s: %s\n", elapsed, stats.dump().c_str());
  return rc;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"walkersim — the simulated walker behind the real wire protocols"};
  Options o;
  app.add_option("--config", o.config, "configuration file")->capture_default_str();
  app.add_option("--set", o.overrides,
                 "override a key: --set walkersim.faults.imu_drop_probability=0.01");
  app.add_option("--seconds", o.seconds, "stop after this long (0: at SIGINT/SIGTERM)")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--json", o.json, "print the final counters as JSON");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kExitOk : kExitUsage;
  }
  try {
    return run(o);
  } catch (const walker::app::ConfigError& e) {
    std::cerr << "walkersim: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::invalid_argument& e) {  // simulator parameters that do not fit together
    std::cerr << "walkersim: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "walkersim: " << e.what() << "\n";
    return kExitFailure;
  }
}
