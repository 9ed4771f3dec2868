#include "housekeeping.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>

#include "walker/app/psr_reestimator.hpp"
#include "walker/hal/clock.hpp"
#include "walker/hal/thread_start.hpp"

namespace walker::daemon {

namespace {
constexpr auto kPoll = std::chrono::milliseconds(5);
constexpr std::int64_t kStatusPeriodNs = 1'000'000'000;

void log(const app::SessionEvent& e) {
  const std::string line = app::describe(e);
  if (e.kind == app::SessionEvent::Kind::kTransition && control::isFault(e.transition.cause))
    spdlog::error("{}", line);
  else if (e.kind == app::SessionEvent::Kind::kRefused ||
           e.kind == app::SessionEvent::Kind::kFallOnset)
    spdlog::warn("{}", line);
  else
    spdlog::info("{}", line);
}
}  // namespace

Housekeeping::Housekeeping(Channels& channels, HousekeepingParts parts)
    : ch_(channels), parts_(std::move(parts)) {}

Housekeeping::~Housekeeping() {
  stop();
}

void Housekeeping::start() {
  thread_ = hal::startThread("the housekeeping thread", [this] { run(); });
}

void Housekeeping::stop() {
  stopping_.store(true);
  if (thread_.joinable()) thread_.join();
}

bool Housekeeping::pump() {
  bool busy = false;
  // Events first: the loop pushes a cycle's record before its events, so the events channel's
  // transitions stay in time order with the risk-tier events write() takes from the records.
  app::SessionEvent e;
  while (ch_.events.tryPop(e)) {
    log(e);
    events_.push_back(e);
    if (parts_.telemetry != nullptr) parts_.telemetry->writeEvent(e);
    if (e.kind == app::SessionEvent::Kind::kLearned && parts_.on_learned) parts_.on_learned();
    busy = true;
  }
  msg::ImuSample sample;
  while (ch_.imu.tryPop(sample)) {
    if (parts_.telemetry != nullptr) parts_.telemetry->writeImu({&sample, 1});
    busy = true;
  }
  telemetry::TelemetryRecord r;
  while (ch_.records.tryPop(r)) {
    if (parts_.telemetry != nullptr) parts_.telemetry->write(r);
    if (parts_.reestimator != nullptr) parts_.reestimator->publish(r);
    ++records_;
    busy = true;
  }
  if (busy && parts_.telemetry != nullptr) {
    ch_.telemetry_written.store(parts_.telemetry->recordsWritten(), std::memory_order_relaxed);
    ch_.telemetry_lost.store(parts_.telemetry->recordsLost(), std::memory_order_relaxed);
    ch_.recordings_removed.store(parts_.telemetry->filesRemoved(), std::memory_order_relaxed);
  }
  return busy;
}

void Housekeeping::notify(bool force_status) {
  hal::ServiceNotifier* n = parts_.notifier;
  if (n == nullptr || !n->enabled()) return;
  hal::MonotonicClock clock;
  const std::int64_t now = clock.nowNs();
  StatusSnapshot s;
  const bool have = ch_.status.version() > 1 && ch_.status.tryLoad(s);
  if (!ready_sent_ && ch_.healthy_once.load(std::memory_order_relaxed)) {
    ready_sent_ = n->ready("loop running");
    force_status = true;
  }
  // WATCHDOG=1 only while the loop is cycling: a loop that hangs lets systemd act.
  const std::int64_t interval = n->watchdogIntervalNs();
  if (interval > 0 && now >= next_watchdog_ns_) {
    const std::uint64_t cycles = ch_.cycles.load(std::memory_order_relaxed);
    if (cycles > watchdog_cycles_) n->watchdog();
    watchdog_cycles_ = cycles;
    next_watchdog_ns_ = now + interval / 4;
  }
  if (have && (force_status || now >= next_status_ns_)) {
    char text[160];
    std::snprintf(text, sizeof text, "%s%s%s%s, lateness p99 %.0f us, compute p99 %.0f us",
                  s.udp_authenticated == 0 ? "UDP UNAUTHENTICATED, " : "",
                  control::toString(static_cast<control::Mode>(s.mode)),
                  s.risk_tier == 1 ? " (CAUTION)" : "", s.latched != 0 ? " (fault latched)" : "",
                  static_cast<double>(s.lateness.p99_ns) * 1e-3,
                  static_cast<double>(s.compute.p99_ns) * 1e-3);
    n->status(text);
    next_status_ns_ = now + kStatusPeriodNs;
  }
}

void Housekeeping::syncRecorder() {
  const std::string e = parts_.recorder->persist();
  if (!e.empty() && !recorder_failing_) spdlog::warn("flight recorder: {} (not logged again)", e);
  recorder_failing_ = !e.empty();
}

void Housekeeping::run() {
  std::int64_t next_flush = 0;
  hal::MonotonicClock clock;
  while (!stopping_.load()) {
    const bool busy = pump();
    notify(false);
    if (parts_.metrics != nullptr) parts_.metrics->poll(clock.nowNs());
    if (clock.nowNs() >= next_flush) {
      if (parts_.telemetry != nullptr) parts_.telemetry->flush();
      if (parts_.recorder != nullptr) syncRecorder();
      next_flush = clock.nowNs() + kStatusPeriodNs;
    }
    if (!busy) std::this_thread::sleep_for(kPoll);
  }
  while (pump()) {
  }
  notify(true);
  if (parts_.metrics != nullptr) parts_.metrics->finish();
  if (parts_.telemetry != nullptr) parts_.telemetry->flush();
  if (parts_.recorder != nullptr) syncRecorder();
}

}  // namespace walker::daemon
