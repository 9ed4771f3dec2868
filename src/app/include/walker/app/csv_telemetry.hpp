#pragma once
// Telemetry records to a CSV file: a header from visitFields(), then one row per record with
// shortest round-trip number formatting (std::to_chars), so equal runs give equal bytes. The
// binary format's reader (binary_telemetry.hpp) formats through the same functions, so its CSV
// is byte-identical to this writer's for the same records.
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "walker/app/telemetry_file.hpp"
#include "walker/telemetry/telemetry_record.hpp"

namespace walker::app {

class CommittedFile;

/// Rows are collected in memory and appended to the file in chunks of whole rows (at 64 KiB or
/// on flush()), so a failing disk leaves the file ending after a complete row.
class CsvTelemetryWriter final : public TelemetryFileWriter {
 public:
  /// Throws std::runtime_error naming the path when the file cannot be created.
  explicit CsvTelemetryWriter(const std::string& path, const TelemetryFileOptions& options = {});
  ~CsvTelemetryWriter() override;
  CsvTelemetryWriter(const CsvTelemetryWriter&) = delete;
  CsvTelemetryWriter& operator=(const CsvTelemetryWriter&) = delete;

  void write(const telemetry::TelemetryRecord& record) override;
  void flush() override;
  void close() override;
  std::uint64_t recordsWritten() const override { return written_; }
  std::uint64_t recordsLost() const override { return lost_; }
  const std::string& error() const override;
  const std::string& path() const override { return path_; }

 private:
  std::string path_;
  std::unique_ptr<CommittedFile> file_;
  std::string pending_;  // rows not yet in the file
  std::uint64_t pending_records_ = 0;
  std::uint64_t written_ = 0;
  std::uint64_t lost_ = 0;
  bool closed_ = false;
  std::vector<double> values_;
};

/// The CSV header line (no newline), for tools and tests.
std::string telemetryCsvHeader();
/// One record as a CSV row (no newline).
std::string telemetryCsvRow(const telemetry::TelemetryRecord& record);

/// The header for any list of column names / a row for any values: what the two above (and the
/// binary reader's conversion) are made of.
std::string csvHeaderOf(std::span<const std::string> names);
void appendCsvRow(std::string& out, std::span<const double> values);

/// The record's values in visitFields() order (resizes `out` to the field count).
void telemetryValues(const telemetry::TelemetryRecord& record, std::vector<double>& out);
/// The field names in visitFields() order.
std::vector<std::string> telemetryFieldNames();

}  // namespace walker::app
