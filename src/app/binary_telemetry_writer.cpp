// BinaryTelemetryWriter and the format chooser. Layout: docs/telemetry.md, binary_telemetry.hpp.
#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <limits>
#include <span>
#include <stdexcept>

#include "committed_file.hpp"
#include "walker/app/binary_telemetry.hpp"
#include "walker/app/csv_telemetry.hpp"
#include "walker/app/mcap_telemetry.hpp"
#include "walker/protocol/bytes.hpp"

namespace walker::app {

namespace {

std::uint32_t crcOf(std::span<const std::uint8_t> bytes) {
  return static_cast<std::uint32_t>(
      crc32(0L, bytes.data(), static_cast<uInt>(bytes.size())));  // zlib: CRC-32/ISO-HDLC
}

void appendU32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  const std::size_t at = out.size();
  out.resize(at + 4);
  protocol::putU32(out, at, v);
}

/// Signature, version, header size, field count, block size, the names, CRC.
std::vector<std::uint8_t> encodeHeader(const std::vector<std::string>& names,
                                       std::size_t block_records) {
  std::vector<std::uint8_t> h(std::begin(wtl::kSignature), std::end(wtl::kSignature));
  appendU32(h, wtl::kVersion);
  appendU32(h, 0);  // header size, filled in below
  appendU32(h, static_cast<std::uint32_t>(names.size()));
  appendU32(h, static_cast<std::uint32_t>(block_records));
  for (const std::string& name : names) {
    const std::size_t at = h.size();
    h.resize(at + 2);
    protocol::putU16(h, at, static_cast<std::uint16_t>(name.size()));
    h.insert(h.end(), name.begin(), name.end());
  }
  protocol::putU32(h, 12, static_cast<std::uint32_t>(h.size() + wtl::kCrcBytes));
  appendU32(h, crcOf(h));
  return h;
}

}  // namespace

BinaryTelemetryWriter::BinaryTelemetryWriter(const std::string& path, TelemetryFileOptions options)
    : path_(path), block_records_(options.block_records) {
  if (block_records_ < 1 || block_records_ > wtl::kMaxBlockRecords)
    throw std::invalid_argument("telemetry block_records must be in 1.." +
                                std::to_string(wtl::kMaxBlockRecords) + ", got " +
                                std::to_string(block_records_));
  const std::vector<std::string> names = telemetryFieldNames();
  for (const std::string& name : names)
    if (name.empty() || name.size() > std::numeric_limits<std::uint16_t>::max())
      throw std::logic_error("telemetry field name \"" + name + "\" cannot be stored");
  fields_ = names.size();
  const std::vector<std::uint8_t> header = encodeHeader(names, block_records_);
  block_.reserve(wtl::kBlockHeaderBytes + block_records_ * fields_ * 8 + wtl::kCrcBytes);
  block_.resize(wtl::kBlockHeaderBytes);
  file_ = std::make_unique<CommittedFile>(path, std::move(options.on_error));
  // At once, so the file is valid telemetry (of no records) from the start; a failure here is
  // a failure like any later one: reported, and every record counted as lost.
  file_->append(header.data(), header.size());
}

BinaryTelemetryWriter::~BinaryTelemetryWriter() {
  // Without close(): what was written still reaches the file (failures were reported).
  if (!closed_) {
    flush();
    file_->close();
  }
}

const std::string& BinaryTelemetryWriter::error() const {
  return file_->error();
}

void BinaryTelemetryWriter::write(const telemetry::TelemetryRecord& record) {
  if (file_->failed() || closed_) {
    ++lost_;
    return;
  }
  telemetryValues(record, values_);
  const std::size_t at = block_.size();
  block_.resize(at + fields_ * 8);
  for (std::size_t i = 0; i < fields_; ++i)
    protocol::putF64(block_, at + 8 * i, values_[i]);
  if (++in_block_ == block_records_) flush();
}

void BinaryTelemetryWriter::flush() {
  if (in_block_ == 0) return;
  // Marker, count, index of the first record, the records, CRC over all of it.
  std::copy(std::begin(wtl::kBlockMarker), std::end(wtl::kBlockMarker), block_.begin());
  protocol::putU32(block_, 4, static_cast<std::uint32_t>(in_block_));
  protocol::putU64(block_, 8, written_);
  appendU32(block_, crcOf(block_));
  if (file_->append(block_.data(), block_.size())) {
    written_ += in_block_;
  } else {
    lost_ += in_block_;
  }
  block_.resize(wtl::kBlockHeaderBytes);
  in_block_ = 0;
}

void BinaryTelemetryWriter::close() {
  if (closed_) return;
  closed_ = true;
  flush();
  const bool ok = file_->close();
  if (lost_ > 0)
    throw std::runtime_error(path_ + ": " + std::to_string(lost_) +
                             " telemetry records could not be written (" + file_->error() + ")");
  if (!ok) throw std::runtime_error(file_->error());
}

std::unique_ptr<TelemetryFileWriter> openTelemetryFile(const std::string& path,
                                                       TelemetryFileOptions options) {
  std::string suffix = path.size() >= 4 ? path.substr(path.size() - 4) : "";
  std::transform(suffix.begin(), suffix.end(), suffix.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (suffix == ".csv") return std::make_unique<CsvTelemetryWriter>(path, options);
  std::string mcap = path.size() >= 5 ? path.substr(path.size() - 5) : "";
  std::transform(mcap.begin(), mcap.end(), mcap.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (mcap == ".mcap") return std::make_unique<McapTelemetryWriter>(path, std::move(options));
  return std::make_unique<BinaryTelemetryWriter>(path, std::move(options));
}

}  // namespace walker::app
