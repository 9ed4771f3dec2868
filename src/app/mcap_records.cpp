#include "mcap_records.hpp"

#include <zlib.h>

namespace walker::app::mcap {

RecordBuilder& RecordBuilder::map(const std::map<std::string, std::string>& m) {
  const std::size_t at = reserveU32();
  for (const auto& [k, v] : m) {
    str(k);
    str(v);
  }
  fillU32(at);
  return *this;
}

std::size_t RecordBuilder::finish() {
  const auto n = static_cast<std::uint64_t>(out_.size() - start_ - kRecordHeaderBytes);
  for (int i = 0; i < 8; ++i)
    out_[start_ + 1 + i] = static_cast<std::uint8_t>(n >> (8 * i));
  return out_.size() - start_;
}

std::uint64_t FieldReader::le(int n) {
  if (!ok_ || b_.size() - at_ < static_cast<std::size_t>(n)) {
    ok_ = false;
    return 0;
  }
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i)
    v |= static_cast<std::uint64_t>(b_[at_ + i]) << (8 * i);
  at_ += static_cast<std::size_t>(n);
  return v;
}

std::span<const std::uint8_t> FieldReader::bytes(std::uint64_t n) {
  if (!ok_ || b_.size() - at_ < n) {
    ok_ = false;
    return {};
  }
  auto s = b_.subspan(at_, static_cast<std::size_t>(n));
  at_ += static_cast<std::size_t>(n);
  return s;
}

std::string FieldReader::str() {
  const std::uint32_t n = u32();
  const auto b = bytes(n);
  return {b.begin(), b.end()};
}

std::map<std::string, std::string> FieldReader::map() {
  std::map<std::string, std::string> m;
  const std::uint32_t n = u32();
  FieldReader inner(bytes(n));
  while (ok_ && inner.ok() && inner.offset() < n) {
    std::string k = inner.str();
    std::string v = inner.str();
    if (inner.ok()) m.emplace(std::move(k), std::move(v));
  }
  if (!inner.ok()) ok_ = false;
  return m;
}

std::uint32_t crcOf(std::span<const std::uint8_t> bytes, std::uint32_t crc) noexcept {
  return static_cast<std::uint32_t>(crc32(crc, bytes.data(), static_cast<uInt>(bytes.size())));
}

}  // namespace walker::app::mcap
