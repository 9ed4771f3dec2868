#pragma once
// The binary telemetry format (".wtl", docs/telemetry.md): a self-describing header (signature,
// version, the field names as visitFields() lists them), then blocks of fixed-size records of
// little-endian float64, each block with its record count, the index of its first record and a
// CRC-32. A reader needs no compiled-in field list; a torn last block (the writer was killed, or
// the disk filled) is ignored and reported, a damaged block is skipped — the reader finds the
// next intact one — and reported with the records it cost; nothing is ever misread.
#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "walker/app/telemetry_file.hpp"

namespace walker::app {

namespace wtl {
/// PNG-style signature: a non-ASCII first byte, then CR LF, ^Z, LF, so a file mangled by a text
/// transfer (line endings, 7-bit) or typed to a terminal is recognised as such.
inline constexpr std::uint8_t kSignature[8] = {0x89, 'W', 'T', 'L', '\r', '\n', 0x1A, '\n'};
inline constexpr std::uint32_t kVersion = 1;
inline constexpr std::uint8_t kBlockMarker[4] = {'W', 'T', 'L', 'B'};
inline constexpr std::size_t kHeaderFixedBytes = 24;  // signature .. block_records
inline constexpr std::size_t kBlockHeaderBytes = 16;  // marker, record count, first record
inline constexpr std::size_t kCrcBytes = 4;
/// Largest block a reader accepts: bounds its memory before the CRC has vouched for a count.
inline constexpr std::uint32_t kMaxBlockRecords = 65536;
inline constexpr std::uint32_t kMaxHeaderBytes = 1 << 20;
/// ... and its bytes (a damaged count must not make it allocate gigabytes).
inline constexpr std::uint64_t kMaxBlockBytes = std::uint64_t{256} << 20;
}  // namespace wtl

class CommittedFile;

class BinaryTelemetryWriter final : public TelemetryFileWriter {
 public:
  /// Throws std::runtime_error naming the path when the file cannot be created, and
  /// std::invalid_argument for block_records outside 1..wtl::kMaxBlockRecords.
  explicit BinaryTelemetryWriter(const std::string& path, TelemetryFileOptions options = {});
  ~BinaryTelemetryWriter() override;
  BinaryTelemetryWriter(const BinaryTelemetryWriter&) = delete;
  BinaryTelemetryWriter& operator=(const BinaryTelemetryWriter&) = delete;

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
  std::size_t fields_ = 0;
  std::size_t block_records_ = 0;
  std::vector<std::uint8_t> block_;  // block header, then the records so far
  std::size_t in_block_ = 0;
  std::uint64_t written_ = 0;
  std::uint64_t lost_ = 0;
  bool closed_ = false;
  std::vector<double> values_;
};

/// A file that is not telemetry this reader can read: wrong signature, empty, a format version
/// from the future, a damaged or truncated header. The message names the file and the reason.
class TelemetryFormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One stretch of a file the reader could not use.
struct TelemetryDamage {
  enum class Kind {
    kTruncatedTail,  // the last block is unfinished: the writer stopped mid-write
    kCorrupt,        // bytes that are not an intact block (CRC mismatch, no block marker, ...)
  };
  Kind kind = Kind::kCorrupt;
  std::uint64_t offset = 0;
  std::uint64_t bytes = 0;
  std::optional<std::uint64_t> records_lost;  // known from the record indices around it
  std::string reason;
};

struct TelemetryReadReport {
  std::uint32_t version = 0;
  std::size_t fields = 0;
  std::uint64_t blocks = 0;   // intact blocks read
  std::uint64_t records = 0;  // records in them
  std::vector<TelemetryDamage> damage;

  bool truncated() const noexcept;  // an unfinished last block was ignored
  bool corrupt() const noexcept;    // some stretch was damaged
  /// What was read and what was not, one line each, prefixed with `path`.
  std::string describe(const std::string& path) const;
};

class BinaryTelemetryReader {
 public:
  /// Opens and checks the header. Throws std::runtime_error naming the path when it cannot be
  /// opened, TelemetryFormatError when it is not readable telemetry.
  explicit BinaryTelemetryReader(const std::string& path);
  ~BinaryTelemetryReader();
  BinaryTelemetryReader(const BinaryTelemetryReader&) = delete;
  BinaryTelemetryReader& operator=(const BinaryTelemetryReader&) = delete;

  const std::vector<std::string>& fieldNames() const noexcept { return names_; }

  /// The next intact block: `records` records of fieldNames().size() values each, row-major, in
  /// `values`. False at the end of the file. Throws std::runtime_error on a read error.
  bool nextBlock(std::vector<double>& values, std::size_t& records);

  /// What was read so far; complete once nextBlock() has returned false.
  const TelemetryReadReport& report() const noexcept { return report_; }

 private:
  struct Candidate;
  Candidate blockAt(std::uint64_t offset);
  std::optional<std::uint64_t> nextIntactBlockAfter(std::uint64_t offset);
  void damaged(TelemetryDamage::Kind kind, std::uint64_t from, std::uint64_t to,
               std::string reason);
  std::size_t readAt(std::uint64_t offset, void* into, std::size_t size);

  std::string path_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
  std::uint64_t position_ = 0;
  std::uint64_t next_record_ = 0;  // the first record index the next block should have
  std::vector<std::string> names_;
  std::vector<std::uint8_t> buffer_;
  TelemetryReadReport report_;
};

/// Reads the rest of `reader`'s file and writes the CSV that CsvTelemetryWriter writes for the
/// same records (byte for byte) to `out`. Throws std::runtime_error on a read error or when
/// `out` fails.
TelemetryReadReport convertTelemetryToCsv(BinaryTelemetryReader& reader, std::ostream& out);

}  // namespace walker::app
