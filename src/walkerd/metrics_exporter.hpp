#pragma once
// The Prometheus textfile (docs/metrics.md): every interval the housekeeping thread renders the
// loop's last status snapshot (metrics.hpp) and replaces FOLDER/walkerd.prom with it atomically,
// so node_exporter's textfile collector never reads half a file. Never the real-time loop: it
// only ever publishes its snapshot, as it does for `walkerctl status`.
//
// A folder that is missing or not writable costs the walker nothing: the first failure is said
// once (`warn`), every failed write is counted (Channels::metrics_failures: `walkerctl status`,
// and walkerd_metrics_write_failures_total once a file gets through), and the write is tried
// again each interval; the first success after failures is said too (`info`). Not durable (no
// fsync): the file lives on a tmpfs and is rewritten seconds later, and a clinic that points it
// at a disk gets no sync every few seconds.
#include <array>
#include <cstdint>
#include <functional>
#include <string>

#include "channels.hpp"
#include "metrics.hpp"

namespace walker::daemon {

struct MetricsExporterOptions {
  std::string dir;  // daemon.metrics.textfile_dir, not empty
  double interval_s = 5.0;
  std::string version;
  /// The supervisor's input timeouts (s) at start, in kMetricsInputs' order; a SIGHUP reload's
  /// come through Channels::supervisor.
  std::array<double, 4> input_timeout_s{};
};

class MetricsExporter {
 public:
  /// The file's name in the folder (node_exporter reads *.prom).
  static constexpr const char* kFileName = "walkerd.prom";
  using Report = std::function<void(const std::string&)>;

  MetricsExporter(Channels& channels, MetricsExporterOptions options, Report warn, Report info);
  MetricsExporter(const MetricsExporter&) = delete;
  MetricsExporter& operator=(const MetricsExporter&) = delete;

  /// Writes the file when an interval has passed since the last write, the first time as soon as
  /// the loop has published a snapshot. `now_ns`: a monotonic clock.
  void poll(std::int64_t now_ns);
  /// After the loop has stopped: the last file, with the loop's last snapshot and
  /// walkerd_running 0. Nothing when the loop never published one.
  void finish();

  const std::string& file() const noexcept { return file_; }

 private:
  bool loadSnapshot(StatusSnapshot& s) const;
  void takeReloadedTimeouts();
  void write(const StatusSnapshot& s, bool running);
  std::string interval() const;

  Channels& ch_;
  MetricsExporterOptions o_;
  Report warn_, info_;
  std::string file_;
  std::int64_t interval_ns_;
  std::int64_t next_ns_ = 0;
  bool failing_ = false;
  std::uint64_t supervisor_version_;
};

}  // namespace walker::daemon
