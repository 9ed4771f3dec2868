// readMcap(): MCAP front to back (mcap_reader.hpp). Bounds: a record's length is checked against
// the bytes left before anything is allocated for it, and a chunk's uncompressed size against
// kMaxChunkBytes, so a damaged length cannot make the reader allocate gigabytes.
#include "walker/app/mcap_reader.hpp"

#include <zstd.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>

#include "mcap_records.hpp"

namespace walker::app {

namespace {

using mcap::FieldReader;
using mcap::Op;

constexpr std::uint64_t kMaxChunkBytes = std::uint64_t{1} << 30;

std::string hex32(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08x", v);
  return buf;
}

class Parser {
 public:
  Parser(const std::string& path, McapFile& f) : path_(path), f_(f) {}

  void run(std::span<const std::uint8_t> file) {
    std::size_t at = sizeof mcap::kMagic;
    bool seen_header = false;
    bool data_end = false;
    while (at < file.size()) {
      if (file.size() - at < mcap::kRecordHeaderBytes)  // a closed file ends in its Footer
        return stop(McapProblem::Kind::kTruncated, at,
                    "the file ends inside a record header (" + std::to_string(file.size() - at) +
                        " bytes)");
      const auto op = static_cast<Op>(file[at]);
      const std::uint64_t length = FieldReader(file.subspan(at + 1, 8)).u64();
      const std::uint64_t left = file.size() - at - mcap::kRecordHeaderBytes;
      if (file[at] == 0 && std::all_of(file.begin() + static_cast<std::ptrdiff_t>(at), file.end(),
                                       [](std::uint8_t b) { return b == 0; }))
        return stop(McapProblem::Kind::kTruncated, at,
                    "the file ends in " + std::to_string(file.size() - at) +
                        " zero bytes: blocks the file system allocated and a power cut kept "
                        "from being written; everything before is intact");
      if (!known(file[at]))
        return stop(McapProblem::Kind::kCorrupt, at,
                    "unknown record opcode " + hex32(file[at]) + " (not an MCAP record)");
      if (length > left)
        return stop(McapProblem::Kind::kTruncated, at,
                    std::string("the file ends inside a ") + name(op) + " record (" +
                        std::to_string(left) + " of its " + std::to_string(length) + " bytes)");
      const auto content = file.subspan(at + mcap::kRecordHeaderBytes, length);
      if (!seen_header && op != Op::kHeader)
        return stop(McapProblem::Kind::kCorrupt, at, "the first record is not a Header");
      seen_header = true;
      if (!record(op, content, at)) return;
      if (op == Op::kDataEnd) data_end = true;
      if (op == Op::kFooter) {
        const std::size_t end = at + mcap::kRecordHeaderBytes + length;
        if (!isMagic(file, end) || end + sizeof mcap::kMagic != file.size())
          return stop(McapProblem::Kind::kCorrupt, end, "no closing magic after the Footer");
        if (!data_end)
          return stop(McapProblem::Kind::kCorrupt, at, "a Footer without a Data End before it");
        f_.complete = true;
        return;
      }
      at += mcap::kRecordHeaderBytes + length;
    }
    stop(McapProblem::Kind::kTruncated, file.size(),
         data_end ? "the file ends after its data without a Footer"
                  : "the file ends after byte " + std::to_string(file.size()) +
                        " without its Data End: the writer did not close it (killed, or a "
                        "power cut); everything before is intact");
  }

 private:
  static bool isMagic(std::span<const std::uint8_t> file, std::size_t at) {
    return file.size() - at >= sizeof mcap::kMagic &&
           std::memcmp(file.data() + at, mcap::kMagic, sizeof mcap::kMagic) == 0;
  }
  static bool known(std::uint8_t op) { return (op >= 0x01 && op <= 0x0F) || op >= 0x80; }
  static const char* name(Op op) {
    switch (op) {
      case Op::kHeader:
        return "Header";
      case Op::kFooter:
        return "Footer";
      case Op::kSchema:
        return "Schema";
      case Op::kChannel:
        return "Channel";
      case Op::kMessage:
        return "Message";
      case Op::kChunk:
        return "Chunk";
      case Op::kMessageIndex:
        return "Message Index";
      case Op::kChunkIndex:
        return "Chunk Index";
      case Op::kMetadata:
        return "Metadata";
      case Op::kDataEnd:
        return "Data End";
      default:
        return "summary";
    }
  }

  void stop(McapProblem::Kind kind, std::uint64_t offset, const std::string& what) {
    f_.problem = McapProblem{kind, offset, what};
  }

  bool malformed(Op op, std::uint64_t at) {
    stop(McapProblem::Kind::kCorrupt, at,
         std::string(name(op)) + " record at byte " + std::to_string(at) +
             ": its fields do not fit its length");
    return false;
  }

  /// One record of the data section (or of a chunk: `in_chunk`). False: reading stops.
  bool record(Op op, std::span<const std::uint8_t> content, std::uint64_t at,
              bool in_chunk = false) {
    FieldReader r(content);
    switch (op) {
      case Op::kSchema: {
        const std::uint16_t id = r.u16();
        Schema s{r.str(), r.str(), r.str()};
        if (!r.ok()) return malformed(op, at);
        schemas_[id] = std::move(s);
        return true;
      }
      case Op::kChannel: {
        McapChannel c;
        c.id = r.u16();
        const std::uint16_t schema = r.u16();
        c.topic = r.str();
        c.message_encoding = r.str();
        r.map();
        if (!r.ok()) return malformed(op, at);
        if (auto it = schemas_.find(schema); it != schemas_.end()) {
          c.schema_name = it->second.name;
          c.schema_encoding = it->second.encoding;
          c.schema = it->second.data;
        }
        f_.channels[c.id] = std::move(c);
        return true;
      }
      case Op::kMessage: {
        McapMessage m;
        m.channel_id = r.u16();
        m.sequence = r.u32();
        m.log_time_ns = r.u64();
        m.publish_time_ns = r.u64();
        const auto data = r.rest();
        if (!r.ok()) return malformed(op, at);
        m.data.assign(data.begin(), data.end());
        f_.messages.push_back(std::move(m));
        return true;
      }
      case Op::kChunk:
        if (in_chunk) return malformed(op, at);
        return chunk(r, at);
      case Op::kMetadata: {
        std::string n = r.str();
        auto m = r.map();
        if (!r.ok()) return malformed(op, at);
        f_.metadata[n] = std::move(m);
        return true;
      }
      default:  // indexes, summary records, attachments: not needed to read the messages
        return true;
    }
  }

  bool chunk(FieldReader& r, std::uint64_t at) {
    r.u64();  // message start and end time
    r.u64();
    const std::uint64_t size = r.u64();
    const std::uint32_t crc = r.u32();
    const std::string compression = r.str();
    const std::uint64_t n = r.u64();
    const auto compressed = r.bytes(n);
    if (!r.ok()) return malformed(Op::kChunk, at);
    const std::string where = "chunk at byte " + std::to_string(at);
    if (size > kMaxChunkBytes) {
      stop(McapProblem::Kind::kCorrupt, at,
           where + ": an uncompressed size of " + std::to_string(size) + " bytes is impossible");
      return false;
    }
    std::vector<std::uint8_t> records;
    if (compression.empty()) {
      records.assign(compressed.begin(), compressed.end());
    } else if (compression == "zstd") {
      records.resize(size);
      const std::size_t got =
          ZSTD_decompress(records.data(), records.size(), compressed.data(), compressed.size());
      if (ZSTD_isError(got) != 0U || got != size) {
        stop(McapProblem::Kind::kCorrupt, at,
             where + ": zstd data damaged (" +
                 (ZSTD_isError(got) != 0U
                      ? std::string(ZSTD_getErrorName(got))
                      : std::to_string(got) + " bytes, not " + std::to_string(size)) +
                 ")");
        return false;
      }
    } else {
      stop(McapProblem::Kind::kCorrupt, at,
           where + ": compression \"" + compression + "\" is not one this reader knows (zstd)");
      return false;
    }
    if (records.size() != size) {
      stop(McapProblem::Kind::kCorrupt, at, where + ": its records are not its stated size");
      return false;
    }
    if (crc != 0 && mcap::crcOf(records) != crc) {
      stop(McapProblem::Kind::kCorrupt, at,
           where + ": CRC mismatch (records " + hex32(mcap::crcOf(records)) + ", stated " +
               hex32(crc) + ")");
      return false;
    }
    // The chunk's records, all of them before any is taken: a chunk is read whole or not at all.
    const std::size_t before = f_.messages.size();
    std::size_t i = 0;
    std::span<const std::uint8_t> all(records);
    while (i < all.size()) {
      if (all.size() - i < mcap::kRecordHeaderBytes ||
          FieldReader(all.subspan(i + 1, 8)).u64() > all.size() - i - mcap::kRecordHeaderBytes) {
        f_.messages.resize(before);
        stop(McapProblem::Kind::kCorrupt, at, where + ": a record inside it overruns the chunk");
        return false;
      }
      const auto len = FieldReader(all.subspan(i + 1, 8)).u64();
      if (!record(static_cast<Op>(all[i]), all.subspan(i + mcap::kRecordHeaderBytes, len), at,
                  true)) {
        f_.messages.resize(before);
        return false;
      }
      i += mcap::kRecordHeaderBytes + len;
    }
    ++f_.chunks;
    f_.uncompressed_bytes += size;
    return true;
  }

  struct Schema {
    std::string name, encoding, data;
  };
  std::string path_;
  McapFile& f_;
  std::map<std::uint16_t, Schema> schemas_;
};

}  // namespace

McapFile parseMcap(std::span<const std::uint8_t> bytes, const std::string& source) {
  if (bytes.empty()) throw McapFormatError(source + ": empty file: not an MCAP recording");
  if (bytes.size() < sizeof mcap::kMagic ||
      std::memcmp(bytes.data(), mcap::kMagic, sizeof mcap::kMagic) != 0)
    throw McapFormatError(source + ": not an MCAP recording (no MCAP magic at its start)");
  McapFile f;
  f.bytes = bytes.size();
  Parser(source, f).run(bytes);
  return f;
}

McapFile readMcap(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw McapFormatError(path + ": cannot open: " + std::strerror(errno));
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                        std::istreambuf_iterator<char>());
  return parseMcap(bytes, path);
}

}  // namespace walker::app
