#pragma once
// A classic CAN 2.0 data or remote frame, as every transport (SocketCAN, SLCAN, the simulated
// bus) hands it over: 11-bit standard or 29-bit extended identifier, 0–8 data bytes.
#include <array>
#include <cstdint>

namespace walker::protocol {

inline constexpr std::uint32_t kCanStandardIdMax = 0x7FF;
inline constexpr std::uint32_t kCanExtendedIdMax = 0x1FFFFFFF;
inline constexpr std::uint8_t kCanMaxDlc = 8;

struct CanFrame {
  std::uint32_t id = 0;
  bool extended = false;
  bool remote = false;  // RTR: a request, dlc bytes long, no data
  std::uint8_t dlc = 0;
  std::array<std::uint8_t, kCanMaxDlc> data{};

  /// Identifier in range for its format and dlc ≤ 8.
  bool valid() const noexcept {
    return dlc <= kCanMaxDlc && id <= (extended ? kCanExtendedIdMax : kCanStandardIdMax);
  }
  /// Equal identifier, format, kind, length and the first `dlc` data bytes (remote frames
  /// carry no data, so their bytes are not compared).
  friend bool operator==(const CanFrame& a, const CanFrame& b) noexcept {
    if (a.id != b.id || a.extended != b.extended || a.remote != b.remote || a.dlc != b.dlc)
      return false;
    if (a.remote) return true;
    for (std::uint8_t i = 0; i < a.dlc && i < kCanMaxDlc; ++i)
      if (a.data[i] != b.data[i]) return false;
    return true;
  }
};

}  // namespace walker::protocol
