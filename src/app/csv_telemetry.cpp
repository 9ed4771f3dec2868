#include "walker/app/csv_telemetry.hpp"

#include <cerrno>
#include <charconv>
#include <cstring>
#include <stdexcept>

namespace walker::app {

std::string telemetryCsvHeader() {
  std::string out;
  telemetry::visitFields(telemetry::TelemetryRecord{}, [&](const char* name, double) {
    if (!out.empty()) out += ',';
    out += name;
  });
  return out;
}

std::string telemetryCsvRow(const telemetry::TelemetryRecord& record) {
  std::string out;
  out.reserve(512);
  bool first = true;
  telemetry::visitFields(record, [&](const char*, double v) {
    if (!first) out += ',';
    first = false;
    char buf[32];
    const auto res = std::to_chars(buf, buf + sizeof buf, v);
    out.append(buf, res.ptr);
  });
  return out;
}

CsvTelemetryWriter::CsvTelemetryWriter(const std::string& path) : path_(path) {
  file_ = std::fopen(path.c_str(), "w");
  if (file_ == nullptr)
    throw std::runtime_error(path + ": cannot create telemetry file: " + std::strerror(errno));
  const std::string header = telemetryCsvHeader() + "\n";
  failed_ = std::fputs(header.c_str(), file_) < 0;
}

CsvTelemetryWriter::~CsvTelemetryWriter() {
  if (file_ != nullptr) std::fclose(file_);
}

void CsvTelemetryWriter::publish(const telemetry::TelemetryRecord& record) {
  if (file_ == nullptr) return;
  const std::string row = telemetryCsvRow(record) + "\n";
  failed_ = failed_ || std::fputs(row.c_str(), file_) < 0;
}

void CsvTelemetryWriter::close() {
  if (file_ == nullptr) return;
  const bool flush_failed = std::fflush(file_) != 0;
  const bool close_failed = std::fclose(file_) != 0;
  file_ = nullptr;
  if (failed_ || flush_failed || close_failed)
    throw std::runtime_error(path_ + ": error writing telemetry file");
}

}  // namespace walker::app
