// SlcanParser (include/walker/protocol/slcan.hpp) on arbitrary byte streams, either direction.
// The first byte says how the stream is split into reads; the rest is the stream.
// Checked: every call makes progress; the messages and counters do not depend on how the stream
// was split; every message has a named kind; a frame is a valid CAN frame; whatever the codec
// can encode (frames, commands, replies) re-encodes to a line that parses back to the same
// message (the line buffer stays bounded: kSlcanMaxLine).
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

#include "fuzz_check.hpp"
#include "walker/protocol/slcan.hpp"

namespace {

using namespace walker::protocol;

bool same(const SlcanMessage& a, const SlcanMessage& b) {
  return a.kind == b.kind && a.value == b.value && a.has_timestamp == b.has_timestamp &&
         a.timestamp_ms == b.timestamp_ms && (a.kind != SlcanKind::kFrame || a.frame == b.frame);
}

bool same(const SlcanCounters& a, const SlcanCounters& b) {
  return a.bytes == b.bytes && a.messages == b.messages && a.frames == b.frames &&
         a.errors == b.errors && a.malformed == b.malformed && a.overlong == b.overlong;
}

/// Parses one encoded line alone.
SlcanMessage parseAlone(std::span<const char> line) {
  SlcanParser p;
  const auto r = p.feed(std::span(reinterpret_cast<const std::uint8_t*>(line.data()), line.size()));
  FUZZ_CHECK(r.message_ready && r.consumed == line.size());
  return p.message();
}

void checkMessage(const SlcanMessage& m) {
  FUZZ_CHECK(m.kind <= SlcanKind::kMalformed);
  const char* name = toString(m.kind);
  FUZZ_CHECK(name != nullptr && name[0] != '\0');
  std::array<char, kSlcanMaxLine> line{};
  if (m.kind == SlcanKind::kFrame) {
    FUZZ_CHECK(m.frame.valid());
    const std::size_t n = encodeSlcanFrame(m.frame, line);
    FUZZ_CHECK(n > 0 && n <= kSlcanMaxLine);
    const SlcanMessage back = parseAlone(std::span(line).first(n));
    FUZZ_CHECK(back.kind == SlcanKind::kFrame && back.frame == m.frame && !back.has_timestamp);
    return;
  }
  FUZZ_CHECK(!m.has_timestamp);
  const std::size_t n = encodeSlcan(m.kind, m.value, line);
  if (n == 0) return;  // kinds that need more than a kind and a value
  const SlcanMessage back = parseAlone(std::span(line).first(n));
  FUZZ_CHECK(back.kind == m.kind && back.value == m.value);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::size_t chunk = 1 + data[0] % 48;
  const std::span<const std::uint8_t> stream(data + 1, size - 1);

  SlcanParser whole;
  std::vector<SlcanMessage> messages;
  std::span<const std::uint8_t> rest = stream;
  while (!rest.empty()) {
    const auto r = whole.feed(rest);
    FUZZ_CHECK(r.consumed > 0 && r.consumed <= rest.size());
    FUZZ_CHECK(r.message_ready || r.consumed == rest.size());
    rest = rest.subspan(r.consumed);
    if (!r.message_ready) continue;
    checkMessage(whole.message());
    messages.push_back(whole.message());
  }
  const SlcanCounters& c = whole.counters();
  FUZZ_CHECK(c.bytes == stream.size() && c.messages == messages.size());
  FUZZ_CHECK(c.frames + c.errors + c.malformed <= c.messages && c.overlong <= c.malformed);

  SlcanParser split;
  std::size_t next = 0;
  for (std::size_t at = 0; at < stream.size(); at += chunk) {
    rest = stream.subspan(at, std::min(chunk, stream.size() - at));
    while (!rest.empty()) {
      const auto r = split.feed(rest);
      FUZZ_CHECK(r.consumed > 0 && r.consumed <= rest.size());
      rest = rest.subspan(r.consumed);
      if (!r.message_ready) continue;
      FUZZ_CHECK(next < messages.size() && same(split.message(), messages[next]));
      ++next;
    }
  }
  FUZZ_CHECK(next == messages.size() && same(split.counters(), c));
  return 0;
}
