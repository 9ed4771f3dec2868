// SLCAN (Lawicel) codec: frame lines written out by hand, commands and replies, malformed and
// overlong lines, split reads, random bytes.
#include "walker/protocol/slcan.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "walker/util/rng.hpp"

namespace walker::protocol {
namespace {

std::vector<SlcanMessage> parse(SlcanParser& p, const std::string& text) {
  std::vector<SlcanMessage> out;
  std::span<const std::uint8_t> rest(reinterpret_cast<const std::uint8_t*>(text.data()),
                                     text.size());
  while (!rest.empty()) {
    const auto r = p.feed(rest);
    rest = rest.subspan(r.consumed);
    if (r.message_ready) out.push_back(p.message());
  }
  return out;
}

SlcanMessage one(const std::string& text) {
  SlcanParser p;
  const auto m = parse(p, text);
  EXPECT_EQ(m.size(), 1u) << text;
  return m.empty() ? SlcanMessage{} : m[0];
}

std::string encode(const CanFrame& f) {
  std::array<char, kSlcanMaxLine> out{};
  return std::string(out.data(), encodeSlcanFrame(f, out));
}

CanFrame frame(std::uint32_t id, bool ext, bool rtr, std::vector<std::uint8_t> data,
               std::uint8_t dlc = 255) {
  CanFrame f;
  f.id = id;
  f.extended = ext;
  f.remote = rtr;
  f.dlc = dlc == 255 ? static_cast<std::uint8_t>(data.size()) : dlc;
  std::copy(data.begin(), data.end(), f.data.begin());
  return f;
}

TEST(Slcan, EncodesFramesAsLawicelLines) {
  EXPECT_EQ(encode(frame(0x123, false, false, {0xDE, 0xAD, 0xBE, 0xEF})), "t1234DEADBEEF\r");
  EXPECT_EQ(encode(frame(0x100, false, false, {})), "t1000\r");
  EXPECT_EQ(encode(frame(0x1ABCDEF0, true, false, {1, 2, 3, 4, 5, 6, 7, 8})),
            "T1ABCDEF080102030405060708\r");
  EXPECT_EQ(encode(frame(0x7FF, false, true, {}, 8)), "r7FF8\r");
  EXPECT_EQ(encode(frame(0x1, true, true, {}, 2)), "R000000012\r");
  EXPECT_EQ(encode(frame(0x800, false, false, {})), "");  // 12 bits: not a standard id
}

TEST(Slcan, ParsesFrameLinesInEitherCaseWithOptionalTimestamp) {
  auto m = one("t1234deadBEEF\r");
  ASSERT_EQ(m.kind, SlcanKind::kFrame);
  EXPECT_EQ(m.frame, frame(0x123, false, false, {0xDE, 0xAD, 0xBE, 0xEF}));
  EXPECT_FALSE(m.has_timestamp);
  m = one("T1ABCDEF0211221A2B\r");  // two data bytes, then timestamp 0x1A2B
  ASSERT_EQ(m.kind, SlcanKind::kFrame);
  EXPECT_EQ(m.frame, frame(0x1ABCDEF0, true, false, {0x11, 0x22}));
  EXPECT_TRUE(m.has_timestamp);
  EXPECT_EQ(m.timestamp_ms, 0x1A2B);
  m = one("r1238\r");
  ASSERT_EQ(m.kind, SlcanKind::kFrame);
  EXPECT_TRUE(m.frame.remote);
  EXPECT_EQ(m.frame.dlc, 8);
}

TEST(Slcan, CommandsAndRepliesAreRecognised) {
  EXPECT_EQ(one("O\r").kind, SlcanKind::kOpen);
  EXPECT_EQ(one("L\r").kind, SlcanKind::kListenOnly);
  EXPECT_EQ(one("C\r").kind, SlcanKind::kClose);
  auto m = one("S6\r");
  EXPECT_EQ(m.kind, SlcanKind::kBitrate);
  EXPECT_EQ(m.value, 6);
  EXPECT_EQ(one("\r").kind, SlcanKind::kOk);
  EXPECT_EQ(one("\a").kind, SlcanKind::kError);
  m = one("Z\r");
  EXPECT_EQ(m.kind, SlcanKind::kTxAck);
  EXPECT_EQ(m.value, 1);
  EXPECT_EQ(one("z\r").kind, SlcanKind::kTxAck);
  m = one("Z1\r");
  EXPECT_EQ(m.kind, SlcanKind::kTimestampMode);
  EXPECT_EQ(m.value, 1);
  EXPECT_EQ(one("F\r").kind, SlcanKind::kStatusRequest);
  m = one("FA4\r");
  EXPECT_EQ(m.kind, SlcanKind::kStatusReply);
  EXPECT_EQ(m.value, 0xA4);
  EXPECT_EQ(one("V\r").kind, SlcanKind::kVersionRequest);
  EXPECT_EQ(one("V1013\r").kind, SlcanKind::kVersionReply);
  EXPECT_EQ(one("s031C\r").kind, SlcanKind::kUnsupported);
  EXPECT_EQ(slcanBitrateCode(500000), 6);
  EXPECT_EQ(slcanBitrateCode(83300), -1);
}

TEST(Slcan, EncodedCommandsParseBack) {
  for (const auto& [kind, value] :
       std::vector<std::pair<SlcanKind, std::uint8_t>>{{SlcanKind::kOpen, 0},
                                                       {SlcanKind::kClose, 0},
                                                       {SlcanKind::kBitrate, 8},
                                                       {SlcanKind::kStatusRequest, 0},
                                                       {SlcanKind::kStatusReply, 0x20},
                                                       {SlcanKind::kTimestampMode, 0},
                                                       {SlcanKind::kTxAck, 0},
                                                       {SlcanKind::kError, 0},
                                                       {SlcanKind::kOk, 0}}) {
    std::array<char, kSlcanMaxLine> out{};
    const std::size_t n = encodeSlcan(kind, value, out);
    ASSERT_GT(n, 0u);
    const auto m = one(std::string(out.data(), n));
    EXPECT_EQ(m.kind, kind);
    EXPECT_EQ(m.value, value);
  }
}

TEST(Slcan, MalformedLinesAreReportedAndCounted) {
  SlcanParser p;
  const auto ms = parse(p,
                        "t12\r"         // too short
                        "t1239\r"       // dlc 9
                        "t1232AB\r"     // too few data digits
                        "t1232ABCDE\r"  // an odd digit too many
                        "t12G1AB\r"     // non-hex id
                        "T200000000\r"  // 30-bit id
                        "S9\r"          // no such bitrate code
                        "x\r"           // unknown command
                        "O1\r");        // trailing junk
  ASSERT_EQ(ms.size(), 9u);
  for (const auto& m : ms)
    EXPECT_EQ(m.kind, SlcanKind::kMalformed);
  EXPECT_EQ(p.counters().malformed, 9u);
  EXPECT_EQ(p.counters().frames, 0u);
}

TEST(Slcan, OverlongLinesAreDroppedWithFixedMemory) {
  SlcanParser p;
  const std::string garbage(10000, 'A');
  const auto ms = parse(p, garbage + "\rt1000\r");
  ASSERT_EQ(ms.size(), 2u);
  EXPECT_EQ(ms[0].kind, SlcanKind::kMalformed);
  EXPECT_EQ(p.counters().overlong, 1u);
  EXPECT_EQ(ms[1].kind, SlcanKind::kFrame);
}

TEST(Slcan, LinesSplitAcrossReadsAndBellInterruptions) {
  const std::string text = "t1234DEADBEEF\rz\r\aT000000010\r";
  for (std::size_t cut = 1; cut < text.size(); ++cut) {
    SlcanParser p;
    auto a = parse(p, text.substr(0, cut));
    const auto b = parse(p, text.substr(cut));
    a.insert(a.end(), b.begin(), b.end());
    ASSERT_EQ(a.size(), 4u) << cut;
    EXPECT_EQ(a[0].kind, SlcanKind::kFrame);
    EXPECT_EQ(a[1].kind, SlcanKind::kTxAck);
    EXPECT_EQ(a[2].kind, SlcanKind::kError);
    EXPECT_EQ(a[3].frame.id, 1u);
  }
}

TEST(Slcan, RandomFramesRoundTripAndRandomBytesAreSurvived) {
  util::Rng rng(9);
  for (int i = 0; i < 2000; ++i) {
    CanFrame f;
    f.extended = rng.next() % 2 == 0;
    f.remote = rng.next() % 5 == 0;
    f.id = static_cast<std::uint32_t>(rng.next()) & (f.extended ? 0x1FFFFFFFU : 0x7FFU);
    f.dlc = static_cast<std::uint8_t>(rng.next() % 9);
    for (auto& b : f.data)
      b = f.remote ? 0 : static_cast<std::uint8_t>(rng.next());
    const auto m = one(encode(f));
    ASSERT_EQ(m.kind, SlcanKind::kFrame);
    ASSERT_EQ(m.frame, f);
  }
  SlcanParser p;
  std::string noise(1 << 18, '\0');
  for (auto& c : noise)
    c = static_cast<char>(rng.next());
  parse(p, noise);
  EXPECT_EQ(p.counters().bytes, noise.size());
  EXPECT_GT(p.counters().malformed, 0u);
  const auto after = parse(p, "\rt1000\r");  // good traffic is understood right after
  EXPECT_EQ(after.back().kind, SlcanKind::kFrame);
}

TEST(Slcan, ParsingAndEncodingAllocateNothing) {
  SlcanParser p;
  const std::string text = "t1234DEADBEEF\rz\r\aFA4\r";
  const CanFrame f = frame(0x100, false, false, {1, 2, 3});
  std::array<char, kSlcanMaxLine> out{};
  test::AllocationCounter c;
  std::span<const std::uint8_t> rest(reinterpret_cast<const std::uint8_t*>(text.data()),
                                     text.size());
  while (!rest.empty())
    rest = rest.subspan(p.feed(rest).consumed);
  encodeSlcanFrame(f, out);
  EXPECT_EQ(c.count(), 0u);
}

}  // namespace
}  // namespace walker::protocol
