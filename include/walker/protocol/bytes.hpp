#pragma once
// Little-endian field access over byte spans, for the wire codecs. Every protocol walkerd speaks
// (WitMotion, the speed datagram, the CAN frames of config/walker.dbc) is little-endian; reading
// through these keeps the codecs independent of the host's byte order and of alignment.
#include <bit>
#include <cstdint>
#include <cstring>
#include <span>

namespace walker::protocol {

inline std::uint16_t getU16(std::span<const std::uint8_t> b, std::size_t at) noexcept {
  return static_cast<std::uint16_t>(b[at] | (b[at + 1] << 8));
}
inline std::int16_t getI16(std::span<const std::uint8_t> b, std::size_t at) noexcept {
  return static_cast<std::int16_t>(getU16(b, at));
}
inline std::uint32_t getU32(std::span<const std::uint8_t> b, std::size_t at) noexcept {
  return static_cast<std::uint32_t>(b[at]) | (static_cast<std::uint32_t>(b[at + 1]) << 8) |
         (static_cast<std::uint32_t>(b[at + 2]) << 16) |
         (static_cast<std::uint32_t>(b[at + 3]) << 24);
}
inline std::uint64_t getU64(std::span<const std::uint8_t> b, std::size_t at) noexcept {
  return static_cast<std::uint64_t>(getU32(b, at)) |
         (static_cast<std::uint64_t>(getU32(b, at + 4)) << 32);
}
inline double getF64(std::span<const std::uint8_t> b, std::size_t at) noexcept {
  return std::bit_cast<double>(getU64(b, at));
}

inline void putU16(std::span<std::uint8_t> b, std::size_t at, std::uint16_t v) noexcept {
  b[at] = static_cast<std::uint8_t>(v);
  b[at + 1] = static_cast<std::uint8_t>(v >> 8);
}
inline void putI16(std::span<std::uint8_t> b, std::size_t at, std::int16_t v) noexcept {
  putU16(b, at, static_cast<std::uint16_t>(v));
}
inline void putU32(std::span<std::uint8_t> b, std::size_t at, std::uint32_t v) noexcept {
  for (std::size_t i = 0; i < 4; ++i)
    b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}
inline void putU64(std::span<std::uint8_t> b, std::size_t at, std::uint64_t v) noexcept {
  putU32(b, at, static_cast<std::uint32_t>(v));
  putU32(b, at + 4, static_cast<std::uint32_t>(v >> 32));
}
inline void putF64(std::span<std::uint8_t> b, std::size_t at, double v) noexcept {
  putU64(b, at, std::bit_cast<std::uint64_t>(v));
}

/// Rounds a physical value to the nearest step of `scale` and saturates it to int16; the
/// caller checks finiteness first (a NaN has no integer).
inline std::int16_t quantizeI16(double value, double scale) noexcept {
  const double raw = value / scale;
  if (raw >= 32767.0) return 32767;
  if (raw <= -32768.0) return -32768;
  return static_cast<std::int16_t>(raw >= 0.0 ? raw + 0.5 : raw - 0.5);
}

}  // namespace walker::protocol
