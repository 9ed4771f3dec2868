#pragma once
// The daemon's non-real-time side on one thread: drains the loop's telemetry records into the
// telemetry file and the PSR re-estimation, turns the loop's events into log lines (and keeps
// them for the session summary), saves what active training learned, tells systemd how the
// loop is: READY=1 after the first healthy cycle, WATCHDOG=1 while the loop is cycling, STATUS=
// with the mode and the timing, and writes the Prometheus textfile (metrics_exporter.hpp). It
// polls every few milliseconds; the loop never waits for it.
#include <atomic>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "channels.hpp"
#include "metrics_exporter.hpp"
#include "walker/app/flight_recorder.hpp"
#include "walker/app/telemetry_file.hpp"
#include "walker/hal/service_notifier.hpp"

namespace walker::app {
class PsrReestimator;
}

namespace walker::daemon {

struct HousekeepingParts {
  app::TelemetryFileWriter* telemetry = nullptr;  // none with --sim (the session writes it)
  app::PsrReestimator* reestimator = nullptr;     // none with --sim (the session runs it)
  hal::ServiceNotifier* notifier = nullptr;
  /// Called on the housekeeping thread when a training repetition was learned.
  std::function<void()> on_learned;
  MetricsExporter* metrics = nullptr;       // none: daemon.metrics.textfile_dir = ""
  app::FlightRecorder* recorder = nullptr;  // copied to the disk every second (persist())
};

class Housekeeping {
 public:
  Housekeeping(Channels& channels, HousekeepingParts parts);
  ~Housekeeping();
  Housekeeping(const Housekeeping&) = delete;
  Housekeeping& operator=(const Housekeeping&) = delete;

  void start();
  /// Drains what is left after the loop has stopped, flushes, joins. Idempotent.
  void stop();
  /// The events logged so far (for the session summary; call after stop()).
  const std::vector<app::SessionEvent>& events() const noexcept { return events_; }
  std::uint64_t recordsWritten() const noexcept { return records_; }

 private:
  void run();
  bool pump();  // one pass over the queues; true when something was done
  void notify(bool force_status);
  void syncRecorder();

  Channels& ch_;
  HousekeepingParts parts_;
  bool recorder_failing_ = false;
  std::thread thread_;
  std::atomic<bool> stopping_{false};
  std::vector<app::SessionEvent> events_;
  std::uint64_t records_ = 0;
  bool ready_sent_ = false;
  std::uint64_t watchdog_cycles_ = 0;
  std::int64_t next_watchdog_ns_ = 0;
  std::int64_t next_status_ns_ = 0;
};

}  // namespace walker::daemon
