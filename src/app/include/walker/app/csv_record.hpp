#pragma once
// Any record with a visitFields() (sim::TruthRecord, telemetry::TelemetryRecord) as CSV, in the
// same number format as the telemetry writer (csv_telemetry.hpp: shortest round trip), and a
// plain CSV file of such records (the simulator's truth beside a run's telemetry).
#include <cstdio>
#include <string>
#include <vector>

#include "walker/app/csv_telemetry.hpp"

namespace walker::app {

template <typename Record>
std::string csvHeader() {
  std::vector<std::string> names;
  visitFields(Record{}, [&](const char* name, double) { names.emplace_back(name); });
  return csvHeaderOf(names);
}

template <typename Record>
std::string csvRow(const Record& record) {
  std::vector<double> values;
  visitFields(record, [&](const char*, double v) { values.push_back(v); });
  std::string out;
  appendCsvRow(out, values);
  return out;
}

/// A CSV file of lines; close() throws std::runtime_error naming the path if anything could
/// not be written.
class CsvFile {
 public:
  /// Creates `path` and writes `header`; throws std::runtime_error naming the path.
  CsvFile(const std::string& path, const std::string& header);
  ~CsvFile();
  CsvFile(const CsvFile&) = delete;
  CsvFile& operator=(const CsvFile&) = delete;
  void writeLine(const std::string& line);
  void close();

 private:
  std::FILE* file_ = nullptr;
  std::string path_;
  bool failed_ = false;
};

template <typename Record>
class CsvRecordWriter {
 public:
  explicit CsvRecordWriter(const std::string& path) : file_(path, csvHeader<Record>()) {}
  void write(const Record& r) { file_.writeLine(csvRow(r)); }
  void close() { file_.close(); }

 private:
  CsvFile file_;
};

}  // namespace walker::app
