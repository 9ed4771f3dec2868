#pragma once
// A walker's recordings folder ([daemon.recording], docs/telemetry.md): MCAP files one after
// the other — walkerd-YYYYMMDDTHHMMSSZ-NNNN.mcap, so that their names sort as they were made —
// each closed (summary, footer) and the next begun when it reaches max_file_bytes or spans
// max_file_s of the loop clock. The folder is kept under quota_bytes: whenever the recordings
// in it (the one being written included) would exceed it, the oldest are removed, each counted
// and logged. A file is never let grow past half the quota, so there is always an older one to
// remove before the folder is over it. Used from one writer thread, but note() from any.
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "walker/app/mcap_telemetry.hpp"

namespace walker::app {

struct RecordingFolderOptions {
  std::string dir;
  std::uint64_t max_file_bytes = std::uint64_t{256} << 20;
  double max_file_s = 3600.0;
  std::uint64_t quota_bytes = std::uint64_t{4096} << 20;
  int zstd_level = 3;
  /// Each new file's metadata records (its own started_utc).
  std::function<std::map<std::string, McapMetadata>()> metadata;
  /// Warnings: a removed file, a file that could not be begun. Empty: spdlog::warn.
  std::function<void(const std::string&)> on_warning;
  std::function<void(const std::string&)> on_error;  // as TelemetryFileOptions::on_error
};

class RecordingFolder final : public TelemetryFileWriter {
 public:
  /// Creates `dir` if missing; throws std::runtime_error naming it when it cannot be made or
  /// written, std::invalid_argument for a quota or size of 0.
  explicit RecordingFolder(RecordingFolderOptions options);
  ~RecordingFolder() override;
  RecordingFolder(const RecordingFolder&) = delete;
  RecordingFolder& operator=(const RecordingFolder&) = delete;

  void write(const telemetry::TelemetryRecord& record) override;
  void writeImu(std::span<const msg::ImuSample> samples) override;
  void writeEvent(const SessionEvent& event) override;
  void note(RecordingNote kind, double t_s, const std::string& json) override;
  void flush() override;
  void close() override;
  std::uint64_t recordsWritten() const override;
  std::uint64_t recordsLost() const override;
  const std::string& error() const override { return error_; }
  /// The folder.
  const std::string& path() const override { return options_.dir; }
  /// The file being written now ("" before the first record). Thread-safe.
  std::string currentFile() const override;

  std::uint64_t filesBegun() const noexcept { return files_; }
  std::uint64_t filesRemoved() const override { return removed_; }
  std::uint64_t bytesRemoved() const noexcept { return removed_bytes_; }

 private:
  void begin(double t_s);
  void finishCurrent();
  void enforceQuota();
  void drainNotes();
  void warn(const std::string& message) const;

  RecordingFolderOptions options_;
  std::uint64_t file_limit_;  // min(max_file_bytes, quota / 2)
  std::unique_ptr<McapTelemetryWriter> current_;
  double begun_t_s_ = 0.0;
  std::uint64_t closed_written_ = 0, closed_lost_ = 0;
  std::uint64_t files_ = 0, removed_ = 0, removed_bytes_ = 0, sequence_ = 0;
  std::string error_;
  bool closed_ = false;
  mutable std::mutex mutex_;  // current_name_ (the control thread reads it)
  std::string current_name_;
  RecordingNotes notes_;  // the control thread's, until a file takes them
};

}  // namespace walker::app
