// BinaryTelemetryReader: header checks, block verification, resynchronisation after damage, and
// the conversion to CSV. Layout: docs/telemetry.md, binary_telemetry.hpp.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ostream>
#include <span>

#include "walker/app/binary_telemetry.hpp"
#include "walker/app/csv_telemetry.hpp"
#include "walker/protocol/bytes.hpp"

namespace walker::app {

namespace {

std::uint32_t crcOf(std::span<const std::uint8_t> bytes) {
  return static_cast<std::uint32_t>(crc32(0L, bytes.data(), static_cast<uInt>(bytes.size())));
}

std::uint64_t blockBytes(std::size_t fields, std::uint64_t records) {
  return wtl::kBlockHeaderBytes + records * fields * 8 + wtl::kCrcBytes;
}

// Resynchronisation reads the file in windows of this size while it looks for a block marker.
constexpr std::size_t kScanWindow = std::size_t{64} * 1024;

}  // namespace

/// What is at an offset: an intact block (records > 0), or why not.
struct BinaryTelemetryReader::Candidate {
  std::uint32_t records = 0;
  std::uint64_t first_record = 0;
  std::uint64_t bytes = 0;
  bool unfinished = false;  // a block's start that the end of the file cuts off
  std::string reason;
};

BinaryTelemetryReader::BinaryTelemetryReader(const std::string& path) : path_(path) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw std::runtime_error(path + ": cannot open: " + std::strerror(errno));
  struct stat st {};
  if (fstat(fd_, &st) != 0) throw std::runtime_error(path + ": " + std::strerror(errno));
  size_ = static_cast<std::uint64_t>(st.st_size);
  const auto refuse = [&](const std::string& why) {
    throw TelemetryFormatError(path + ": " + why);
  };
  if (size_ == 0) refuse("empty file: not walker telemetry (no header)");

  std::uint8_t fixed[wtl::kHeaderFixedBytes] = {};
  const std::size_t got = readAt(0, fixed, sizeof fixed);
  const std::size_t compared = std::min(got, sizeof wtl::kSignature);
  if (std::memcmp(fixed, wtl::kSignature, compared) != 0)
    refuse("not a walker telemetry file (no .wtl signature at its start)");
  if (got < sizeof fixed)
    refuse("truncated header: " + std::to_string(size_) + " bytes, a header needs more");
  const std::span<const std::uint8_t> f(fixed);
  report_.version = protocol::getU32(f, 8);
  if (report_.version > wtl::kVersion)
    refuse("format version " + std::to_string(report_.version) +
           " is newer than this reader understands (" + std::to_string(wtl::kVersion) +
           "): use the walkerctl of the walkerd that wrote it");
  if (report_.version == 0) refuse("damaged header: format version 0");
  const std::uint32_t header_bytes = protocol::getU32(f, 12);
  const std::uint32_t fields = protocol::getU32(f, 16);
  const std::uint32_t block_records = protocol::getU32(f, 20);
  if (header_bytes < wtl::kHeaderFixedBytes + wtl::kCrcBytes || header_bytes > wtl::kMaxHeaderBytes)
    refuse("damaged header: impossible header size " + std::to_string(header_bytes));
  if (header_bytes > size_)
    refuse("truncated header: " + std::to_string(size_) + " bytes, the header alone has " +
           std::to_string(header_bytes));
  std::vector<std::uint8_t> header(header_bytes);
  readAt(0, header.data(), header.size());
  const std::span<const std::uint8_t> h(header);
  if (crcOf(h.first(header_bytes - wtl::kCrcBytes)) != protocol::getU32(h, header_bytes - 4))
    refuse("damaged header: CRC mismatch (the field list cannot be trusted)");
  if (fields == 0 || block_records == 0 || block_records > wtl::kMaxBlockRecords ||
      blockBytes(fields, block_records) > wtl::kMaxBlockBytes)
    refuse("damaged header: " + std::to_string(fields) + " fields, " +
           std::to_string(block_records) + " records per block");
  std::size_t at = wtl::kHeaderFixedBytes;
  for (std::uint32_t i = 0; i < fields; ++i) {
    if (at + 2 > header_bytes - wtl::kCrcBytes) refuse("damaged header: field list overruns it");
    const std::size_t length = protocol::getU16(h, at);
    at += 2;
    if (length == 0 || at + length > header_bytes - wtl::kCrcBytes)
      refuse("damaged header: field name " + std::to_string(i) + " overruns it");
    names_.emplace_back(reinterpret_cast<const char*>(header.data() + at), length);
    at += length;
  }
  if (at != header_bytes - wtl::kCrcBytes) refuse("damaged header: bytes after the field list");
  report_.fields = fields;
  position_ = header_bytes;
}

BinaryTelemetryReader::~BinaryTelemetryReader() {
  if (fd_ >= 0) ::close(fd_);
}

std::size_t BinaryTelemetryReader::readAt(std::uint64_t offset, void* into, std::size_t size) {
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n =
        pread(fd_, static_cast<char*>(into) + done, size - done, static_cast<off_t>(offset + done));
    if (n == 0) break;
    if (n < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(path_ + ": read error at byte " + std::to_string(offset + done) +
                               ": " + std::strerror(errno));
    }
    done += static_cast<std::size_t>(n);
  }
  return done;
}

BinaryTelemetryReader::Candidate BinaryTelemetryReader::blockAt(std::uint64_t offset) {
  Candidate c;
  const std::uint64_t left = size_ - offset;
  std::uint8_t head[wtl::kBlockHeaderBytes] = {};
  const std::size_t got =
      readAt(offset, head,
             static_cast<std::size_t>(std::min<std::uint64_t>(left, wtl::kBlockHeaderBytes)));
  if (std::memcmp(head, wtl::kBlockMarker, std::min(got, sizeof wtl::kBlockMarker)) != 0) {
    c.reason = "no block marker";
    return c;
  }
  if (got < wtl::kBlockHeaderBytes) {
    c.unfinished = true;
    c.reason = "the file ends inside a block header";
    return c;
  }
  const std::uint32_t records = protocol::getU32(head, 4);
  if (records == 0 || records > wtl::kMaxBlockRecords) {
    c.reason = "impossible record count " + std::to_string(records);
    return c;
  }
  c.bytes = blockBytes(names_.size(), records);
  c.first_record = protocol::getU64(head, 8);
  if (c.bytes > wtl::kMaxBlockBytes) {
    c.reason = "impossible block size of " + std::to_string(c.bytes) + " bytes";
    return c;
  }
  if (c.bytes > left) {
    c.unfinished = true;
    c.reason = "the file ends inside a block (" + std::to_string(left) + " of " +
               std::to_string(c.bytes) + " bytes)";
    return c;
  }
  buffer_.resize(static_cast<std::size_t>(c.bytes));
  readAt(offset, buffer_.data(), buffer_.size());
  const std::span<const std::uint8_t> b(buffer_);
  if (crcOf(b.first(b.size() - wtl::kCrcBytes)) != protocol::getU32(b, b.size() - 4)) {
    c.reason = "CRC mismatch";
    return c;
  }
  c.records = records;
  return c;
}

std::optional<std::uint64_t> BinaryTelemetryReader::nextIntactBlockAfter(std::uint64_t offset) {
  std::vector<std::uint8_t> window(kScanWindow);
  for (std::uint64_t from = offset + 1; from < size_;) {
    const std::size_t got = readAt(from, window.data(), window.size());
    const auto end = window.begin() + static_cast<long>(got);
    for (auto it = window.begin(); it != end; ++it) {
      it = std::search(it, end, std::begin(wtl::kBlockMarker), std::end(wtl::kBlockMarker));
      if (it == end) break;
      const std::uint64_t at = from + static_cast<std::uint64_t>(it - window.begin());
      if (blockAt(at).records > 0) return at;
    }
    // Overlap the windows by the marker's length minus one, so no marker is missed.
    if (got < sizeof wtl::kBlockMarker) break;
    from += got - (sizeof wtl::kBlockMarker - 1);
  }
  return std::nullopt;
}

void BinaryTelemetryReader::damaged(TelemetryDamage::Kind kind, std::uint64_t from,
                                    std::uint64_t to, std::string reason) {
  TelemetryDamage d;
  d.kind = kind;
  d.offset = from;
  d.bytes = to - from;
  d.reason = std::move(reason);
  report_.damage.push_back(std::move(d));
}

bool BinaryTelemetryReader::nextBlock(std::vector<double>& values, std::size_t& records) {
  while (position_ < size_) {
    Candidate c = blockAt(position_);
    if (c.records == 0) {
      const std::optional<std::uint64_t> next = nextIntactBlockAfter(position_);
      if (next) {
        damaged(TelemetryDamage::Kind::kCorrupt, position_, *next, c.reason);
        position_ = *next;  // its record index tells how many records the damage cost
        continue;
      }
      // Nothing intact after it: a torn last write, or damage at the very end.
      damaged(
          c.unfinished ? TelemetryDamage::Kind::kTruncatedTail : TelemetryDamage::Kind::kCorrupt,
          position_, size_, c.reason);
      position_ = size_;
      break;
    }
    if (c.first_record < next_record_) {
      // Intact but repeating records already read (files concatenated, a writer bug).
      damaged(TelemetryDamage::Kind::kCorrupt, position_, position_ + c.bytes,
              "block repeats records " + std::to_string(c.first_record) + ".." +
                  std::to_string(c.first_record + c.records - 1) + " where record " +
                  std::to_string(next_record_) + " was due");
      report_.damage.back().records_lost = 0;
      position_ += c.bytes;
      continue;
    }
    const std::uint64_t missing = c.first_record - next_record_;
    const bool after_damage =
        !report_.damage.empty() &&
        report_.damage.back().offset + report_.damage.back().bytes == position_;
    if (after_damage) {
      report_.damage.back().records_lost = missing;
    } else if (missing > 0) {
      damaged(TelemetryDamage::Kind::kCorrupt, position_, position_,
              "records " + std::to_string(next_record_) + ".." +
                  std::to_string(c.first_record - 1) + " are missing before this block");
      report_.damage.back().records_lost = missing;
    }
    const std::size_t n = names_.size() * c.records;
    values.resize(n);
    const std::span<const std::uint8_t> b(buffer_);
    for (std::size_t i = 0; i < n; ++i)
      values[i] = protocol::getF64(b, wtl::kBlockHeaderBytes + 8 * i);
    records = c.records;
    next_record_ = c.first_record + c.records;
    position_ += c.bytes;
    ++report_.blocks;
    report_.records += c.records;
    return true;
  }
  return false;
}

bool TelemetryReadReport::truncated() const noexcept {
  return std::any_of(damage.begin(), damage.end(), [](const TelemetryDamage& d) {
    return d.kind == TelemetryDamage::Kind::kTruncatedTail;
  });
}

bool TelemetryReadReport::corrupt() const noexcept {
  return std::any_of(damage.begin(), damage.end(), [](const TelemetryDamage& d) {
    return d.kind == TelemetryDamage::Kind::kCorrupt;
  });
}

std::string TelemetryReadReport::describe(const std::string& path) const {
  std::string out = path + ": " + std::to_string(records) + " records (" + std::to_string(fields) +
                    " fields) in " + std::to_string(blocks) + " intact blocks, format version " +
                    std::to_string(version) + "\n";
  for (const TelemetryDamage& d : damage) {
    const std::string where = " at byte " + std::to_string(d.offset) + " (" +
                              std::to_string(d.bytes) + " bytes): " + d.reason;
    out += path;
    if (d.kind == TelemetryDamage::Kind::kTruncatedTail) {
      out += ": truncated: an unfinished last block ignored";
      out += where;
      out += " — the writer stopped mid-write (killed, or the disk filled)\n";
    } else {
      out += ": corrupt: skipped";
      out += where;
      out += d.records_lost ? "; " + std::to_string(*d.records_lost) + " records lost\n"
                            : std::string("; records lost unknown (nothing intact after it)\n");
    }
  }
  return out;
}

TelemetryReadReport convertTelemetryToCsv(BinaryTelemetryReader& reader, std::ostream& out) {
  out << csvHeaderOf(reader.fieldNames()) << '\n';
  const std::size_t fields = reader.fieldNames().size();
  std::vector<double> values;
  std::size_t records = 0;
  std::string rows;
  while (reader.nextBlock(values, records)) {
    rows.clear();
    for (std::size_t r = 0; r < records; ++r) {
      appendCsvRow(rows, std::span<const double>(values).subspan(r * fields, fields));
      rows += '\n';
    }
    out << rows;
    if (!out) throw std::runtime_error("writing the CSV failed");
  }
  out.flush();
  if (!out) throw std::runtime_error("writing the CSV failed");
  return reader.report();
}

}  // namespace walker::app
