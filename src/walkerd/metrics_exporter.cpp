#include "metrics_exporter.hpp"

#include <cmath>
#include <cstdio>
#include <thread>

#include "walker/app/replace_file.hpp"

namespace walker::daemon {

MetricsExporter::MetricsExporter(Channels& channels, MetricsExporterOptions options, Report warn,
                                 Report info)
    : ch_(channels),
      o_(std::move(options)),
      warn_(std::move(warn)),
      info_(std::move(info)),
      file_(o_.dir + (o_.dir.ends_with('/') ? "" : "/") + kFileName),
      interval_ns_(std::llround(o_.interval_s * 1e9)),
      supervisor_version_(channels.supervisor.version()) {}

bool MetricsExporter::loadSnapshot(StatusSnapshot& s) const {
  if (ch_.status.version() <= 1) return false;  // the loop has not published one yet
  for (int i = 0; i < 1000; ++i) {              // a store is a few hundred ns: rarely retried
    if (ch_.status.tryLoad(s)) return true;
    std::this_thread::yield();
  }
  return false;
}

void MetricsExporter::takeReloadedTimeouts() {
  if (ch_.supervisor.version() == supervisor_version_) return;
  control::SupervisorParams p;
  std::uint64_t version = 0;
  if (!ch_.supervisor.tryLoad(p, &version)) return;  // a store in progress: the next write
  o_.input_timeout_s = {p.imu_timeout_s, p.speed_timeout_s, p.pose_timeout_s, p.drive_timeout_s};
  supervisor_version_ = version;
}

void MetricsExporter::write(const StatusSnapshot& s, bool running) {
  takeReloadedTimeouts();
  MetricsContext c;
  c.version = o_.version;
  c.running = running;
  c.input_timeout_s = o_.input_timeout_s;
  c.telemetry_written = ch_.telemetry_written.load(std::memory_order_relaxed);
  c.telemetry_lost = ch_.telemetry_lost.load(std::memory_order_relaxed);
  c.metrics_write_failures = ch_.metrics_failures.load(std::memory_order_relaxed);
  // 0644 whatever walkerd's umask (the unit's is 0077): node_exporter runs as another user.
  const auto e = app::replaceFile(file_, renderMetrics(s, c), {0644, false});
  if (e) {
    ch_.metrics_failures.fetch_add(1, std::memory_order_relaxed);
    if (!failing_ && warn_)
      warn_("metrics: cannot write " + file_ + " (" + e->message() +
            "); daemon.metrics.textfile_dir must name a folder walkerd may write "
            "(docs/metrics.md). Tried again every " +
            interval() +
            " s; the failures are counted (walkerctl status: metrics.write_failures), not "
            "logged again");
    failing_ = true;
    ch_.metrics_failing.store(true, std::memory_order_relaxed);
    return;
  }
  ch_.metrics_written.fetch_add(1, std::memory_order_relaxed);
  if (failing_ && info_)
    info_("metrics: " + file_ + " written again after " +
          std::to_string(ch_.metrics_failures.load(std::memory_order_relaxed)) + " failed writes");
  failing_ = false;
  ch_.metrics_failing.store(false, std::memory_order_relaxed);
}

std::string MetricsExporter::interval() const {
  char text[32];
  std::snprintf(text, sizeof text, "%g", o_.interval_s);
  return text;
}

void MetricsExporter::poll(std::int64_t now_ns) {
  if (now_ns < next_ns_) return;
  StatusSnapshot s;
  if (!loadSnapshot(s)) return;  // tried again at the next poll
  write(s, true);
  next_ns_ = now_ns + interval_ns_;
}

void MetricsExporter::finish() {
  StatusSnapshot s;
  if (loadSnapshot(s)) write(s, false);
}

}  // namespace walker::daemon
