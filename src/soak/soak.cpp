#include "soak.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <memory>

#include "channels.hpp"
#include "daemon_settings.hpp"
#include "loop_runner.hpp"
#include "walker/app/sim_session.hpp"
#include "walker/hal/sim_hal.hpp"
#include "walker/util/rng.hpp"

namespace walker::soak {

namespace {

using control::Cause;
using control::CommandResult;
using control::Mode;
using control::OperatorCommand;
using control::StopPhase;
using hal::InjectedFault;
using Injector = hal::SimFaultInjector;

constexpr std::size_t kMaxFailuresKept = 50;
constexpr double kVerdictAfterS = 2.0;   // counters are read this long after the fault's window
constexpr double kDetectWithinS = 0.35;  // SAFE_STOP after the start: the longest timeout + margin

/// "12.34" (seconds in the failure messages).
std::string seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", s);
  return buf;
}

std::int64_t rssKib() {
  std::ifstream statm("/proc/self/statm");
  long size = 0;
  long resident = 0;
  statm >> size >> resident;
  return static_cast<std::int64_t>(resident) * sysconf(_SC_PAGESIZE) / 1024;
}

/// This thread's CPU time: what a cycle costs, without the time a preempting neighbour took.
/// It only times (ControlLoop's compute timer); nothing sleeps on it.
class ThreadCpuClock final : public hal::Clock {
 public:
  std::int64_t nowNs() noexcept override {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
  }
  void sleepUntil(std::int64_t /*deadline_ns*/) noexcept override {}
};

/// The status counters a fault may move (docs/soak.md, "What each fault must do").
enum class Counter : std::uint8_t {
  kImuChecksum,
  kImuLost,
  kUdpRejected,
  kCanErrors,
  kDriveFaults,
  kPoseImplausible
};
constexpr std::size_t kCounterCount = 6;
constexpr std::array<const char*, kCounterCount> kCounterNames = {
    "imu checksum_errors", "imu lost", "udp rejected", "drives error_frames", "drives fault_frames",
    "udp pose_implausible"};

std::array<std::uint64_t, kCounterCount> countersOf(const daemon::StatusSnapshot& s) {
  return {s.imu_checksum_errors, s.imu_lost,           s.udpTotal().rejectedTotal(),
          s.can_error_frames,    s.drive_fault_frames, s.pose_implausible};
}

struct Expectation {
  Cause stop = Cause::kNone;  // the SAFE_STOP it must cause; kNone: the walker keeps going
  Counter counter = Counter::kImuLost;
  std::int64_t exact = -1;  // the counter's move; -1: at least one (kImuLost) or none expected
};

Expectation expectationOf(InjectedFault f) {
  switch (f) {
    case InjectedFault::kImuStall:
      return {Cause::kImuTimeout, Counter::kImuLost, 0};  // the backlog arrives: nothing lost
    case InjectedFault::kImuDropout:
      return {Cause::kImuTimeout, Counter::kImuLost, -1};
    case InjectedFault::kImuChecksumBurst:
      return {Cause::kNone, Counter::kImuChecksum, Injector::kSmallBurst};
    case InjectedFault::kImuChecksumStorm:
      return {Cause::kCrcStorm, Counter::kImuChecksum, Injector::kStormBurst};
    case InjectedFault::kUdpBadCrc:
      return {Cause::kNone, Counter::kUdpRejected, Injector::kSmallBurst};
    case InjectedFault::kUdpNonFinite:
      return {Cause::kNone, Counter::kUdpRejected, 1};
    case InjectedFault::kSpeedStall:
      return {Cause::kSpeedTimeout, Counter::kUdpRejected, 0};
    case InjectedFault::kPoseStall:
      return {Cause::kPoseTimeout, Counter::kUdpRejected, 0};
    case InjectedFault::kDriveSilent:
      return {Cause::kDriveTimeout, Counter::kCanErrors, 0};
    case InjectedFault::kDriveFaultFrame:
      return {Cause::kDriveFault, Counter::kDriveFaults, 1};
    case InjectedFault::kCanErrorBurst:
      return {Cause::kNone, Counter::kCanErrors, Injector::kSmallBurst};
    case InjectedFault::kCanErrorStorm:
      return {Cause::kCrcStorm, Counter::kCanErrors, Injector::kStormBurst};
    case InjectedFault::kPoseJump:  // refused as implausible, then the pose's timeout
      return {Cause::kPoseTimeout, Counter::kPoseImplausible, -1};
  }
  return {};
}

bool moving(Mode m) noexcept {
  return m == Mode::kTrack || m == Mode::kActive || m == Mode::kFallGuard;
}

bool imuFault(InjectedFault f) noexcept {
  return f == InjectedFault::kImuStall || f == InjectedFault::kImuDropout ||
         f == InjectedFault::kImuChecksumBurst || f == InjectedFault::kImuChecksumStorm;
}

class Driver {
 public:
  Driver(const app::WalkerConfig& cfg, const std::string& config_path, const SoakOptions& o)
      : o_(o),
        settings_(daemon::daemonSettings(cfg, daemonOptions(config_path))),
        session_(cfg, config_path, sessionOptions(settings_, o.cpu_time ? &cpu_clock_ : nullptr)),
        ch_(std::make_unique<daemon::Channels>()),
        runner_(*ch_, session_.cycle(), cfg.loop.rate_hz,
                static_cast<std::uint64_t>(std::llround(o.simulated_s * cfg.loop.rate_hz)),
                settings_.stop_limit_s),
        total_cycles_(static_cast<std::uint64_t>(std::llround(o.simulated_s * cfg.loop.rate_hz))),
        dt_(session_.periodS()),
        max_force_(cfg.limits.max_force_n),
        max_step_(cfg.limits.max_rate_nps * session_.periodS()),
        repetition_s_(cfg.active.repetition_s),
        rng_(o.seed) {
    next_fault_s_ = faultGap();
    next_start_s_ = 1.0;
    refillBag();
  }

  SoakResult run() {
    const auto wall0 = std::chrono::steady_clock::now();
    auto wall = [&] {
      return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    };
    r_.period_s = dt_;
    sample(0.0, wall());
    double next_sample = o_.report_every_s;
    while (!runner_.done()) {
      const double t = static_cast<double>(session_.loop().counters().cycles) * dt_;
      if (session_.loop().counters().cycles < total_cycles_) operate(t);
      const OperatorCommand cmd = runner_.before(session_.loop());
      if (!session_.step(cmd)) {
        fail(t, "the simulation stopped: " + session_.walker().error());
        break;
      }
      runner_.after(session_.output(), session_.loop(), false);
      observe();
      if (t + dt_ >= next_sample - 1e-9) {
        sample(t + dt_, wall());
        next_sample += o_.report_every_s;
      }
    }
    finish(wall());
    return r_;
  }

 private:
  static daemon::DaemonOptions daemonOptions(const std::string& config_path) {
    daemon::DaemonOptions d;
    d.config = config_path;
    d.sim = true;
    d.fast = true;
    return d;
  }
  static app::SimSessionOptions sessionOptions(const daemon::DaemonSettings& s,
                                               hal::Clock* compute_timer) {
    app::SimSessionOptions so;
    so.cycle = s.cycle;
    so.compute_timer = compute_timer;
    so.start = Mode::kIdle;  // the operator script arms and starts it
    return so;
  }

  double faultGap() { return rng_.uniform(0.5, 1.5) * o_.fault_every_s; }
  /// Every kind once per round, in a random order: a short run still sees each of them.
  void refillBag() {
    for (std::size_t i = 0; i < hal::kInjectedFaultCount; ++i)
      bag_[i] = static_cast<InjectedFault>(i);
    for (std::size_t i = hal::kInjectedFaultCount - 1; i > 0; --i)
      std::swap(bag_[i], bag_[rng_.next() % (i + 1)]);
    bag_next_ = 0;
  }

  void fail(double t, const std::string& what) {
    if (r_.failures.size() < kMaxFailuresKept) {
      char head[32];
      std::snprintf(head, sizeof head, "%.2f s: ", t);
      r_.failures.push_back(head + what);
    } else {
      ++failures_dropped_;
    }
  }

  void send(OperatorCommand c) {
    awaiting_seq_ = ch_->next_seq.fetch_add(1);
    awaiting_ = c;
    if (!ch_->commands.tryPush({awaiting_seq_, c}))
      awaiting_seq_ = 0;  // full: never, one at a time
  }

  /// The operator: one command at a time, each answered before the next.
  void operate(double t) {
    if (awaiting_seq_ != 0 || t < retry_at_s_) return;
    const control::SupervisorDecision& d = session_.output().decision;
    if (d.mode == Mode::kSafeStop) {
      if (d.phase == StopPhase::kReleased) send(OperatorCommand::kResetFault);
    } else if (d.mode == Mode::kIdle) {
      if ((d.phase == StopPhase::kReleased || d.phase == StopPhase::kNone) && t >= next_start_s_)
        send(d.armed ? start_mode_ : OperatorCommand::kArm);
    } else if (t >= session_end_s_ && d.phase == StopPhase::kNone) {
      send(rng_.uniform() < 0.5 ? OperatorCommand::kStop : OperatorCommand::kDisarm);
    }
    if (awaiting_seq_ == 0) maybeInject(t, d);
  }

  void maybeInject(double t, const control::SupervisorDecision& d) {
    if (pending_ || t < next_fault_s_ || !moving(d.mode) || d.phase != StopPhase::kNone) return;
    if (t - mode_since_s_ < 2.0 || t > session_end_s_ - 3.0) return;
    // Judged before the run's end: its shutdown must not be taken for the fault's stop.
    if (t > o_.simulated_s - kVerdictAfterS - 2.0 * Injector::kSpeedStallS) return;
    if (d.mode == Mode::kActive && t - mode_since_s_ > repetition_s_ - 3.0) return;
    const InjectedFault f = bag_[bag_next_];
    if (!session_.hal().faults().start(f, session_.hal().clock().nowNs())) return;
    if (++bag_next_ == bag_.size()) refillBag();
    pending_ = true;
    fault_ = f;
    fault_t_ = t;
    verdict_t_ = t + kVerdictAfterS + std::max(Injector::kStallS, Injector::kSpeedStallS);
    fault_stopped_ = false;
    fault_detected_ = false;
    daemon::StatusSnapshot s;
    ch_->status.tryLoad(s);
    baseline_ = countersOf(s);
    ++r_.faults[static_cast<std::size_t>(f)].injected;
  }

  void onReply(const daemon::CommandReply& reply, double t) {
    awaiting_seq_ = 0;
    if (reply.result != CommandResult::kAccepted) {
      ++r_.refusals;
      retry_at_s_ = t + 1.0;
      return;
    }
    switch (awaiting_) {
      case OperatorCommand::kArm:
        start_mode_ = rng_.uniform() < 0.7 ? OperatorCommand::kTrack : OperatorCommand::kActive;
        break;
      case OperatorCommand::kTrack:
      case OperatorCommand::kActive:
        ++r_.sessions;
        session_end_s_ = t + (awaiting_ == OperatorCommand::kTrack ? rng_.uniform(60.0, 300.0)
                                                                   : rng_.uniform(10.0, 40.0));
        start_mode_ = rng_.uniform() < 0.7 ? OperatorCommand::kTrack : OperatorCommand::kActive;
        break;
      case OperatorCommand::kResetFault:
        ++r_.resets;
        next_start_s_ = t + rng_.uniform(2.0, 10.0);
        break;
      default:
        break;
    }
  }

  void observe() {
    const cycle::CycleOutput& out = session_.output();
    const control::SupervisorDecision& d = out.decision;
    const double t = out.record.t_s;
    daemon::CommandReply reply;
    if (awaiting_seq_ != 0 && ch_->reply.tryLoad(reply) && reply.seq == awaiting_seq_)
      onReply(reply, t);
    app::SessionEvent e;
    while (ch_->events.tryPop(e))
      if (e.kind == app::SessionEvent::Kind::kTransition)
        ++r_.mode_entries[static_cast<std::size_t>(e.transition.to)];
    ++r_.mode_cycles[static_cast<std::size_t>(d.mode)];
    if (session_.loop().counters().last_compute_ns > session_.loop().periodNs()) ++overruns_;
    if (d.transitioned) onTransition(d.transition, t);
    checkForces(out.force_n, t);
    if (pending_) watchFault(d, t);
  }

  void onTransition(const control::Transition& tr, double t) {
    if (tr.to != tr.from) mode_since_s_ = t;
    if (tr.to == Mode::kIdle || tr.to == Mode::kSafeStop) {
      session_end_s_ = 1e300;
      next_start_s_ = t + rng_.uniform(3.0, 20.0);
    }
    if (tr.to != Mode::kSafeStop || tr.from == Mode::kSafeStop) return;
    const Expectation x = expectationOf(fault_);
    if (!pending_) {
      fail(t,
           std::string("SAFE_STOP (") + control::toString(tr.cause) + ") with no fault injected");
    } else if (x.stop != tr.cause || t - fault_t_ > kDetectWithinS) {
      fail(t, std::string("SAFE_STOP (") + control::toString(tr.cause) + ") " +
                  seconds(t - fault_t_) + " s after " + hal::toString(fault_) +
                  ", which must cause " +
                  (x.stop == Cause::kNone ? "none" : control::toString(x.stop)));
    } else {
      fault_stopped_ = true;
      FaultTally& tally = r_.faults[static_cast<std::size_t>(fault_)];
      tally.max_detection_s = std::max(tally.max_detection_s, t - fault_t_);
    }
  }

  void checkForces(const Vec4& f, double t) {
    const double biggest = f.cwiseAbs().maxCoeff();
    const double step = (f - last_force_).cwiseAbs().maxCoeff();
    if (!f.allFinite() || biggest > max_force_ + 1e-6 || step > max_step_ + 1e-6) {
      char what[128];
      std::snprintf(what, sizeof what, "force %.3f N, step %.3f N: outside the limits", biggest,
                    step);
      fail(t, what);
    }
    r_.max_force_n = std::max(r_.max_force_n, biggest);
    r_.max_force_step_n = std::max(r_.max_force_step_n, step);
    last_force_ = f;
  }

  /// While a fault is judged: the expected SAFE_STOP (or, if the session had just ended, the
  /// supervisor's health naming it), then — after the window — the counters' moves.
  void watchFault(const control::SupervisorDecision& d, double t) {
    const Expectation x = expectationOf(fault_);
    if (x.stop != Cause::kNone && !fault_stopped_ && d.mode == Mode::kIdle &&
        session_.cycle().supervisor().health() == x.stop && t - fault_t_ <= kDetectWithinS)
      fault_detected_ = true;
    if (t < verdict_t_ || session_.hal().faults().busy(session_.hal().clock().nowNs())) return;
    pending_ = false;
    next_fault_s_ = t + faultGap();
    daemon::StatusSnapshot s;
    ch_->status.tryLoad(s);
    const auto now = countersOf(s);
    bool ok = x.stop == Cause::kNone || fault_stopped_ || fault_detected_;
    if (!ok)
      fail(t, std::string(hal::toString(fault_)) + " at " + seconds(fault_t_) + " s: no " +
                  control::toString(x.stop));
    FaultTally& tally = r_.faults[static_cast<std::size_t>(fault_)];
    for (std::size_t i = 0; i < kCounterCount; ++i) {
      const auto moved = static_cast<std::int64_t>(now[i] - baseline_[i]);
      const bool mine = static_cast<Counter>(i) == x.counter;
      // An IMU fault may cost samples (a corrupted time packet is a gap); nothing else may
      // move a counter it is not about.
      const bool may_move = static_cast<Counter>(i) == Counter::kImuLost && imuFault(fault_);
      bool good = true;
      if (mine && x.exact >= 0)
        good = moved == x.exact;
      else if (mine)
        good = moved >= 1;
      else if (!may_move)
        good = moved == 0;
      if (mine) tally.counter_delta += static_cast<std::uint64_t>(moved);
      if (!good) {
        ok = false;
        fail(t, std::string(hal::toString(fault_)) + " at " + seconds(fault_t_) +
                    " s: " + kCounterNames[i] + " moved by " + std::to_string(moved));
      }
    }
    if (ok) ++tally.detected;
  }

  void sample(double t, double wall) {
    r_.rss.push_back({t, rssKib(), wall});
    progress();
  }

  void progress() const {
    if (!o_.progress) return;
    const RssSample& s = r_.rss.back();
    std::uint64_t injected = 0;
    std::uint64_t detected = 0;
    for (const auto& f : r_.faults) {
      injected += f.injected;
      detected += f.detected;
    }
    std::fprintf(stderr,
                 "soak: %8.3f h simulated, RSS %lld KiB, %.0f s wall, faults %llu injected / "
                 "%llu detected, %zu failures\n",
                 s.t_s / 3600.0, static_cast<long long>(s.rss_kib), s.wall_s,
                 static_cast<unsigned long long>(injected),
                 static_cast<unsigned long long>(detected), r_.failures.size());
  }

  void finish(double wall) {
    const double t = static_cast<double>(session_.loop().counters().cycles) * dt_;
    if (r_.rss.back().t_s < t) sample(t, wall);
    if (pending_) fail(t, std::string(hal::toString(fault_)) + " still being judged at the end");
    r_.simulated_s = t;
    r_.wall_s = wall;
    const app::LoopCounters& c = session_.loop().counters();
    r_.cycles = c.cycles;
    r_.max_compute_ns = c.max_compute_ns;
    const daemon::TimingSummary k = daemon::summarize(runner_.compute());
    r_.p50_compute_ns = k.p50_ns;
    r_.p99_compute_ns = k.p99_ns;
    r_.p999_compute_ns = k.p999_ns;
    r_.overruns = overruns_;
    daemon::StatusSnapshot s;
    ch_->status.tryLoad(s);
    r_.transitions = s.transitions;
    r_.events_dropped = s.events_dropped;
    const RssSample* base = &r_.rss.front();
    for (const auto& x : r_.rss)
      if (x.t_s <= o_.warmup_s + 1e-9) base = &x;
    r_.rss_growth_kib = r_.rss.back().rss_kib - base->rss_kib;
    judge();
  }

  void judge() {
    const double t = r_.simulated_s;
    if (r_.rss_growth_kib > o_.max_rss_growth_kib)
      fail(t, "RSS grew by " + std::to_string(r_.rss_growth_kib) +
                  " KiB after the warm-up (at most " + std::to_string(o_.max_rss_growth_kib) + ")");
    if (o_.max_overruns >= 0 && r_.overruns > static_cast<std::uint64_t>(o_.max_overruns))
      fail(t, std::to_string(r_.overruns) + " compute-budget overruns (at most " +
                  std::to_string(o_.max_overruns) + ")");
    std::uint64_t stops = 0;
    for (std::size_t i = 0; i < hal::kInjectedFaultCount; ++i)
      if (expectationOf(static_cast<InjectedFault>(i)).stop != Cause::kNone)
        stops += r_.faults[i].injected;
    std::uint64_t fault_stops = 0;
    for (std::size_t i = 0; i < control::kCauseCount; ++i)
      if (control::isFault(static_cast<Cause>(i))) fault_stops += r_.transitions[i];
    // Every stopping fault stopped the walker once, as `walkerctl status` counts it — except one
    // that came just as a session ended (then the health shows it and nothing moves).
    if (fault_stops > stops)
      fail(t, "the daemon counts " + std::to_string(fault_stops) + " fault transitions for " +
                  std::to_string(stops) + " stopping faults injected");
    if (r_.events_dropped > 0)
      fail(t, std::to_string(r_.events_dropped) + " of the daemon's events dropped");
    if (failures_dropped_ > 0)
      r_.failures.push_back("... and " + std::to_string(failures_dropped_) + " more failures");
  }

  SoakOptions o_;
  ThreadCpuClock cpu_clock_;  // before the session, which may time with it
  daemon::DaemonSettings settings_;
  app::SimSession session_;
  std::unique_ptr<daemon::Channels> ch_;  // large (its queues): on the heap
  daemon::LoopRunner runner_;
  std::uint64_t total_cycles_;
  double dt_;
  double max_force_;
  double max_step_;
  double repetition_s_;
  util::Rng rng_;
  SoakResult r_;
  std::uint64_t failures_dropped_ = 0;
  std::uint64_t overruns_ = 0;

  // The operator.
  std::uint64_t awaiting_seq_ = 0;
  OperatorCommand awaiting_ = OperatorCommand::kNone;
  OperatorCommand start_mode_ = OperatorCommand::kTrack;
  double retry_at_s_ = 0.0;
  double next_start_s_ = 0.0;
  double session_end_s_ = 1e300;
  double mode_since_s_ = 0.0;
  Vec4 last_force_ = Vec4::Zero();

  // The fault being judged.
  std::array<InjectedFault, hal::kInjectedFaultCount> bag_{};
  std::size_t bag_next_ = 0;
  double next_fault_s_ = 0.0;
  bool pending_ = false;
  InjectedFault fault_ = InjectedFault::kImuStall;
  double fault_t_ = 0.0;
  double verdict_t_ = 0.0;
  bool fault_stopped_ = false;
  bool fault_detected_ = false;
  std::array<std::uint64_t, kCounterCount> baseline_{};
};

}  // namespace

SoakResult runSoak(const app::WalkerConfig& config, const std::string& config_path,
                   const SoakOptions& options) {
  auto driver = std::make_unique<Driver>(config, config_path, options);
  return driver->run();
}

}  // namespace walker::soak
