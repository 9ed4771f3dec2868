#pragma once
// Any record with a visitFields() (telemetry::TelemetryRecord, sim::TruthRecord) as CSV: a
// header from the field names, then one row per record in shortest round-trip number form
// (std::to_chars), so equal runs give equal bytes.
#include <charconv>
#include <cstdio>
#include <string>

namespace walker::app {

template <typename Record>
std::string csvHeader() {
  std::string out;
  visitFields(Record{}, [&](const char* name, double) {
    if (!out.empty()) out += ',';
    out += name;
  });
  return out;
}

template <typename Record>
std::string csvRow(const Record& record) {
  std::string out;
  out.reserve(512);
  bool first = true;
  visitFields(record, [&](const char*, double v) {
    if (!first) out += ',';
    first = false;
    char buf[32];
    const auto res = std::to_chars(buf, buf + sizeof buf, v);
    out.append(buf, res.ptr);
  });
  return out;
}

/// A CSV file of lines; close() reports (throws std::runtime_error naming the path) if anything
/// could not be written.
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
