// decodeDatagram (include/walker/protocol/speed_datagram.hpp) on arbitrary datagrams, without
// and with HMAC-SHA256 (hal/hmac_sha256.hpp, the receiver's libsodium authenticator). Random
// bytes almost never carry a right CRC or tag, so every input is also decoded a second time
// "repaired": its CRC recomputed and, when its flag asks for one, its tag signed — that reaches
// the payload checks behind them.
// Checked: every input gives exactly one named verdict; an accepted datagram is finite and
// re-encodes to the very bytes it came from (decode(encode(d)) == d); what passes with the key
// also passes without it (verification only adds refusals); a datagram whose tag is not the
// key's is never accepted with the key.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

#include "fuzz_check.hpp"
#include "walker/hal/hmac_sha256.hpp"
#include "walker/protocol/crc32.hpp"
#include "walker/protocol/speed_datagram.hpp"

namespace {

using namespace walker::protocol;

const walker::hal::HmacSha256& key() {
  static const std::array<std::uint8_t, 32> bytes = {
      0x00, 0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77, 0x88, 0x99, 0xAA,
      0xBB, 0xCC, 0xDD, 0xEE, 0xFF, 0x0F, 0x1E, 0x2D, 0x3C, 0x4B, 0x5A,
      0x69, 0x78, 0x87, 0x96, 0xA5, 0xB4, 0xC3, 0xD2, 0xE1, 0xF0};
  static const walker::hal::HmacSha256 hmac(bytes);
  return hmac;
}

bool same(const SpeedDatagram& a, const SpeedDatagram& b) {
  return a.type == b.type && a.sequence == b.sequence && a.sender_time_ns == b.sender_time_ns &&
         a.pose == b.pose && a.velocity == b.velocity;
}

DatagramError decodeChecked(std::span<const std::uint8_t> bytes, const MessageAuthenticator* auth,
                            SpeedDatagram& out) {
  const DatagramError e = decodeDatagram(bytes, auth, out);
  FUZZ_CHECK(static_cast<std::size_t>(e) < kDatagramErrorCount);
  const char* name = toString(e);
  FUZZ_CHECK(name != nullptr && name[0] != '\0');
  if (e != DatagramError::kOk) return e;
  FUZZ_CHECK(payloadSize(out.type) != 0);
  FUZZ_CHECK(out.pose.allFinite() && out.velocity.allFinite());
  if (out.type == DatagramType::kPatientSpeed) FUZZ_CHECK(out.pose.isZero(0.0));
  // Re-encoded with the same trailer, the datagram is byte for byte what was received
  // (NaN payloads are refused, so the float64 values compare exactly).
  const bool has_mac = (bytes[6] & kDatagramFlagHmac) != 0;
  std::array<std::uint8_t, kDatagramMaxSize> again{};
  const std::size_t n = encodeDatagram(out, has_mac ? &key() : nullptr, again);
  if (auth != nullptr || !has_mac) {
    FUZZ_CHECK(n == bytes.size());
    FUZZ_CHECK(std::equal(bytes.begin(), bytes.end(), again.begin()));
  }
  SpeedDatagram back;
  FUZZ_CHECK(decodeDatagram(std::span(again).first(n), has_mac ? &key() : nullptr, back) ==
             DatagramError::kOk);
  FUZZ_CHECK(same(back, out));
  return e;
}

void decodeBoth(std::span<const std::uint8_t> bytes) {
  SpeedDatagram plain;
  SpeedDatagram keyed;
  const DatagramError without = decodeChecked(bytes, nullptr, plain);
  const DatagramError with = decodeChecked(bytes, &key(), keyed);
  if (with == DatagramError::kOk) {
    FUZZ_CHECK(without == DatagramError::kOk);
    FUZZ_CHECK(same(plain, keyed));
    // The tag is the key's own (recomputed here, not the decoder's verify()).
    const std::size_t signed_part = bytes.size() - MessageAuthenticator::kTagSize;
    std::array<std::uint8_t, MessageAuthenticator::kTagSize> tag{};
    key().sign(bytes.first(signed_part), tag);
    FUZZ_CHECK(std::equal(tag.begin(), tag.end(), bytes.begin() + signed_part));
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 4 * kDatagramMaxSize) return 0;  // a UDP read is one datagram of bounded size
  const std::span<const std::uint8_t> bytes(data, size);
  decodeBoth(bytes);

  // Repaired: the CRC where the header's length puts it, the tag after it when flagged.
  if (size < kDatagramHeaderSize) return 0;
  std::vector<std::uint8_t> fixed(bytes.begin(), bytes.end());
  const std::size_t body = kDatagramHeaderSize + fixed[7];
  if (fixed.size() < body + kDatagramCrcSize) return 0;
  const std::uint32_t crc = crc32(std::span(fixed).first(body));
  for (std::size_t i = 0; i < kDatagramCrcSize; ++i)
    fixed[body + i] = static_cast<std::uint8_t>(crc >> (8 * i));
  const std::size_t signed_part = body + kDatagramCrcSize;
  if ((fixed[6] & kDatagramFlagHmac) != 0 &&
      fixed.size() >= signed_part + MessageAuthenticator::kTagSize) {
    key().sign(std::span(fixed).first(signed_part),
               std::span(fixed).subspan(signed_part).first<MessageAuthenticator::kTagSize>());
  }
  decodeBoth(fixed);
  return 0;
}
