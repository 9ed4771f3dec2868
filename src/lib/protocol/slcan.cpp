#include "walker/protocol/slcan.hpp"

namespace walker::protocol {

namespace {

constexpr char kHex[] = "0123456789ABCDEF";

int hexValue(char c) noexcept {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

/// Parses `n` hex digits at `s`; false on a non-hex character.
bool parseHex(const char* s, std::size_t n, std::uint32_t& out) noexcept {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const int d = hexValue(s[i]);
    if (d < 0) return false;
    v = (v << 4) | static_cast<std::uint32_t>(d);
  }
  out = v;
  return true;
}

void putHex(char* out, std::uint32_t v, std::size_t digits) noexcept {
  for (std::size_t i = 0; i < digits; ++i)
    out[digits - 1 - i] = kHex[(v >> (4 * i)) & 0xFU];
}

SlcanMessage malformed() noexcept {
  SlcanMessage m;
  m.kind = SlcanKind::kMalformed;
  return m;
}

SlcanMessage frameLine(const char* s, std::size_t n) noexcept {
  const char lead = s[0];
  const bool extended = lead == 'T' || lead == 'R';
  const bool remote = lead == 'r' || lead == 'R';
  const std::size_t id_digits = extended ? 8 : 3;
  if (n < 1 + id_digits + 1) return malformed();
  SlcanMessage m;
  m.kind = SlcanKind::kFrame;
  CanFrame& f = m.frame;
  f.extended = extended;
  f.remote = remote;
  std::uint32_t id = 0;
  std::uint32_t dlc = 0;
  if (!parseHex(s + 1, id_digits, id) || !parseHex(s + 1 + id_digits, 1, dlc) || dlc > kCanMaxDlc)
    return malformed();
  f.id = id;
  f.dlc = static_cast<std::uint8_t>(dlc);
  if (!f.valid()) return malformed();
  const std::size_t data_digits = remote ? 0 : 2 * f.dlc;
  const std::size_t base = 1 + id_digits + 1 + data_digits;
  if (n != base && n != base + 4) return malformed();
  for (std::size_t i = 0; i < data_digits / 2; ++i) {
    std::uint32_t byte = 0;
    if (!parseHex(s + 1 + id_digits + 1 + 2 * i, 2, byte)) return malformed();
    f.data[i] = static_cast<std::uint8_t>(byte);
  }
  if (n == base + 4) {
    std::uint32_t ts = 0;
    if (!parseHex(s + base, 4, ts)) return malformed();
    m.has_timestamp = true;
    m.timestamp_ms = static_cast<std::uint16_t>(ts);
  }
  return m;
}

SlcanMessage simple(SlcanKind kind, std::uint8_t value = 0) noexcept {
  SlcanMessage m;
  m.kind = kind;
  m.value = value;
  return m;
}

}  // namespace

int slcanBitrateCode(std::uint32_t bitrate) noexcept {
  for (std::size_t i = 0; i < kSlcanBitrates.size(); ++i)
    if (kSlcanBitrates[i] == bitrate) return static_cast<int>(i);
  return -1;
}

const char* toString(SlcanKind k) noexcept {
  switch (k) {
    case SlcanKind::kFrame:
      return "frame";
    case SlcanKind::kOk:
      return "ok";
    case SlcanKind::kError:
      return "error";
    case SlcanKind::kTxAck:
      return "tx_ack";
    case SlcanKind::kOpen:
      return "open";
    case SlcanKind::kListenOnly:
      return "listen_only";
    case SlcanKind::kClose:
      return "close";
    case SlcanKind::kBitrate:
      return "bitrate";
    case SlcanKind::kStatusRequest:
      return "status_request";
    case SlcanKind::kStatusReply:
      return "status_reply";
    case SlcanKind::kVersionRequest:
      return "version_request";
    case SlcanKind::kVersionReply:
      return "version_reply";
    case SlcanKind::kSerialRequest:
      return "serial_request";
    case SlcanKind::kSerialReply:
      return "serial_reply";
    case SlcanKind::kTimestampMode:
      return "timestamp_mode";
    case SlcanKind::kUnsupported:
      return "unsupported";
    case SlcanKind::kMalformed:
      return "malformed";
  }
  return "unknown";
}

SlcanParser::Result SlcanParser::feed(std::span<const std::uint8_t> bytes) noexcept {
  std::size_t i = 0;
  while (i < bytes.size()) {
    const auto c = static_cast<char>(bytes[i++]);
    ++counters_.bytes;
    if (c == '\n' && fill_ == 0 && !overlong_) continue;  // tolerate CR LF line ends
    if (c == kSlcanBell) {
      // BEL ends whatever was being received: adapters send it alone, as a reply.
      message_ = simple(SlcanKind::kError);
      fill_ = 0;
      overlong_ = false;
      ++counters_.errors;
      ++counters_.messages;
      return {i, true};
    }
    if (c != kSlcanOk) {
      if (fill_ < line_.size()) {
        line_[fill_++] = c;
      } else {
        overlong_ = true;  // drop the rest of the line; reported at its end
      }
      continue;
    }
    if (overlong_) {
      message_ = malformed();
      ++counters_.overlong;
    } else {
      message_ = parseLine();
    }
    fill_ = 0;
    overlong_ = false;
    ++counters_.messages;
    if (message_.kind == SlcanKind::kFrame) ++counters_.frames;
    if (message_.kind == SlcanKind::kMalformed) ++counters_.malformed;
    return {i, true};
  }
  return {i, false};
}

SlcanMessage SlcanParser::parseLine() const noexcept {
  const char* s = line_.data();
  const std::size_t n = fill_;
  if (n == 0) return simple(SlcanKind::kOk);
  std::uint32_t v = 0;
  switch (s[0]) {
    case 't':
    case 'T':
    case 'r':
    case 'R':
      return frameLine(s, n);
    case 'z':
    case 'Z':
      if (n == 1) return simple(SlcanKind::kTxAck, s[0] == 'Z' ? 1 : 0);
      if (n == 2 && (s[1] == '0' || s[1] == '1'))
        return simple(SlcanKind::kTimestampMode, static_cast<std::uint8_t>(s[1] - '0'));
      return malformed();
    case 'O':
      return n == 1 ? simple(SlcanKind::kOpen) : malformed();
    case 'L':
      return n == 1 ? simple(SlcanKind::kListenOnly) : malformed();
    case 'C':
      return n == 1 ? simple(SlcanKind::kClose) : malformed();
    case 'S':
      if (n == 2 && s[1] >= '0' && s[1] <= '8')
        return simple(SlcanKind::kBitrate, static_cast<std::uint8_t>(s[1] - '0'));
      return malformed();
    case 'F':
      if (n == 1) return simple(SlcanKind::kStatusRequest);
      if (n == 3 && parseHex(s + 1, 2, v))
        return simple(SlcanKind::kStatusReply, static_cast<std::uint8_t>(v));
      return malformed();
    case 'V':
      if (n == 1) return simple(SlcanKind::kVersionRequest);
      return n == 5 && parseHex(s + 1, 4, v) ? simple(SlcanKind::kVersionReply) : malformed();
    case 'N':
      return n == 1 ? simple(SlcanKind::kSerialRequest) : simple(SlcanKind::kSerialReply);
    case 's':
    case 'M':
    case 'm':
    case 'X':
    case 'W':
    case 'P':
    case 'A':
    case 'U':
    case 'Q':
      return simple(SlcanKind::kUnsupported);
    default:
      break;
  }
  return malformed();
}

std::size_t encodeSlcanFrame(const CanFrame& f, std::span<char, kSlcanMaxLine> out) noexcept {
  if (!f.valid()) return 0;
  std::size_t n = 0;
  out[n++] = f.extended ? (f.remote ? 'R' : 'T') : (f.remote ? 'r' : 't');
  const std::size_t id_digits = f.extended ? 8 : 3;
  putHex(&out[n], f.id, id_digits);
  n += id_digits;
  out[n++] = static_cast<char>('0' + f.dlc);
  if (!f.remote) {
    for (std::uint8_t i = 0; i < f.dlc; ++i, n += 2)
      putHex(&out[n], f.data[i], 2);
  }
  out[n++] = kSlcanOk;
  return n;
}

std::size_t encodeSlcan(SlcanKind kind, std::uint8_t value,
                        std::span<char, kSlcanMaxLine> out) noexcept {
  std::size_t n = 0;
  switch (kind) {
    case SlcanKind::kOk:
      break;
    case SlcanKind::kError:
      out[0] = kSlcanBell;
      return 1;
    case SlcanKind::kTxAck:
      out[n++] = value == 1 ? 'Z' : 'z';
      break;
    case SlcanKind::kOpen:
      out[n++] = 'O';
      break;
    case SlcanKind::kListenOnly:
      out[n++] = 'L';
      break;
    case SlcanKind::kClose:
      out[n++] = 'C';
      break;
    case SlcanKind::kBitrate:
      if (value > 8) return 0;
      out[n++] = 'S';
      out[n++] = static_cast<char>('0' + value);
      break;
    case SlcanKind::kStatusRequest:
      out[n++] = 'F';
      break;
    case SlcanKind::kStatusReply:
      out[n++] = 'F';
      putHex(&out[n], value, 2);
      n += 2;
      break;
    case SlcanKind::kVersionRequest:
      out[n++] = 'V';
      break;
    case SlcanKind::kSerialRequest:
      out[n++] = 'N';
      break;
    case SlcanKind::kTimestampMode:
      if (value > 1) return 0;
      out[n++] = 'Z';
      out[n++] = static_cast<char>('0' + value);
      break;
    default:
      return 0;
  }
  out[n++] = kSlcanOk;
  return n;
}

}  // namespace walker::protocol
