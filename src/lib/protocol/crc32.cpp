#include "walker/protocol/crc32.hpp"

#include <zlib.h>

namespace walker::protocol {

std::uint32_t crc32(std::span<const std::uint8_t> bytes) noexcept {
  // crc32_z takes a size_t length (crc32 an uInt): no chunking for large inputs.
  const uLong crc = ::crc32_z(::crc32_z(0L, Z_NULL, 0), bytes.data(), bytes.size());
  return static_cast<std::uint32_t>(crc);
}

}  // namespace walker::protocol
