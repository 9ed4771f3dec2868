#pragma once
// A telemetry file being written (SPEC §10): CSV, or the documented binary format that
// `walkerctl telemetry` turns into the same CSV (docs/telemetry.md). The telemetry thread of the
// daemon and the simulator's tools write through this interface; openTelemetryFile() picks the
// format from the file name.
//
// Failure model (a full disk, an I/O error, a file-size limit): the writer stops at the first
// failed write, cuts the file back to the end of the last complete unit it wrote (a CSV row, a
// binary block), counts every record it could not write from then on, and reports the error
// once through TelemetryFileOptions::on_error. It never throws from write() or flush(); what
// is already in the file stays intact and readable. close() throws if anything was lost, so a
// tool never reports success for an incomplete file.
//
// The process should ignore SIGXFSZ (walkerd does): a write past RLIMIT_FSIZE then fails with
// EFBIG like any other full disk instead of killing the process.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <span>
#include <string>

#include "walker/msg/messages.hpp"
#include "walker/telemetry/telemetry_record.hpp"

namespace walker::app {

struct TelemetryFileOptions {
  /// Binary format: records per block (one write(2) and one CRC each); 100 = 1 s at 100 Hz.
  std::size_t block_records = 100;
  /// Called once, with the file and the reason, at the first failure. Empty: spdlog::error.
  std::function<void(const std::string& message)> on_error;
  /// MCAP only: the recording's metadata records, by name (recordingMetadata()).
  std::map<std::string, std::map<std::string, std::string>> metadata;
};

struct SessionEvent;  // sim_session.hpp

/// What a recording holds besides the records and the IMU (MCAP only, docs/telemetry.md).
enum class RecordingNote : std::uint8_t { kCommand, kReload, kMark };

class TelemetryFileWriter : public telemetry::TelemetrySink {
 public:
  void publish(const telemetry::TelemetryRecord& record) final { write(record); }

  /// Queues the record; a full block / chunk goes to the file. Never throws.
  virtual void write(const telemetry::TelemetryRecord& record) = 0;
  /// Every raw IMU sample of the cycle, as it arrived. Formats without an IMU channel (CSV,
  /// .wtl) ignore them. Never throws.
  virtual void writeImu(std::span<const msg::ImuSample> /*samples*/) {}
  /// A supervisor event (ignored by CSV and .wtl). Never throws.
  virtual void writeEvent(const SessionEvent& /*event*/) {}
  /// An operator's command, a reload, a mark: `json` is the message's object (with its "t_s").
  /// Thread-safe — the control socket's thread calls it while the writer's thread writes;
  /// written with the next write() or flush(). Ignored by CSV and .wtl. Never throws.
  virtual void note(RecordingNote /*kind*/, double /*t_s*/, const std::string& /*json*/) {}
  /// Everything queued goes to the file now (a short binary block). Never throws.
  virtual void flush() = 0;
  /// flush(), fsync, close. Throws std::runtime_error naming the file and the count of lost
  /// records if anything could not be written; closing twice is a no-op.
  virtual void close() = 0;

  /// Records in the file (complete and verified by the writer's successful writes).
  virtual std::uint64_t recordsWritten() const = 0;
  /// Records given to write() that are not in the file because of a failure.
  virtual std::uint64_t recordsLost() const = 0;
  /// The first failure ("" while healthy), as reported to on_error.
  virtual const std::string& error() const = 0;
  virtual const std::string& path() const = 0;
  /// The file being written now: path(), or a rotating writer's current file. Thread-safe.
  virtual std::string currentFile() const { return path(); }
  /// Files removed to keep a recordings folder under its quota (0 for a single file).
  virtual std::uint64_t filesRemoved() const { return 0; }
};

/// ".csv" (any case) → CsvTelemetryWriter, ".mcap" → McapTelemetryWriter, anything else →
/// BinaryTelemetryWriter (recommended suffix ".wtl"). Throws std::runtime_error naming the path
/// when it cannot be created, and std::invalid_argument for a block_records of 0.
std::unique_ptr<TelemetryFileWriter> openTelemetryFile(const std::string& path,
                                                       TelemetryFileOptions options = {});

}  // namespace walker::app
