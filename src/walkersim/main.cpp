// walkersim: the plant and patient of the simulated walker in real time, behind the protocols
// the real devices speak (docs/walkersim.md): the chest IMU as a pseudo-terminal speaking
// WitMotion, the wheel drives behind a pseudo-terminal speaking SLCAN, and the IR speed and
// camera pose sensors as UDP datagrams. walkerd (or `walkerctl hal-check`) runs unchanged
// against it: point hal.imu.device and hal.can.device at the printed (or linked) names.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "drive_record.hpp"
#include "fault_schedule.hpp"
#include "walker/app/walker_config.hpp"
#include "walker/hal/clock.hpp"
#include "walker/hal/process_info.hpp"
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
  std::vector<std::string> faults;  // KIND@T[+D][=V], T from the start
  bool fault_stdin = false;         // also read such lines from stdin, T from their arrival
  std::string record;               // the drives' record: every WheelCommand received, as CSV
};

/// Fault lines from a non-blocking stdin, one complete line at a time.
class FaultLines {
 public:
  explicit FaultLines(bool enabled) : enabled_(enabled) {
    if (enabled_) ::fcntl(STDIN_FILENO, F_SETFL, ::fcntl(STDIN_FILENO, F_GETFL) | O_NONBLOCK);
  }
  /// The next complete line, or false.
  bool next(std::string& line) {
    if (!enabled_) return false;
    std::array<char, 256> buf{};
    for (;;) {
      const ssize_t n = ::read(STDIN_FILENO, buf.data(), buf.size());
      if (n <= 0) {
        if (n == 0) enabled_ = false;  // EOF: the runner is done with us
        break;
      }
      pending_.append(buf.data(), static_cast<std::size_t>(n));
    }
    const auto nl = pending_.find('\n');
    if (nl == std::string::npos) return false;
    line = pending_.substr(0, nl);
    pending_.erase(0, nl + 1);
    return true;
  }

 private:
  bool enabled_;
  std::string pending_;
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
            {"bad_checksums", s.imu_bad_checksums},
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
            {"drive_timeouts", s.drive_timeouts},
            {"silenced_frames", s.can_silenced_frames}}}};
}

/// A device's pseudo-terminal as a client will find it: given to walkersim.tty_group (0660, as a
/// USB adapter is) and linked where walkersim.*_link says. Returns "" or the error.
std::string makeDevice(walker::hal::PseudoTerminal& pty, std::optional<gid_t> group,
                       const std::string& link) {
  if (auto err = pty.open(); !err.empty()) return err;
  if (group)
    if (auto err = pty.setAccess(*group, 0660); !err.empty())
      return "walkersim.tty_group: " + err +
             (::geteuid() != 0 ? " (walkersim runs as a user that is not in the group: run it "
                                 "as root or as a member, or set walkersim.tty_group = \"\")"
                               : "");
  if (!link.empty()) return pty.link(link);
  return {};
}

/// "root:dialout 0660" of the slave, for the start-up lines.
std::string ownership(const walker::hal::PseudoTerminal& pty) {
  struct stat st {};
  if (::stat(pty.slavePath().c_str(), &st) != 0) return "?";
  char mode[8];
  std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
  return walker::hal::userName(st.st_uid) + ":" + walker::hal::groupName(st.st_gid) + " " + mode;
}

int run(const Options& o) {
  using namespace walker;
  const app::WalkerConfig cfg = app::loadConfig(o.config, o.overrides);
  // The command line first: a bad --fault is bad usage, whatever the key file says.
  std::vector<walkersim::FaultEvent> schedule;
  for (const auto& spec : o.faults)
    if (auto err = walkersim::parseFault(spec, 0, schedule); !err.empty())
      throw app::ConfigError("--fault: " + err);
  const auto auth = app::walkersimSigner(cfg.hal.udp, cfg.walkersim);
  const hal::Endpoint target =
      cfg.walkersim.udp_target.empty()
          ? app::udpEndpoint(cfg.hal.udp.bind, "hal.udp.bind")
          : app::udpEndpoint(cfg.walkersim.udp_target, "walkersim.udp_target");
  auto devices = std::make_unique<sim::DeviceSimulator>(cfg.sim, cfg.walkersim.devices, auth.get());

  const std::optional<gid_t> tty_group = app::walkersimTtyGroup(cfg.walkersim);
  // The IMU pty is held by pointer: an unplug fault closes it and makes a new one later.
  auto imu_pty = std::make_unique<hal::PseudoTerminal>();
  hal::PseudoTerminal can;
  hal::UdpSocket udp;
  for (const auto& [pty, link] :
       {std::pair{imu_pty.get(), cfg.walkersim.imu_link}, std::pair{&can, cfg.walkersim.can_link}})
    if (auto err = makeDevice(*pty, tty_group, link); !err.empty()) {
      std::cerr << "walkersim: " << err << "\n";
      return kExitFailure;
    }
  if (auto err = udp.openForSending(); !err.empty()) {
    std::cerr << "walkersim: " << err << "\n";
    return kExitFailure;
  }

  std::printf("walkersim: imu %s (WitMotion, %.0f Hz; %s)%s%s\n", imu_pty->slavePath().c_str(),
              cfg.sim.sensors.imu.rate_hz, ownership(*imu_pty).c_str(),
              cfg.walkersim.imu_link.empty() ? "" : " linked as ", cfg.walkersim.imu_link.c_str());
  std::printf("walkersim: can %s (SLCAN; %s)%s%s\n", can.slavePath().c_str(),
              ownership(can).c_str(), cfg.walkersim.can_link.empty() ? "" : " linked as ",
              cfg.walkersim.can_link.c_str());
  std::printf("walkersim: udp -> %s (IR speed %.0f Hz, camera pose %.0f Hz%s)\n",
              hal::toString(target).c_str(), cfg.sim.sensors.ir_rate_hz,
              cfg.sim.sensors.camera_rate_hz, auth ? ", HMAC-SHA256" : "");
  walkersim::DriveRecord record;
  if (auto err = record.open(o.record); !err.empty()) {
    std::cerr << "walkersim: " << err << "\n";
    return kExitFailure;
  }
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
  FaultLines fault_lines(o.fault_stdin);
  sim::WireFaults faults = devices->faults();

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
    // The fault schedule: due switches, in time order, each logged with the monotonic time
    // at which it took effect (the instant a test measures walkerd's reaction from).
    for (std::string line; fault_lines.next(line);)
      if (!line.empty())
        if (auto err = walkersim::parseFault(line, now - start, schedule); !err.empty())
          std::fprintf(stderr, "walkersim: %s\n", err.c_str());
    std::stable_sort(schedule.begin(), schedule.end(),
                     [](const auto& a, const auto& b) { return a.at_ns < b.at_ns; });
    while (!schedule.empty() && schedule.front().at_ns <= now - start) {
      const walkersim::FaultEvent e = schedule.front();
      schedule.erase(schedule.begin());
      if (e.kind == walkersim::FaultKind::kImuUnplug) {
        if (e.on) {
          imu_pty.reset();  // the client's reads fail; the link disappears with it
        } else {
          imu_pty = std::make_unique<hal::PseudoTerminal>();
          devices->discardImu();  // what the unplugged device had queued is gone
          if (auto err = makeDevice(*imu_pty, tty_group, cfg.walkersim.imu_link); !err.empty()) {
            std::cerr << "walkersim: replugging the IMU: " << err << "\n";
            rc = kExitFailure;
            g_stop = 1;
          }
        }
      } else {
        walkersim::applyFault(e, faults, *devices);
      }
      std::printf("walkersim: fault %s %s at %lld ns\n", e.spec.c_str(), e.on ? "on" : "off",
                  static_cast<long long>(clock.nowNs()));
      std::fflush(stdout);
    }
    // A client gone (closed, crashed, killed) takes its exclusive flag with it, as on a USB
    // adapter: the next walkerd, whatever its user, can open the device again.
    if (imu_pty) imu_pty->clearAbandonedExclusive(now);
    can.clearAbandonedExclusive(now);
    for (;;) {  // host → adapter
      const hal::IoResult r = can.read(from_host);
      if (!r.ok()) break;
      devices->writeCan(std::span<const std::uint8_t>(from_host).first(r.bytes));
    }
    record.add(clock.nowNs(), *devices);
    if ((imu_pty && !imu_pump.pump(*imu_pty)) || !can_pump.pump(can)) {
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
  auto stats = statsJson(*devices, elapsed, udp_sent, udp_errors, overruns);
  // Exclusive flags that clients left behind on the ptys and walkersim cleared (the IMU's since
  // its last replug).
  stats["imu"]["exclusive_releases"] = imu_pty ? imu_pty->exclusiveReleases() : 0;
  stats["can"]["exclusive_releases"] = can.exclusiveReleases();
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
  app.add_option("--fault", o.faults,
                 "inject KIND@T[+D][=V] at T s after the start, for D s (docs/walkersim.md)");
  app.add_option("--record", o.record,
                 "write every WheelCommand the drives receive (time, forces, enable) to this CSV");
  app.add_flag("--fault-stdin", o.fault_stdin,
               "also read KIND@T[+D][=V] lines from stdin, T counted from each line's arrival");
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
