#include "walker/app/csv_telemetry.hpp"

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "walker/app/csv_record.hpp"

namespace walker::app {

std::string telemetryCsvHeader() {
  return csvHeader<telemetry::TelemetryRecord>();
}

std::string telemetryCsvRow(const telemetry::TelemetryRecord& record) {
  return csvRow(record);
}

CsvFile::CsvFile(const std::string& path, const std::string& header) : path_(path) {
  file_ = std::fopen(path.c_str(), "w");
  if (file_ == nullptr)
    throw std::runtime_error(path + ": cannot create telemetry file: " + std::strerror(errno));
  writeLine(header);
}

CsvFile::~CsvFile() {
  if (file_ != nullptr) std::fclose(file_);
}

void CsvFile::writeLine(const std::string& line) {
  if (file_ == nullptr) return;
  failed_ = failed_ || std::fputs(line.c_str(), file_) < 0 || std::fputc('\n', file_) == EOF;
}

void CsvFile::close() {
  if (file_ == nullptr) return;
  const bool flush_failed = std::fflush(file_) != 0;
  const bool close_failed = std::fclose(file_) != 0;
  file_ = nullptr;
  if (failed_ || flush_failed || close_failed)
    throw std::runtime_error(path_ + ": error writing telemetry file");
}

CsvTelemetryWriter::CsvTelemetryWriter(const std::string& path)
    : file_(std::make_unique<CsvFile>(path, telemetryCsvHeader())) {}

CsvTelemetryWriter::~CsvTelemetryWriter() = default;

void CsvTelemetryWriter::publish(const telemetry::TelemetryRecord& record) {
  file_->writeLine(telemetryCsvRow(record));
}

void CsvTelemetryWriter::close() {
  file_->close();
}

}  // namespace walker::app
