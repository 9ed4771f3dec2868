#include "walker/app/csv_telemetry.hpp"

#include <charconv>
#include <stdexcept>

#include "committed_file.hpp"

namespace walker::app {

namespace {
// Rows are handed to the file in chunks of about this size (whole rows only).
constexpr std::size_t kChunkBytes = std::size_t{64} * 1024;
}  // namespace

std::string csvHeaderOf(std::span<const std::string> names) {
  std::string out;
  for (const std::string& name : names) {
    if (!out.empty()) out += ',';
    out += name;
  }
  return out;
}

void appendCsvRow(std::string& out, std::span<const double> values) {
  bool first = true;
  for (const double v : values) {
    if (!first) out += ',';
    first = false;
    char buf[32];
    const auto res = std::to_chars(buf, buf + sizeof buf, v);
    out.append(buf, res.ptr);
  }
}

void telemetryValues(const telemetry::TelemetryRecord& record, std::vector<double>& out) {
  out.clear();
  telemetry::visitFields(record, [&](const char*, double v) { out.push_back(v); });
}

std::vector<std::string> telemetryFieldNames() {
  std::vector<std::string> names;
  telemetry::visitFields(telemetry::TelemetryRecord{},
                         [&](const char* name, double) { names.emplace_back(name); });
  return names;
}

std::string telemetryCsvHeader() {
  return csvHeaderOf(telemetryFieldNames());
}

std::string telemetryCsvRow(const telemetry::TelemetryRecord& record) {
  std::vector<double> values;
  telemetryValues(record, values);
  std::string out;
  out.reserve(512);
  appendCsvRow(out, values);
  return out;
}

CsvTelemetryWriter::CsvTelemetryWriter(const std::string& path, const TelemetryFileOptions& options)
    : path_(path), file_(std::make_unique<CommittedFile>(path, options.on_error)) {
  const std::string header = telemetryCsvHeader() + "\n";
  file_->append(header.data(), header.size());  // a failure is reported like any later one
  pending_.reserve(kChunkBytes + 4096);
}

CsvTelemetryWriter::~CsvTelemetryWriter() {
  // Without close(): what was written still reaches the file (failures were reported).
  if (!closed_) {
    flush();
    file_->close();
  }
}

const std::string& CsvTelemetryWriter::error() const {
  return file_->error();
}

void CsvTelemetryWriter::write(const telemetry::TelemetryRecord& record) {
  if (file_->failed() || closed_) {
    ++lost_;
    return;
  }
  telemetryValues(record, values_);
  appendCsvRow(pending_, values_);
  pending_ += '\n';
  ++pending_records_;
  if (pending_.size() >= kChunkBytes) flush();
}

void CsvTelemetryWriter::flush() {
  if (pending_.empty()) return;
  if (file_->append(pending_.data(), pending_.size())) {
    written_ += pending_records_;
  } else {
    lost_ += pending_records_;
  }
  pending_.clear();
  pending_records_ = 0;
}

void CsvTelemetryWriter::close() {
  if (closed_) return;
  closed_ = true;
  flush();
  const bool ok = file_->close();
  if (lost_ > 0)
    throw std::runtime_error(path_ + ": " + std::to_string(lost_) +
                             " telemetry records could not be written (" + file_->error() + ")");
  if (!ok) throw std::runtime_error(file_->error());
}

}  // namespace walker::app
