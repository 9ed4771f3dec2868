#pragma once
// MCAP's primitive encodings (spec, "Serialization"), shared by the writer and the reader:
// little-endian integers, strings and byte arrays with a u32 length, maps and arrays with a u32
// length in bytes. Internal to walker_app.
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "walker/app/mcap_writer.hpp"

namespace walker::app::mcap {

/// Appends one record: opcode, content length (filled in by finish()), content.
class RecordBuilder {
 public:
  RecordBuilder(std::vector<std::uint8_t>& out, Op op) : out_(out), start_(out.size()) {
    out_.push_back(static_cast<std::uint8_t>(op));
    u64(0);
  }
  RecordBuilder& u8(std::uint8_t v) {
    out_.push_back(v);
    return *this;
  }
  RecordBuilder& u16(std::uint16_t v) { return le(v, 2); }
  RecordBuilder& u32(std::uint32_t v) { return le(v, 4); }
  RecordBuilder& u64(std::uint64_t v) { return le(v, 8); }
  RecordBuilder& str(std::string_view s) {
    u32(static_cast<std::uint32_t>(s.size()));
    out_.insert(out_.end(), s.begin(), s.end());
    return *this;
  }
  RecordBuilder& raw(std::span<const std::uint8_t> b) {
    out_.insert(out_.end(), b.begin(), b.end());
    return *this;
  }
  RecordBuilder& raw(std::string_view b) {
    out_.insert(out_.end(), b.begin(), b.end());
    return *this;
  }
  RecordBuilder& map(const std::map<std::string, std::string>& m);
  /// Position of a u32 length prefix to fill in later (arrays, maps of other types).
  std::size_t reserveU32() {
    const std::size_t at = out_.size();
    u32(0);
    return at;
  }
  void fillU32(std::size_t at) {
    const auto n = static_cast<std::uint64_t>(out_.size() - at - 4);
    for (int i = 0; i < 4; ++i)
      out_[at + i] = static_cast<std::uint8_t>(n >> (8 * i));
  }
  /// Sets the content length; returns the whole record's size.
  std::size_t finish();

 private:
  RecordBuilder& le(std::uint64_t v, int bytes) {
    for (int i = 0; i < bytes; ++i)
      out_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
    return *this;
  }
  std::vector<std::uint8_t>& out_;
  std::size_t start_;
};

/// Reads a record's content field by field; any read past the end sets ok() false.
class FieldReader {
 public:
  explicit FieldReader(std::span<const std::uint8_t> b) : b_(b) {}
  std::uint8_t u8() { return static_cast<std::uint8_t>(le(1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(le(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(le(4)); }
  std::uint64_t u64() { return le(8); }
  std::string str();
  std::span<const std::uint8_t> bytes(std::uint64_t n);
  std::map<std::string, std::string> map();
  std::span<const std::uint8_t> rest() { return bytes(b_.size() - at_); }
  bool ok() const noexcept { return ok_; }
  std::size_t offset() const noexcept { return at_; }

 private:
  std::uint64_t le(int n);
  std::span<const std::uint8_t> b_;
  std::size_t at_ = 0;
  bool ok_ = true;
};

std::uint32_t crcOf(std::span<const std::uint8_t> bytes, std::uint32_t crc = 0) noexcept;

}  // namespace walker::app::mcap
