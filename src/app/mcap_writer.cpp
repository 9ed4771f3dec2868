// McapWriter: the records of the MCAP spec, in the layout mcap_writer.hpp describes.
#include "walker/app/mcap_writer.hpp"

#include <zstd.h>

#include <algorithm>
#include <stdexcept>

#include "committed_file.hpp"
#include "mcap_records.hpp"

namespace walker::app {

using mcap::Op;
using mcap::RecordBuilder;

McapWriter::McapWriter(const std::string& path, McapWriterOptions options)
    : path_(path), options_(std::move(options)) {
  if (options_.compression != "zstd" && !options_.compression.empty())
    throw std::invalid_argument("MCAP compression must be \"zstd\" or \"\" (none), got \"" +
                                options_.compression + "\"");
  if (options_.compression == "zstd") {
    zstd_ = ZSTD_createCCtx();
    if (zstd_ == nullptr) throw std::runtime_error(path + ": cannot create a zstd context");
    ZSTD_CCtx_setParameter(static_cast<ZSTD_CCtx*>(zstd_), ZSTD_c_compressionLevel,
                           options_.zstd_level);
  }
  file_ = std::make_unique<CommittedFile>(path, std::move(options_.on_error));
  std::vector<std::uint8_t> head(std::begin(mcap::kMagic), std::end(mcap::kMagic));
  RecordBuilder(head, Op::kHeader).str(options_.profile).str(options_.library).finish();
  append(head);  // a failure here is reported like any later one
  chunk_records_.reserve(options_.chunk_bytes + 4096);
}

McapWriter::~McapWriter() {
  close();
  if (zstd_ != nullptr) ZSTD_freeCCtx(static_cast<ZSTD_CCtx*>(zstd_));
}

std::uint64_t McapWriter::bytes() const noexcept {
  return file_->size();
}
std::uint64_t McapWriter::written(std::uint16_t channel) const noexcept {
  return channel == 0 || channel > channels_.size() ? 0 : channels_[channel - 1].count;
}
std::uint64_t McapWriter::lost(std::uint16_t channel) const noexcept {
  return channel == 0 || channel > channels_.size() ? 0 : channels_[channel - 1].lost;
}
bool McapWriter::failed() const noexcept {
  return file_->failed();
}
const std::string& McapWriter::error() const noexcept {
  return file_->error();
}

bool McapWriter::append(const std::vector<std::uint8_t>& bytes) noexcept {
  if (!file_->append(bytes.data(), bytes.size())) return false;
  data_crc_ = mcap::crcOf(bytes, data_crc_);
  return true;
}

std::uint16_t McapWriter::addSchema(const std::string& name, const std::string& encoding,
                                    const std::string& data) {
  const auto id = static_cast<std::uint16_t>(schemas_.size() + 1);
  std::vector<std::uint8_t> r;
  RecordBuilder(r, Op::kSchema).u16(id).str(name).str(encoding).str(data).finish();
  append(r);
  schemas_.push_back(std::move(r));
  return id;
}

std::uint16_t McapWriter::addChannel(std::uint16_t schema_id, const std::string& topic,
                                     const std::string& message_encoding,
                                     const McapMetadata& metadata) {
  const auto id = static_cast<std::uint16_t>(channels_.size() + 1);
  Channel c{id, {}, {}};
  RecordBuilder(c.record, Op::kChannel)
      .u16(id)
      .u16(schema_id)
      .str(topic)
      .str(message_encoding)
      .map(metadata)
      .finish();
  append(c.record);
  channels_.push_back(std::move(c));
  return id;
}

void McapWriter::addMetadata(const std::string& name, const McapMetadata& metadata) {
  flush();  // outside any chunk: a metadata record is a top-level record of the data section
  const std::uint64_t offset = file_->size();
  std::vector<std::uint8_t> r;
  const std::size_t length = RecordBuilder(r, Op::kMetadata).str(name).map(metadata).finish();
  if (!append(r)) return;
  std::vector<std::uint8_t> index;
  RecordBuilder(index, Op::kMetadataIndex).u64(offset).u64(length).str(name).finish();
  metadata_index_.push_back(std::move(index));
}

void McapWriter::message(std::uint16_t channel, std::uint64_t log_time_ns,
                         std::string_view data) noexcept {
  if (channel == 0 || channel > channels_.size()) {
    ++lost_;
    return;
  }
  if (closed_ || file_->failed()) {
    ++lost_;
    ++channels_[channel - 1].lost;
    return;
  }
  if (chunk_messages_ > 0 && (chunk_records_.size() + data.size() > options_.chunk_bytes ||
                              log_time_ns >= chunk_start_ns_ + options_.chunk_ns))
    closeChunk();
  try {
    Channel& c = channels_[channel - 1];
    if (chunk_messages_ == 0) chunk_start_ns_ = chunk_end_ns_ = log_time_ns;
    chunk_start_ns_ = std::min(chunk_start_ns_, log_time_ns);
    chunk_end_ns_ = std::max(chunk_end_ns_, log_time_ns);
    c.index.push_back(log_time_ns);
    c.index.push_back(chunk_records_.size());
    RecordBuilder(chunk_records_, Op::kMessage)
        .u16(channel)
        .u32(c.sequence++)
        .u64(log_time_ns)
        .u64(log_time_ns)  // publish time: the same (walkerd publishes what it logs)
        .raw(data)
        .finish();
    ++c.in_chunk;
    ++chunk_messages_;
  } catch (...) {  // out of memory: the message is lost, the file stays whole
    ++lost_;
    ++channels_[channel - 1].lost;
  }
}

void McapWriter::lose(std::uint16_t channel) noexcept {
  ++lost_;
  if (channel != 0 && channel <= channels_.size()) ++channels_[channel - 1].lost;
}

void McapWriter::flush() noexcept {
  if (chunk_messages_ > 0) closeChunk();
}

void McapWriter::closeChunk() noexcept {
  const std::uint64_t messages = chunk_messages_;
  chunk_messages_ = 0;
  try {
    const std::uint64_t chunk_offset = file_->size();
    const std::uint32_t crc = mcap::crcOf(chunk_records_);
    out_.clear();
    RecordBuilder chunk(out_, Op::kChunk);
    chunk.u64(chunk_start_ns_).u64(chunk_end_ns_).u64(chunk_records_.size()).u32(crc);
    chunk.str(options_.compression);
    std::uint64_t compressed = chunk_records_.size();
    if (zstd_ != nullptr) {
      const std::size_t bound = ZSTD_compressBound(chunk_records_.size());
      const std::size_t at = out_.size();
      out_.resize(at + 8 + bound);
      const std::size_t n = ZSTD_compress2(static_cast<ZSTD_CCtx*>(zstd_), out_.data() + at + 8,
                                           bound, chunk_records_.data(), chunk_records_.size());
      if (ZSTD_isError(n) != 0U) throw std::runtime_error(ZSTD_getErrorName(n));
      out_.resize(at + 8 + n);
      for (int i = 0; i < 8; ++i)
        out_[at + i] = static_cast<std::uint8_t>(static_cast<std::uint64_t>(n) >> (8 * i));
      compressed = n;
    } else {
      chunk.u64(chunk_records_.size()).raw(chunk_records_);
    }
    const std::size_t chunk_length = chunk.finish();
    // The message indexes follow their chunk, in the same write.
    std::map<std::uint16_t, std::uint64_t> index_offsets;
    for (Channel& c : channels_) {
      if (c.in_chunk == 0) continue;
      index_offsets[c.id] = chunk_offset + out_.size();
      RecordBuilder mi(out_, Op::kMessageIndex);
      mi.u16(c.id);
      const std::size_t at = mi.reserveU32();
      for (const std::uint64_t v : c.index)
        mi.u64(v);
      mi.fillU32(at);
      mi.finish();
    }
    if (!append(out_)) throw std::runtime_error("write failed");
    // The chunk is complete in the file whatever the sync says: a failed sync stops what follows.
    if (options_.sync_chunks) file_->sync();
    std::vector<std::uint8_t> ci;
    RecordBuilder index(ci, Op::kChunkIndex);
    index.u64(chunk_start_ns_).u64(chunk_end_ns_).u64(chunk_offset).u64(chunk_length);
    const std::size_t at = index.reserveU32();
    for (const auto& [id, offset] : index_offsets)
      index.u16(id).u64(offset);
    index.fillU32(at);
    index.u64(out_.size() - chunk_length)
        .str(options_.compression)
        .u64(compressed)
        .u64(chunk_records_.size())
        .finish();
    chunk_index_.push_back(std::move(ci));
    for (Channel& c : channels_)
      c.count += c.in_chunk;
    start_ns_ = written_ == 0 ? chunk_start_ns_ : std::min(start_ns_, chunk_start_ns_);
    end_ns_ = std::max(end_ns_, chunk_end_ns_);
    written_ += messages;
    uncompressed_ += chunk_records_.size();
  } catch (...) {
    lost_ += messages;
    for (Channel& c : channels_)
      c.lost += c.in_chunk;
  }
  for (Channel& c : channels_) {
    c.in_chunk = 0;
    c.index.clear();
  }
  chunk_records_.clear();
}

void McapWriter::writeSummary() noexcept {
  try {
    std::vector<std::uint8_t> end;
    RecordBuilder(end, Op::kDataEnd).u32(data_crc_).finish();
    if (!append(end)) return;
    const std::uint64_t summary_start = file_->size();
    std::vector<std::uint8_t> summary;
    std::vector<std::uint8_t> offsets;
    auto group = [&](Op op, const std::vector<std::vector<std::uint8_t>>& records) {
      if (records.empty()) return;
      const std::uint64_t start = summary_start + summary.size();
      for (const auto& r : records)
        summary.insert(summary.end(), r.begin(), r.end());
      RecordBuilder(offsets, Op::kSummaryOffset)
          .u8(static_cast<std::uint8_t>(op))
          .u64(start)
          .u64(summary_start + summary.size() - start)
          .finish();
    };
    group(Op::kSchema, schemas_);
    std::vector<std::vector<std::uint8_t>> channels;
    for (const Channel& c : channels_)
      channels.push_back(c.record);
    group(Op::kChannel, channels);
    std::vector<std::uint8_t> stats;
    RecordBuilder s(stats, Op::kStatistics);
    s.u64(written_)
        .u16(static_cast<std::uint16_t>(schemas_.size()))
        .u32(static_cast<std::uint32_t>(channels_.size()))
        .u32(0)  // attachments
        .u32(static_cast<std::uint32_t>(metadata_index_.size()))
        .u32(static_cast<std::uint32_t>(chunk_index_.size()))
        .u64(start_ns_)
        .u64(end_ns_);
    const std::size_t at = s.reserveU32();
    for (const Channel& c : channels_)
      s.u16(c.id).u64(c.count);
    s.fillU32(at);
    s.finish();
    group(Op::kStatistics, {stats});
    group(Op::kChunkIndex, chunk_index_);
    group(Op::kMetadataIndex, metadata_index_);
    const std::uint64_t offsets_start = summary_start + summary.size();
    summary.insert(summary.end(), offsets.begin(), offsets.end());
    // Footer: its CRC covers the summary and the footer up to (not including) the CRC itself.
    RecordBuilder(summary, Op::kFooter).u64(summary_start).u64(offsets_start).u32(0).finish();
    const std::uint32_t crc =
        mcap::crcOf(std::span<const std::uint8_t>(summary).first(summary.size() - 4));
    for (int i = 0; i < 4; ++i)
      summary[summary.size() - 4 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
    summary.insert(summary.end(), std::begin(mcap::kMagic), std::end(mcap::kMagic));
    append(summary);
  } catch (...) {  // out of memory: the data section stays readable without a summary
  }
}

bool McapWriter::close() noexcept {
  if (closed_) return !file_->failed();
  flush();
  closed_ = true;
  if (!file_->failed()) writeSummary();
  return file_->close();
}

}  // namespace walker::app
