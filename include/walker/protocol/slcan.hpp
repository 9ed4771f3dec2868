#pragma once
// The Lawicel SLCAN ASCII protocol (CAN232 / CANUSB; spoken by most USB–CAN adapters and by
// walkersim over a pseudo-terminal). One message per line, terminated by CR:
//
//   tIIILDD..    standard data frame (3 hex id, 1 digit dlc, 2·dlc hex data)
//   TIIIIIIIILDD.. extended data frame (8 hex id)
//   rIIIL / RIIIIIIIIL  remote frames
//   O  open, L  open listen-only, C  close, Sn  bitrate (n = 0..8: 10k..1M), F  status flags,
//   V  version, N  serial number, Zn  timestamps off/on (adapter appends 4 hex ms to frames)
//   replies: CR = ok, BEL (0x07) = error, z / Z = frame transmitted, Fxx, Vhhss, Nxxxx
//
// SlcanParser reads either direction with a fixed 32-byte line buffer: an overlong or
// malformed line is reported and discarded, never buffered without bound.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "walker/protocol/can_frame.hpp"

namespace walker::protocol {

inline constexpr char kSlcanOk = '\r';
inline constexpr char kSlcanBell = '\a';
/// The longest valid line: 'T' + 8 id + dlc + 16 data + 4 timestamp + CR.
inline constexpr std::size_t kSlcanMaxLine = 31;

/// Sn codes of the Lawicel protocol, index = n.
inline constexpr std::array<std::uint32_t, 9> kSlcanBitrates = {
    10000, 20000, 50000, 100000, 125000, 250000, 500000, 800000, 1000000};
/// The Sn code of a bitrate, −1 when it has none.
int slcanBitrateCode(std::uint32_t bitrate) noexcept;

/// Status flag bits of the F reply.
enum SlcanStatusBits : std::uint8_t {
  kSlcanRxFifoFull = 0x01,
  kSlcanTxFifoFull = 0x02,
  kSlcanErrorWarning = 0x04,
  kSlcanDataOverrun = 0x08,
  kSlcanErrorPassive = 0x20,
  kSlcanArbitrationLost = 0x40,
  kSlcanBusError = 0x80,
};

enum class SlcanKind : std::uint8_t {
  kFrame,           // t T r R
  kOk,              // a bare CR
  kError,           // BEL
  kTxAck,           // "z" or "Z": the adapter put our frame on the bus
  kOpen,            // O
  kListenOnly,      // L
  kClose,           // C
  kBitrate,         // Sn, value = n
  kStatusRequest,   // F
  kStatusReply,     // Fxx, value = flags
  kVersionRequest,  // V
  kVersionReply,    // Vhhss
  kSerialRequest,   // N
  kSerialReply,     // Nxxxx
  kTimestampMode,   // Zn, value = n
  kUnsupported,     // a well-formed command this codec does not interpret (s, M, m, X, ...)
  kMalformed,       // a line that breaks the syntax (bad hex, wrong length, dlc > 8, too long)
};
const char* toString(SlcanKind k) noexcept;

struct SlcanMessage {
  SlcanKind kind = SlcanKind::kOk;
  CanFrame frame;              // kFrame
  std::uint8_t value = 0;      // kBitrate, kStatusReply, kTimestampMode
  bool has_timestamp = false;  // kFrame: the adapter appended a timestamp
  std::uint16_t timestamp_ms = 0;
};

struct SlcanCounters {
  std::uint64_t bytes = 0;
  std::uint64_t messages = 0;
  std::uint64_t frames = 0;
  std::uint64_t errors = 0;     // BEL replies
  std::uint64_t malformed = 0;  // includes overlong
  std::uint64_t overlong = 0;
};

class SlcanParser {
 public:
  struct Result {
    std::size_t consumed = 0;
    bool message_ready = false;
  };
  /// Consumes bytes until a message completes or the input ends.
  Result feed(std::span<const std::uint8_t> bytes) noexcept;
  const SlcanMessage& message() const noexcept { return message_; }
  const SlcanCounters& counters() const noexcept { return counters_; }
  void restart() noexcept {
    fill_ = 0;
    overlong_ = false;
  }

 private:
  SlcanMessage parseLine() const noexcept;

  std::array<char, kSlcanMaxLine> line_{};
  std::size_t fill_ = 0;
  bool overlong_ = false;
  SlcanMessage message_;
  SlcanCounters counters_;
};

/// Encodes a frame line ("t1238DEADBEEF00112233\r"), upper-case hex; 0 for an invalid frame.
std::size_t encodeSlcanFrame(const CanFrame& frame, std::span<char, kSlcanMaxLine> out) noexcept;

/// Encodes a command or reply without a frame: kOk, kError, kTxAck (value 1: 'Z', else 'z'),
/// kOpen, kListenOnly, kClose, kBitrate, kStatusRequest, kStatusReply, kVersionRequest,
/// kSerialRequest, kTimestampMode. 0 for the kinds that need more (frames, version replies).
std::size_t encodeSlcan(SlcanKind kind, std::uint8_t value,
                        std::span<char, kSlcanMaxLine> out) noexcept;

}  // namespace walker::protocol
