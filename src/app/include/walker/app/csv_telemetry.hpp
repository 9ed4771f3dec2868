#pragma once
// Telemetry records to a CSV file: a header from visitFields(), then one row per record with
// shortest round-trip number formatting (std::to_chars), so equal runs give equal bytes.
#include <memory>
#include <string>

#include "walker/telemetry/telemetry_record.hpp"

namespace walker::app {

class CsvFile;

class CsvTelemetryWriter final : public telemetry::TelemetrySink {
 public:
  /// Throws std::runtime_error naming the path when the file cannot be created.
  explicit CsvTelemetryWriter(const std::string& path);
  ~CsvTelemetryWriter() override;
  CsvTelemetryWriter(const CsvTelemetryWriter&) = delete;
  CsvTelemetryWriter& operator=(const CsvTelemetryWriter&) = delete;

  void publish(const telemetry::TelemetryRecord& record) override;
  /// Flushes and closes; throws if anything could not be written (disk full, I/O error).
  void close();

 private:
  std::unique_ptr<CsvFile> file_;
};

/// The CSV header line (no newline), for tools and tests.
std::string telemetryCsvHeader();
/// One record as a CSV row (no newline).
std::string telemetryCsvRow(const telemetry::TelemetryRecord& record);

}  // namespace walker::app
