#include "daemon.hpp"

#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <memory>
#include <thread>
#include <utility>

#include <spdlog/spdlog.h>

#include "command_handler.hpp"
#include "daemon_settings.hpp"
#include "housekeeping.hpp"
#include "loop_runner.hpp"
#include "walker/app/cycle_setup.hpp"
#include "walker/app/devices.hpp"
#include "walker/app/fall_model_file.hpp"
#include "walker/app/ilc_store.hpp"
#include "walker/app/logging.hpp"
#include "walker/app/psr_reestimator.hpp"
#include "walker/app/recorded_trials.hpp"
#include "walker/app/recording_folder.hpp"
#include "walker/app/recording_metadata.hpp"
#include "walker/app/sim_session.hpp"
#include "walker/hal/instance_lock.hpp"
#include "walker/hal/process_info.hpp"
#include "walker/hal/realtime.hpp"
#include "walker/hal/service_notifier.hpp"
#include "walker/hal/thread_start.hpp"

#ifndef WALKERD_VERSION
#define WALKERD_VERSION "unknown"
#endif

namespace walker::daemon {

namespace {

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;

/// An error that ends the start with exit code 1 (devices, sockets, locks).
struct StartError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// The signals the main thread waits for; blocked everywhere else (threads inherit the mask).
sigset_t controlSignals() {
  sigset_t s;
  sigemptyset(&s);
  sigaddset(&s, SIGTERM);
  sigaddset(&s, SIGINT);
  sigaddset(&s, SIGHUP);
  return s;
}

/// Waits for the loop to finish; SIGTERM/SIGINT stop it, SIGHUP reloads.
void waitForTheLoop(Channels& ch, const std::function<void()>& reload) {
  const sigset_t set = controlSignals();
  const timespec poll{0, 50'000'000};
  while (!ch.finished.load()) {
    const int sig = sigtimedwait(&set, nullptr, &poll);
    if (sig == SIGTERM || sig == SIGINT) {
      if (!ch.stop.exchange(true))
        spdlog::info("{}: stopping the walker, then exiting",
                     sig == SIGTERM ? "SIGTERM" : "SIGINT");
    } else if (sig == SIGHUP) {
      reload();
    }
  }
}

void printSummary(const std::vector<app::SessionEvent>& events, const LoopRunner& runner,
                  const app::LoopCounters& c, const sim::RunSummary* truth, double rate_hz) {
  const auto us = [](std::int64_t ns) { return static_cast<double>(ns) * 1e-3; };
  std::printf("walkerd: session summary (%s)\n", truth != nullptr ? "simulated walker" : "walker");
  std::printf("  events:\n");
  for (const auto& e : events)
    std::printf("  %s\n", app::describe(e).c_str());
  if (truth != nullptr) {
    const sim::RunSummary& s = *truth;
    if (s.event.kind != sim::IncoordinationKind::kNone) {
      std::printf("  incoordination: %s at %.2f s (the simulator's truth)\n",
                  sim::toString(s.event.kind), s.event.onset_s);
      for (const auto& e : events)
        if (e.kind == app::SessionEvent::Kind::kTransition &&
            e.transition.to == control::Mode::kFallGuard) {
          std::printf(
              "  fall predicted %.2f s after it: the walker followed the patient, then stopped "
              "with him\n",
              e.t_s - s.event.onset_s);
          break;
        }
    }
    if (s.fall.fell)
      std::printf("  patient: FELL - balance lost at %.2f s, impact at %.2f s\n", s.fall.onset_s,
                  s.fall.impact_s);
    else
      std::printf("  patient: did not fall (largest distance from the support point %.3f m)\n",
                  s.max_displacement_m);
    std::printf("  tracking in TRACK after %.0f s: RMS position error %.4f m (max %.4f m)\n",
                s.settle_s, s.rms_position_error_m, s.max_position_error_m);
    std::printf("  forces: max |f| %.1f N, max |df/dt| %.0f N/s\n", s.max_force_n,
                s.max_force_rate_nps);
  }
  const util::LatencyHistogram& l = runner.lateness();
  const util::LatencyHistogram& k = runner.compute();
  std::printf(
      "  loop: %llu cycles at %.0f Hz, %llu overruns, %llu deadlines skipped; longest cycle "
      "%.1f us (cycle %llu)\n",
      static_cast<unsigned long long>(c.cycles), rate_hz,
      static_cast<unsigned long long>(c.overruns),
      static_cast<unsigned long long>(c.skipped_deadlines), us(c.max_compute_ns),
      static_cast<unsigned long long>(c.max_compute_cycle));
  std::printf("  IMU: %llu samples drained by the loop\n",
              static_cast<unsigned long long>(c.imu_samples));
  if (l.count() > 0)
    std::printf(
        "  timing: wake-up lateness p50 %.1f / p99 %.1f / max %.1f us; compute p50 %.1f / "
        "p99 %.1f / max %.1f us\n",
        us(l.percentile(50)), us(l.percentile(99)), us(l.max()), us(k.percentile(50)),
        us(k.percentile(99)), us(k.max()));
  std::fflush(stdout);
}

/// What both kinds of run share once their loop exists.
struct Run {
  Channels ch;
  hal::ServiceNotifier notifier = hal::ServiceNotifier::fromEnvironment();  // housekeeping's
  // The main thread's own, for RELOADING=1 / READY=1 around a SIGHUP: a notifier is one thread's
  // (its message buffer and counters are not shared), and housekeeping's is busy with WATCHDOG=1.
  hal::ServiceNotifier reload_notifier = hal::ServiceNotifier::fromEnvironment();
  std::unique_ptr<app::ControlServer> server;
  std::unique_ptr<CommandHandler> handler;
  std::unique_ptr<MetricsExporter> metrics;
};

/// The loop's thread, joined however its run is left. A start error after the loop began (the
/// control socket, a thread that cannot be made) unwinds through here: the loop is asked to stop,
/// as on SIGTERM (it brings the walker to rest), and joined. A std::thread destroyed while still
/// joinable calls std::terminate instead — which is how one refused system call ended every
/// start under walkerd.service in "terminate called without an active exception" (issue 20).
class LoopThread {
 public:
  template <class Body>
  LoopThread(Channels& ch, Body body) : ch_(ch) {
    thread_ = hal::startThread("the control loop's thread", [this, body = std::move(body)] {
      try {
        body();
      } catch (const std::exception& e) {  // nothing in the loop throws; if it did, say what
        error_ = e.what();
      }
      ch_.finished.store(true);
    });
  }
  ~LoopThread() {
    if (!thread_.joinable()) return;
    ch_.stop.store(true);
    thread_.join();
  }
  LoopThread(const LoopThread&) = delete;
  LoopThread& operator=(const LoopThread&) = delete;

  /// Waits for the loop to end; throws what escaped it, if anything did.
  void join() {
    if (thread_.joinable()) thread_.join();
    if (!error_.empty()) throw StartError("the control loop stopped: " + error_);
  }

 private:
  Channels& ch_;
  std::thread thread_;
  std::string error_;  // written by the thread before it ends, read after join()
};

/// Creates `folder` (and its parents) when missing; an error names the key it comes from.
void makeFolder(const std::filesystem::path& folder, const char* key) {
  if (folder.empty()) return;
  std::error_code ec;
  std::filesystem::create_directories(folder, ec);
  if (ec)
    throw StartError(std::string(key) + ": " +
                     hal::describeErrno(folder.string() + ": mkdir", ec.value()));
}

/// The Prometheus textfile's writer (daemon.metrics; docs/metrics.md), unless it is off.
void makeMetricsExporter(Run& run, const DaemonSettings& s, const app::WalkerConfig& c,
                         DaemonInfo& info) {
  if (s.metrics_dir.empty()) return;
  MetricsExporterOptions mo;
  mo.dir = s.metrics_dir;
  mo.interval_s = s.metrics_interval_s;
  mo.version = WALKERD_VERSION;
  const app::SupervisorConfig& sc = c.supervisor;
  mo.input_timeout_s = {sc.imu_timeout_s, sc.speed_timeout_s, sc.pose_timeout_s,
                        sc.drive_timeout_s};
  run.metrics = std::make_unique<MetricsExporter>(
      run.ch, mo, [](const std::string& m) { spdlog::warn("{}", m); },
      [](const std::string& m) { spdlog::info("{}", m); });
  info.metrics_file = run.metrics->file();
}

void startControlServer(Run& run, const DaemonSettings& s, DaemonInfo info) {
  if (s.control_socket.empty()) return;
  info.fault_injection = s.fault_injection;
  if (s.fault_injection)
    spdlog::warn(
        "daemon.fault_injection = true: walkerctl inject may fail the QP or overrun the "
        "loop (testing only)");
  // Under systemd the unit's RuntimeDirectory makes the default folder (/run/walkerd); started by
  // hand, walkerd makes it itself, as it does daemon.lock_dir.
  makeFolder(std::filesystem::path(s.control_socket).parent_path(), "daemon.control_socket");
  run.handler = std::make_unique<CommandHandler>(run.ch, std::move(info));
  app::ControlServerOptions so;
  so.path = s.control_socket;
  so.group = s.control_group;
  std::string missing;
  if (!so.group.empty() && !hal::lookupGroup(so.group, missing)) {
    // Fails closed: without the group only root and walkerd's own user may move the walker.
    spdlog::warn("control socket: {}; moving commands are for root and uid {} only", missing,
                 static_cast<long>(getuid()));
    so.group.clear();
  }
  run.server = std::make_unique<app::ControlServer>(
      so, *run.handler, [](const std::string& m) { spdlog::warn("control socket: {}", m); });
  // Before start(): the server's thread answers `status` with its counters from its first
  // request on, and a pointer set after the thread began would be a data race (ThreadSanitizer
  // caught it: `make tsan`, cli.walkerd_threads). Its counters are readable from construction.
  run.handler->setServer(run.server.get());
  if (auto e = run.server->start(); !e.empty()) throw StartError("control socket: " + e);
  spdlog::info("control socket {}", s.control_socket);
}

/// Saves what active training learned (the housekeeping thread, after the loop's kLearned).
std::function<void()> learningSaver(const app::WalkerConfig& c, cycle::ControlCycle& cycle) {
  if (c.active.learning_file.empty()) return {};
  const control::ActiveTrainingParams p = cycle.ilc().params();
  const app::LearningIdentity id =
      app::learningIdentity(cycle.prescription(), p.samples, p.period_s);
  return [file = c.active.learning_file, id, &cycle] {
    // The loop wrote this learning before it announced it and touches it again only at the end
    // of the next repetition, seconds later.
    try {
      app::saveLearning(file, cycle.ilc().learning(), id);
      spdlog::info("learning saved to {}", file);
    } catch (const std::exception& e) {
      spdlog::error("learning not saved: {}", e.what());
    }
  };
}

int runSimulated(const app::WalkerConfig& loaded, const DaemonOptions& o, const DaemonSettings& s) {
  Run run;
  app::WalkerConfig cfg = loaded;
  const std::optional<app::RecordedCase> played = app::applyPlayback(cfg);
  if (played)
    spdlog::info("sim.playback: {} {} R{:02} ({}) as the chest IMU after {} s of walking",
                 played->subject, played->activity, played->trial,
                 played->fall ? "a fall" : "an activity", cfg.playback.walk_s);
  app::SimSessionOptions so;
  so.cycle = s.cycle;
  so.start = s.auto_start;
  so.telemetry_file = s.telemetry_file;
  so.playback = played ? &*played : nullptr;
  app::SimSession session(cfg, o.config, so);
  DaemonInfo info;
  info.version = WALKERD_VERSION;
  info.config = o.config;
  info.telemetry_file = s.telemetry_file;
  info.sim = true;
  info.pid = static_cast<long>(getpid());
  info.recording = session.telemetry();
  info.patient_id = cfg.daemon.recording.patient_id.empty() && played
                        ? played->subject
                        : cfg.daemon.recording.patient_id;
  makeMetricsExporter(run, s, cfg, info);
  startControlServer(run, s, info);
  Housekeeping house(run.ch, {nullptr, nullptr, &run.notifier, learningSaver(cfg, session.cycle()),
                              run.metrics.get()});
  house.start();

  LoopRunner runner(run.ch, session.cycle(), cfg.loop.rate_hz,
                    static_cast<std::uint64_t>(std::llround(o.duration_s * cfg.loop.rate_hz)),
                    s.stop_limit_s);
  bool failed = false;
  LoopThread loop(run.ch, [&] {
    hal::MonotonicClock pace;
    const std::int64_t t0 = pace.nowNs();
    const auto period = std::llround(1e9 / cfg.loop.rate_hz);
    for (std::int64_t k = 1; !runner.done(); ++k) {
      const control::OperatorCommand cmd = runner.before(session.loop());
      if (!session.step(cmd)) {
        failed = true;
        break;
      }
      runner.after(session.output(), session.loop(), false);
      if (!o.fast) pace.sleepUntil(t0 + k * period);  // simulated time = real time
    }
  });
  waitForTheLoop(run.ch, [] { spdlog::warn("SIGHUP: a simulated run does not reload"); });
  loop.join();
  house.stop();
  if (run.server) run.server->stop();
  session.finish();
  run.notifier.stopping();
  const sim::RunSummary truth = session.summary();
  printSummary(house.events(), runner, session.loop().counters(), &truth, cfg.loop.rate_hz);
  if (failed) {
    std::cerr << "walkerd: simulation stopped: " << truth.error << "\n";
    return kExitFailure;
  }
  return kExitOk;
}

/// daemon.flight_recorder's ring, or none (one warning) when its file cannot be made: the
/// walker runs without the crash record rather than not at all.
std::unique_ptr<app::FlightRecorder> openFlightRecorder(const app::WalkerConfig& cfg) {
  if (cfg.daemon.flight_recorder.empty()) return nullptr;
  const auto slots =
      static_cast<std::size_t>(std::llround(cfg.daemon.flight_recorder_s * cfg.loop.rate_hz));
  try {
    auto r = std::make_unique<app::FlightRecorder>(cfg.daemon.flight_recorder, slots,
                                                   cfg.daemon.flight_recorder_copy);
    spdlog::info("flight recorder {}: the last {} records ({} s)", r->path(), r->slots(),
                 cfg.daemon.flight_recorder_s);
    return r;
  } catch (const std::exception& e) {
    spdlog::warn("daemon.flight_recorder: {}; running without the crash record", e.what());
    return nullptr;
  }
}

/// The walker's recording: daemon.telemetry_file (or --telemetry) when it names a file, else
/// MCAP files in daemon.recording.dir, rotated and under its quota; none when both are "". A
/// folder that cannot be used is one warning, and the walker runs without recording.
std::unique_ptr<app::TelemetryFileWriter> openRecording(const app::WalkerConfig& cfg,
                                                        const DaemonOptions& o,
                                                        const DaemonSettings& s) {
  auto metadata = [&cfg, &o] {
    return app::recordingMetadata(cfg, {"devices", o.config, nullptr});
  };
  if (!s.telemetry_file.empty()) {
    app::TelemetryFileOptions to;
    to.metadata = metadata();
    return app::openTelemetryFile(s.telemetry_file, std::move(to));
  }
  const app::RecordingConfig& r = cfg.daemon.recording;
  if (r.dir.empty()) return nullptr;
  app::RecordingFolderOptions fo;
  fo.dir = r.dir;
  fo.max_file_bytes = static_cast<std::uint64_t>(r.max_file_mib) << 20;
  fo.max_file_s = r.max_file_s;
  fo.quota_bytes = static_cast<std::uint64_t>(r.quota_mib) << 20;
  fo.zstd_level = r.zstd_level;
  fo.metadata = metadata;
  try {
    auto folder = std::make_unique<app::RecordingFolder>(std::move(fo));
    spdlog::info("recording into {} (MCAP; a file per {} MiB or {} s, {} MiB at most)", r.dir,
                 r.max_file_mib, r.max_file_s, r.quota_mib);
    return folder;
  } catch (const std::exception& e) {
    spdlog::warn("daemon.recording.dir: {}; running without recording", e.what());
    return nullptr;
  }
}

int runOnDevices(const app::WalkerConfig& cfg, const DaemonOptions& o, const DaemonSettings& s) {
  // A second walkerd must not touch these devices at all: lock before opening.
  makeFolder(s.lock_dir, "daemon.lock_dir");
  std::vector<hal::InstanceLock> locks;
  for (const auto& r : app::deviceResources(cfg)) {
    auto got = hal::InstanceLock::acquire(s.lock_dir, r);
    if (!got.lock) throw StartError(got.error);
    locks.push_back(std::move(*got.lock));
  }
  Run run;
  app::Devices devices(cfg);
  for (const auto& w : devices.speed().warnings())
    spdlog::warn("{}", w);
  if (cfg.hal.udp.authentication == "none")
    spdlog::warn(
        "hal.udp.authentication = \"none\": the speed and pose datagrams are NOT authenticated; "
        "anyone who can send to {} can move the walker (walkerctl status says so too)",
        cfg.hal.udp.bind);
  auto cycle = std::make_unique<cycle::ControlCycle>(app::makeCycleSetup(cfg, o.config, s.cycle));
  hal::MonotonicClock timer;
  app::ControlLoop loop(devices.loopDevices(), *cycle, timer, app::LoopOptions{cfg.loop.rate_hz});
  std::unique_ptr<app::TelemetryFileWriter> telemetry = openRecording(cfg, o, s);
  std::unique_ptr<app::FlightRecorder> recorder = openFlightRecorder(cfg);
  app::PsrReestimator reestimator(app::psrReestimatorOptions(cfg.psr, cfg.loop.rate_hz),
                                  run.ch.psr);
  reestimator.start();
  DaemonInfo info;
  info.version = WALKERD_VERSION;
  info.config = o.config;
  info.telemetry_file = telemetry ? telemetry->path() : "";
  info.pid = static_cast<long>(getpid());
  info.recording = telemetry.get();
  info.patient_id = cfg.daemon.recording.patient_id;
  makeMetricsExporter(run, s, cfg, info);

  // The real-time thread: set up first (its warnings are logged from there, before the loop).
  LoopRunner runner(run.ch, *cycle, cfg.loop.rate_hz,
                    static_cast<std::uint64_t>(std::llround(o.duration_s * cfg.loop.rate_hz)),
                    s.stop_limit_s);
  runner.setFlightRecorder(recorder.get());
  std::vector<std::string> rt_warnings;
  std::atomic<bool> rt_ready{false};
  LoopThread rt(run.ch, [&] {
    try {
      rt_warnings = hal::setUpRealtime(s.realtime).warnings;
    } catch (...) {
      rt_ready.store(true);  // however the set-up ends, the main thread stops waiting
      throw;
    }
    rt_ready.store(true);
    while (!runner.done()) {
      const control::OperatorCommand cmd = runner.before(loop);
      const cycle::CycleOutput& out = loop.runCycle(cmd, runner.psrUpdate());
      runner.after(out, loop, true);
    }
  });
  while (!rt_ready.load())
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  if (run.ch.finished.load()) rt.join();  // the set-up failed: throws what it said
  for (const auto& w : rt_warnings)
    spdlog::warn("real-time set-up: {}", w);
  info.realtime_warnings = rt_warnings;
  startControlServer(run, s, info);
  Housekeeping house(run.ch, {telemetry.get(), &reestimator, &run.notifier,
                              learningSaver(cfg, *cycle), run.metrics.get(), recorder.get()});
  house.start();
  // A reload compares with the configuration the daemon started with: what needs a restart is
  // named on every SIGHUP until walkerd is restarted.
  waitForTheLoop(run.ch, [&] {
    // RELOADING=1 ... READY=1 (sd_notify(3)): `systemctl status` shows "reloading" meanwhile.
    // Not before the first healthy cycle: that READY=1 is the housekeeping thread's to send.
    const bool ready = run.ch.healthy_once.load();
    if (ready) run.reload_notifier.reloading();
    reloadConfig(o, cfg, run.ch, telemetry.get());
    if (ready) run.reload_notifier.ready();
  });
  rt.join();
  house.stop();
  reestimator.stop();
  if (run.server) run.server->stop();
  run.notifier.stopping();
  printSummary(house.events(), runner, loop.counters(), nullptr, cfg.loop.rate_hz);
  if (telemetry) telemetry->close();
  return kExitOk;
}

int run(const DaemonOptions& o) {
  // Before any thread exists: every thread inherits the mask, only the main thread waits.
  const sigset_t set = controlSignals();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  std::signal(SIGPIPE, SIG_IGN);  // a vanished peer is an error return, not a death
  std::signal(SIGXFSZ, SIG_IGN);  // a file-size limit is a full disk for the telemetry writer

  const app::WalkerConfig cfg = app::loadConfig(o.config, o.overrides);
  const DaemonSettings s = daemonSettings(cfg, o);
  app::LogOptions lo;
  lo.level = app::parseLogLevel(s.log_level);
  app::setUpLogging(lo);
  spdlog::info("walkerd {} starting ({}; config {})", WALKERD_VERSION,
               o.sim ? (o.fast ? "simulated walker, as fast as possible" : "simulated walker")
                     : "devices of [hal]",
               o.config);
  const int rc = o.sim ? runSimulated(cfg, o, s) : runOnDevices(cfg, o, s);
  spdlog::info("walkerd stopped");
  app::shutdownLogging();
  return rc;
}

}  // namespace

int runDaemon(const DaemonOptions& o) {
  try {
    return run(o);
  } catch (const app::ConfigError& e) {
    // One line per problem, each naming the file and the key.
    if (e.problems().empty()) std::cerr << "walkerd: " << e.what() << "\n";
    for (const auto& p : e.problems())
      std::cerr << "walkerd: " << o.config << ": " << p << "\n";
    return kExitUsage;
  } catch (const app::FallModelError& e) {
    std::cerr << "walkerd: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::invalid_argument& e) {  // parameters that do not fit together
    std::cerr << "walkerd: " << e.what() << "\n";
    return kExitUsage;
  } catch (const StartError& e) {
    std::cerr << "walkerd: " << e.what() << "\n";
    return kExitFailure;
  } catch (const app::DeviceError& e) {
    std::cerr << "walkerd: " << e.what() << "\n";
    return kExitFailure;
  } catch (const std::exception& e) {
    std::cerr << "walkerd: " << e.what() << "\n";
    return kExitFailure;
  }
}

}  // namespace walker::daemon
