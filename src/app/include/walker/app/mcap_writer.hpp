#pragma once
// An MCAP file being written (https://mcap.dev/spec, major version 0; docs/telemetry.md, "MCAP
// recordings"). The format is small and public and no MCAP library is packaged for Debian, so
// this is the project's own: the records the spec defines, nothing else.
//
// Layout it writes: magic, Header, then at once the Schema, Channel and Metadata records (so a
// file cut off anywhere after its first write already says what it holds), then Chunks — each
// chunk's messages compressed with zstd, followed by its Message Index records — and on close()
// Data End, the summary (schemas, channels, statistics, chunk and metadata indexes), the summary
// offsets, Footer and magic. A viewer seeks through the chunk index at once; a reader that
// streams (ours, @mcap/core's McapStreamReader) needs no summary, so a file killed mid-run is
// readable up to its last complete chunk.
//
// Failure model (as CommittedFile): a chunk and its message indexes go to the file in one
// write(2); a failed write is cut back off, writing stops, every message from then on is
// counted as lost and the error is reported once. Not thread-safe: one writer thread.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace walker::app {

class CommittedFile;

namespace mcap {
inline constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
enum class Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};
/// Record header: opcode (1) and content length (8).
inline constexpr std::size_t kRecordHeaderBytes = 9;
}  // namespace mcap

struct McapWriterOptions {
  std::string compression = "zstd";  // "zstd" or "" (none)
  int zstd_level = 3;                // zstd's default: ~4x faster than level 9 at ~90 % its ratio
  /// A chunk is closed when its uncompressed records reach this size, or its messages span
  /// chunk_ns of log time, or flush() is called: the most a crash can cost.
  std::size_t chunk_bytes = std::size_t{1} << 20;
  std::uint64_t chunk_ns = 1'000'000'000;
  /// fdatasync after every chunk: a power cut then loses at most the chunk being filled (and
  /// what the disk itself had not stored), not everything still in the page cache.
  bool sync_chunks = true;
  std::string profile;  // "" : no ROS profile (the messages are JSON)
  std::string library = "walkerd";
  /// Called once with the reason at the first failure; empty: spdlog::error.
  std::function<void(const std::string& message)> on_error;
};

using McapMetadata = std::map<std::string, std::string>;

class McapWriter {
 public:
  /// Creates (truncates) `path` and writes magic and Header. Throws std::runtime_error naming
  /// the path when it cannot be created; std::invalid_argument for an unknown compression.
  McapWriter(const std::string& path, McapWriterOptions options);
  ~McapWriter();
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  /// Written to the file at once (outside any chunk); ids from 1.
  std::uint16_t addSchema(const std::string& name, const std::string& encoding,
                          const std::string& data);
  std::uint16_t addChannel(std::uint16_t schema_id, const std::string& topic,
                           const std::string& message_encoding, const McapMetadata& metadata = {});
  void addMetadata(const std::string& name, const McapMetadata& metadata);

  /// Into the open chunk (closed first when it is full or spans chunk_ns). Never throws.
  void message(std::uint16_t channel, std::uint64_t log_time_ns, std::string_view data) noexcept;
  /// A message of `channel` that could not be made (the caller ran out of memory formatting
  /// it): counted as lost like one the file refused. Never throws.
  void lose(std::uint16_t channel) noexcept;
  /// The open chunk to the file now.
  void flush() noexcept;
  /// flush(), Data End, summary, Footer, magic, fsync, close. False when anything failed;
  /// later calls are no-ops.
  bool close() noexcept;

  std::uint64_t messagesWritten() const noexcept { return written_; }
  std::uint64_t messagesLost() const noexcept { return lost_; }
  /// One channel's messages in the file / lost (a failed write, a refused message).
  std::uint64_t written(std::uint16_t channel) const noexcept;
  std::uint64_t lost(std::uint16_t channel) const noexcept;
  /// Bytes in the file (complete records only) and the uncompressed bytes of its chunks.
  std::uint64_t bytes() const noexcept;
  std::uint64_t uncompressedBytes() const noexcept { return uncompressed_; }
  std::uint64_t chunks() const noexcept { return chunk_index_.size(); }
  bool failed() const noexcept;
  const std::string& error() const noexcept;
  const std::string& path() const noexcept { return path_; }

 private:
  struct Channel {
    std::uint16_t id;
    std::vector<std::uint8_t> record;  // its Channel record, for the summary
    std::vector<std::uint64_t> index;  // this chunk's (log time, offset) pairs
    std::uint64_t count = 0;           // messages in the file
    std::uint64_t lost = 0;
    std::uint64_t in_chunk = 0;
    std::uint32_t sequence = 0;
  };
  bool append(const std::vector<std::uint8_t>& bytes) noexcept;
  void closeChunk() noexcept;
  void writeSummary() noexcept;

  std::string path_;
  McapWriterOptions options_;
  std::unique_ptr<CommittedFile> file_;
  std::uint32_t data_crc_ = 0;                      // of every byte before Data End
  std::vector<std::vector<std::uint8_t>> schemas_;  // their records, for the summary
  std::vector<Channel> channels_;
  std::vector<std::vector<std::uint8_t>> metadata_index_;
  std::vector<std::vector<std::uint8_t>> chunk_index_;
  std::vector<std::uint8_t> chunk_records_;  // the open chunk's uncompressed records
  std::vector<std::uint8_t> out_;            // a chunk (compressed) and its message indexes
  void* zstd_ = nullptr;                     // ZSTD_CCtx, reused for every chunk
  std::uint64_t chunk_messages_ = 0;
  std::uint64_t chunk_start_ns_ = 0, chunk_end_ns_ = 0;
  std::uint64_t start_ns_ = 0, end_ns_ = 0;
  std::uint64_t written_ = 0, lost_ = 0, uncompressed_ = 0;
  bool closed_ = false;
};

}  // namespace walker::app
