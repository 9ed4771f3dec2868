// walkerctl hal-check: opens the devices of [hal] (or the in-process simulated walker with
// --sim) and runs walkerd's own control loop against them for a while with the supervisor held
// in IDLE — every input drained and decoded, the fall predictor and PSR running, zero force
// with the drives disabled and the heartbeat alive — then reports what every link saw. The
// test client of the HAL and walkersim; on a real walker, the first thing to run.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "walker/app/control_loop.hpp"
#include "walker/app/cycle_setup.hpp"
#include "walker/app/devices.hpp"
#include "walker/app/sim_session.hpp"
#include "walker/app/walker_config.hpp"
#include "walker/hal/drive_link.hpp"
#include "walker/hal/serial_port.hpp"
#include "walker/hal/sim_hal.hpp"
#include "walker/hal/slcan_bus.hpp"
#include "walker/hal/socketcan_bus.hpp"
#include "walker/hal/udp_socket.hpp"
#include "walker/hal/witmotion_imu.hpp"

namespace walker::ctl {

namespace {

struct Options {
  std::string config = "config/walkerd.toml";
  std::vector<std::string> overrides;
  double seconds = 10.0;
  bool sim = false;
  bool json = false;
};

/// Tracks the IMU's device time packets to count samples that never arrived. The device's clock
/// counts milliseconds since its midnight: each step is taken modulo a day, so a run across
/// midnight is measured as any other (it once read as "no time packets").
struct ImuLossMeter {
  static constexpr std::int64_t kMsPerDay = 86'400'000;
  const hal::WitMotionImu& imu;
  double rate_hz;
  std::int64_t last_ms = -1;    // the device time last observed; −1 before the first
  std::int64_t elapsed_ms = 0;  // device time since the first time-stamped sample
  std::uint64_t base = 0;
  void observe() {
    const std::int64_t now = imu.deviceTimeMs();
    if (now < 0 || imu.decoder().samples == 0) return;
    if (last_ms < 0) {
      base = imu.decoder().samples;
    } else {
      elapsed_ms += ((now - last_ms) % kMsPerDay + kMsPerDay) % kMsPerDay;
    }
    last_ms = now;
  }
  bool timed() const { return last_ms >= 0; }
  /// Samples the device sent between the first and the last time-stamped one that did not
  /// arrive (only when timed()).
  long lost() const {
    const auto expected = std::lround(static_cast<double>(elapsed_ms) * rate_hz / 1000.0);
    return expected - static_cast<long>(imu.decoder().samples - base);
  }
};

nlohmann::json report(const app::LoopCounters& s, const hal::WitMotionImu& imu,
                      const ImuLossMeter& meter, const hal::SpeedSource& udp,
                      const hal::DriveLink& drives, double seconds) {
  const auto& d = imu.decoder();
  const hal::UdpRoleStats u = udp.stats().total();
  nlohmann::json rejected;
  for (std::size_t i = 1; i < protocol::kDatagramErrorCount; ++i)
    rejected[protocol::toString(static_cast<protocol::DatagramError>(i))] = u.rejected[i];
  rejected["not_allowed"] = u.not_allowed;
  rejected["unknown_sender"] = u.unknown_sender;
  rejected["wrong_role"] = u.wrong_role;
  rejected["oversize"] = u.oversize;
  rejected["replayed"] = u.replayed;
  rejected["out_of_order"] = u.out_of_order;
  const auto& bus = drives.bus().stats();
  const auto& ds = drives.stats();
  return {{"seconds", seconds},
          {"loop",
           {{"cycles", s.cycles},
            {"late_cycles", s.overruns},
            {"skipped_deadlines", s.skipped_deadlines},
            {"max_lateness_ms", static_cast<double>(s.max_lateness_ns) * 1e-6},
            {"write_failures", s.write_failures}}},
          {"imu",
           {{"state", hal::toString(imu.state())},
            {"samples", d.samples},
            {"rate_hz", static_cast<double>(d.samples) / seconds},
            // null only when the IMU sends no 0x50 time packets: then nothing can be counted.
            {"time_packets", meter.timed()},
            {"lost", meter.timed() ? nlohmann::json(meter.lost()) : nlohmann::json()},
            {"gaps", d.gaps},
            {"frames", d.frames},
            {"checksum_errors", d.checksum_errors},
            {"resyncs", d.resyncs},
            {"skipped_bytes", d.skipped_bytes},
            {"incomplete_samples", d.incomplete_samples},
            {"ignored_frames", d.ignored_frames},
            {"max_per_cycle", s.max_imu_per_cycle},
            {"out_of_order", s.imu_out_of_order},
            {"disconnects", imu.link().disconnects}}},
          {"udp",
           {{"received", u.received},
            {"accepted", u.accepted},
            {"speed_updates", s.speed_updates},
            {"pose_updates", s.pose_updates},
            {"rejected", rejected}}},
          {"can",
           {{"bus_state", hal::toString(drives.bus().busState())},
            {"tx_frames", bus.tx_frames},
            {"tx_dropped", bus.tx_dropped},
            {"rx_frames", bus.rx_frames},
            {"error_frames", bus.error_frames},
            {"bus_off_events", bus.bus_off_events},
            {"malformed", bus.malformed},
            {"feedback", ds.feedback},
            {"status", ds.status},
            {"faults", ds.faults},
            {"bad_frames", ds.bad_frames},
            {"foreign_frames", ds.foreign_frames},
            {"drive_state", static_cast<int>(drives.report().status.state)}}}};
}

/// Runs `loop` (its cycle's supervisor held in IDLE) for o.seconds, then the report.
int check(const Options& o, app::ControlLoop& loop, double rate_hz, double imu_rate_hz) {
  const app::LoopDevices& devices = loop.devices();
  const hal::WitMotionImu& imu = devices.imu;
  const hal::SpeedSource& udp = devices.speed;
  const hal::DriveLink& drives = devices.drives;
  const hal::WheelBus* bus = &drives.bus();
  ImuLossMeter meter{imu, imu_rate_hz};
  const auto cycles = std::lround(o.seconds * rate_hz);
  for (long k = 0; k < cycles; ++k) {
    loop.runCycle(control::OperatorCommand::kNone);
    meter.observe();
  }
  const app::LoopCounters& stats = loop.counters();
  const auto j = report(stats, imu, meter, udp, drives, o.seconds);
  if (o.json) {
    std::cout << j.dump(2) << "\n";
  } else {
    const std::string lost = meter.timed() ? std::to_string(meter.lost())
                                           : "unknown (the IMU sends no 0x50 time packets)";
    std::printf("imu:  %s, %llu samples (%.1f Hz), lost %s, checksum errors %llu, resyncs %llu\n",
                j["imu"]["state"].get<std::string>().c_str(),
                static_cast<unsigned long long>(imu.decoder().samples),
                j["imu"]["rate_hz"].get<double>(), lost.c_str(),
                static_cast<unsigned long long>(imu.decoder().checksum_errors),
                static_cast<unsigned long long>(imu.decoder().resyncs));
    const hal::UdpRoleStats u = udp.stats().total();
    std::printf("udp:  %llu received, %llu accepted, %llu rejected\n",
                static_cast<unsigned long long>(u.received),
                static_cast<unsigned long long>(u.accepted),
                static_cast<unsigned long long>(u.rejectedTotal()));
    std::printf("can:  %s, %llu frames in, %llu out, %llu error frames\n",
                hal::toString(bus->busState()),
                static_cast<unsigned long long>(bus->stats().rx_frames),
                static_cast<unsigned long long>(bus->stats().tx_frames),
                static_cast<unsigned long long>(bus->stats().error_frames));
    std::printf("loop: %llu cycles, %llu late, max lateness %.2f ms\n",
                static_cast<unsigned long long>(stats.cycles),
                static_cast<unsigned long long>(stats.overruns),
                static_cast<double>(stats.max_lateness_ns) * 1e-6);
  }
  return kExitOk;
}

int runCheck(const Options& o) {
  const app::WalkerConfig cfg = app::loadConfig(o.config, o.overrides);
  app::CycleOptions co;
  co.hold_idle = true;         // nothing moves
  co.load_fall_model = false;  // a device check needs no fall model
  if (o.sim) {                 // the simulated walker's wires: from here on the same code runs
    app::SimSessionOptions so;
    so.cycle = co;
    so.start = control::Mode::kIdle;
    app::SimSession session(cfg, o.config, so);
    return check(o, session.loop(), cfg.loop.rate_hz, cfg.hal.imu.rate_hz);
  }
  app::Devices devices(cfg);
  for (const auto& w : devices.speed().warnings())
    std::fprintf(stderr, "walkerctl: warning: %s\n", w.c_str());
  cycle::ControlCycle cycle(app::makeCycleSetup(cfg, o.config, co));
  hal::MonotonicClock timer;
  app::ControlLoop loop(devices.loopDevices(), cycle, timer, app::LoopOptions{cfg.loop.rate_hz});
  return check(o, loop, cfg.loop.rate_hz, cfg.hal.imu.rate_hz);
}

}  // namespace

void addHalCheckCommand(CLI::App& app, Action& run) {
  auto o = std::make_shared<Options>();
  CLI::App* c = app.add_subcommand(
      "hal-check", "run the device half of the control loop against [hal] (or --sim) and report");
  c->add_option("--config", o->config, "configuration file")->capture_default_str();
  c->add_option("--set", o->overrides, "override a key: --set hal.imu.device=\"/dev/ttyUSB1\"");
  c->add_option("--seconds", o->seconds, "how long to run")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  c->add_flag("--sim", o->sim, "the in-process simulated walker instead of the devices");
  c->add_flag("--json", o->json, "print the report as JSON");
  c->callback([o, &run] {
    run = [o] {
      try {
        return runCheck(*o);
      } catch (const app::ConfigError& e) {
        std::cerr << "walkerctl: " << e.what() << "\n";
        return kExitUsage;
      } catch (const app::DeviceError& e) {
        std::cerr << "walkerctl: " << e.what() << "\n";
        return kExitFailure;
      }
    };
  });
}

}  // namespace walker::ctl
