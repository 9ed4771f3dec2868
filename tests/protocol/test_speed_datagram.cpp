// Speed/pose datagram: hand-computed bytes (CRC from Python's zlib, HMAC from Python's hmac),
// every refusal reason, and the anti-replay window.
#include "walker/protocol/speed_datagram.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "walker/hal/hmac_sha256.hpp"

namespace walker::protocol {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes fromHex(const std::string& hex) {
  Bytes b;
  for (std::size_t i = 0; i < hex.size(); i += 2)
    b.push_back(static_cast<std::uint8_t>(std::stoul(hex.substr(i, 2), nullptr, 16)));
  return b;
}

// Patient speed, sequence 1, sender time 1 s, velocity (0.5, −0.25, 0): header and payload
// written out by hand; the CRC-32 0x4E2C7E67 computed by Python's zlib.crc32.
const Bytes kSpeed = fromHex(
    "574c4b52"          // magic "WLKR"
    "01"                // version 1
    "01"                // type 1: patient speed
    "00"                // flags: no HMAC
    "18"                // payload length 24
    "01000000"          // sequence 1
    "00ca9a3b00000000"  // sender time 1e9 ns
    "000000000000e03f"  // vx 0.5
    "000000000000d0bf"  // vy -0.25
    "0000000000000000"  // omega 0
    "677e2c4e");        // CRC-32 0x4E2C7E67

// Robot pose, sequence 7, sender time −5 ns, pose (20, 0, 0.785), velocity (0, 0.25, 0), with
// the HMAC-SHA256 trailer under key 00 01 02 ... 1f (computed by Python's hmac module).
const Bytes kPoseSigned = fromHex(
    "574c4b520102013007000000fbffffffffffffff000000000000344000000000000000001f85eb51b81ee93f"
    "0000000000000000000000000000d03f0000000000000000c64df79c"
    "8ea0d58f22a661fce3e52d03b8d89351871ee4570494fbcd3c08a042f0a40853");

Bytes key32() {
  Bytes k(32);
  for (std::size_t i = 0; i < k.size(); ++i)
    k[i] = static_cast<std::uint8_t>(i);
  return k;
}

TEST(SpeedDatagram, DecodesHandComputedBytes) {
  SpeedDatagram d;
  ASSERT_EQ(decodeDatagram(kSpeed, nullptr, d), DatagramError::kOk);
  EXPECT_EQ(d.type, DatagramType::kPatientSpeed);
  EXPECT_EQ(d.sequence, 1u);
  EXPECT_EQ(d.sender_time_ns, 1000000000);
  EXPECT_EQ(d.velocity, Vec3(0.5, -0.25, 0.0));
}

TEST(SpeedDatagram, EncodesTheSameBytesAsTheIndependentImplementation) {
  SpeedDatagram d;
  d.sequence = 1;
  d.sender_time_ns = 1000000000;
  d.velocity = {0.5, -0.25, 0.0};
  std::array<std::uint8_t, kDatagramMaxSize> out{};
  const std::size_t n = encodeDatagram(d, nullptr, out);
  EXPECT_EQ(Bytes(out.begin(), out.begin() + static_cast<long>(n)), kSpeed);

  const hal::HmacSha256 auth(key32());
  SpeedDatagram p;
  p.type = DatagramType::kRobotPose;
  p.sequence = 7;
  p.sender_time_ns = -5;
  p.pose = {20.0, 0.0, 0.785};
  p.velocity = {0.0, 0.25, 0.0};
  const std::size_t m = encodeDatagram(p, &auth, out);
  EXPECT_EQ(Bytes(out.begin(), out.begin() + static_cast<long>(m)), kPoseSigned);
  EXPECT_EQ(encodeDatagram(p, &auth, std::span(out).first(m - 1)), 0u);  // does not fit
}

TEST(SpeedDatagram, HmacIsVerifiedWhenAKeyIsConfigured) {
  const hal::HmacSha256 auth(key32());
  SpeedDatagram d;
  EXPECT_EQ(decodeDatagram(kPoseSigned, &auth, d), DatagramError::kOk);
  EXPECT_EQ(d.pose, Vec3(20.0, 0.0, 0.785));
  // Without a key the trailer is accepted unverified; with one, an unsigned datagram is not.
  EXPECT_EQ(decodeDatagram(kPoseSigned, nullptr, d), DatagramError::kOk);
  EXPECT_EQ(decodeDatagram(kSpeed, &auth, d), DatagramError::kMissingHmac);
  // Any flipped bit of the tag, or another key, is a bad HMAC.
  for (std::size_t i = kPoseSigned.size() - 32; i < kPoseSigned.size(); ++i) {
    Bytes b = kPoseSigned;
    b[i] ^= 0x10;
    ASSERT_EQ(decodeDatagram(b, &auth, d), DatagramError::kBadHmac) << i;
  }
  Bytes other = key32();
  other[0] = 0xFF;
  const hal::HmacSha256 wrong(other);
  EXPECT_EQ(decodeDatagram(kPoseSigned, &wrong, d), DatagramError::kBadHmac);
}

TEST(SpeedDatagram, EveryTruncationIsRefusedAsTruncated) {
  SpeedDatagram d;
  for (std::size_t n = 0; n < kSpeed.size(); ++n)
    ASSERT_EQ(decodeDatagram(std::span(kSpeed).first(n), nullptr, d), DatagramError::kTruncated)
        << n;
  for (std::size_t n = 0; n < kPoseSigned.size(); ++n)
    ASSERT_EQ(decodeDatagram(std::span(kPoseSigned).first(n), nullptr, d),
              DatagramError::kTruncated)
        << n;
}

TEST(SpeedDatagram, WrongMagicVersionTypeAndLengthAreNamed) {
  SpeedDatagram d;
  Bytes b = kSpeed;
  b[0] = 'X';
  EXPECT_EQ(decodeDatagram(b, nullptr, d), DatagramError::kBadMagic);
  b = kSpeed;
  b[4] = 2;
  EXPECT_EQ(decodeDatagram(b, nullptr, d), DatagramError::kBadVersion);
  b = kSpeed;
  b[5] = 9;
  EXPECT_EQ(decodeDatagram(b, nullptr, d), DatagramError::kUnknownType);
  b = kSpeed;
  b[7] = 16;  // declares a shorter payload than a speed datagram has
  EXPECT_EQ(decodeDatagram(b, nullptr, d), DatagramError::kBadLength);
  b = kSpeed;
  b.push_back(0);  // a trailing byte
  EXPECT_EQ(decodeDatagram(b, nullptr, d), DatagramError::kBadLength);
  b = kSpeed;
  b[6] = 0x80;  // an unknown flag
  EXPECT_EQ(decodeDatagram(b, nullptr, d), DatagramError::kBadLength);
}

TEST(SpeedDatagram, EverySingleBitFlipInThePayloadOrCrcIsABadCrc) {
  SpeedDatagram d;
  for (std::size_t i = kDatagramHeaderSize; i < kSpeed.size(); ++i)
    for (int bit = 0; bit < 8; ++bit) {
      Bytes b = kSpeed;
      b[i] ^= static_cast<std::uint8_t>(1 << bit);
      ASSERT_EQ(decodeDatagram(b, nullptr, d), DatagramError::kBadCrc) << i << ":" << bit;
    }
  Bytes b = kSpeed;
  b[8] ^= 1;  // sequence number: in the header, still covered by the CRC
  EXPECT_EQ(decodeDatagram(b, nullptr, d), DatagramError::kBadCrc);
}

TEST(SpeedDatagram, NonFiniteValuesAreRefusedEvenWithAValidCrc) {
  SpeedDatagram s;
  s.velocity = {std::numeric_limits<double>::quiet_NaN(), 0, 0};
  std::array<std::uint8_t, kDatagramMaxSize> out{};
  const std::size_t n = encodeDatagram(s, nullptr, out);
  SpeedDatagram d;
  EXPECT_EQ(decodeDatagram(std::span(out).first(n), nullptr, d), DatagramError::kNonFinite);
  s.velocity = {0, std::numeric_limits<double>::infinity(), 0};
  encodeDatagram(s, nullptr, out);
  EXPECT_EQ(decodeDatagram(std::span(out).first(n), nullptr, d), DatagramError::kNonFinite);
}

TEST(SpeedDatagram, DecodingAndVerifyingAllocateNothing) {
  const hal::HmacSha256 auth(key32());
  SpeedDatagram d;
  test::AllocationCounter c;
  for (int i = 0; i < 100; ++i)
    ASSERT_EQ(decodeDatagram(kPoseSigned, &auth, d), DatagramError::kOk);
  EXPECT_EQ(c.count(), 0u);
}

using Verdict = ReplayWindow::Verdict;

TEST(ReplayWindow, AcceptsOnlyNewerAndTellsReplayedFromLate) {
  ReplayWindow w;
  EXPECT_EQ(w.check(10, 0), Verdict::kNewer);
  EXPECT_EQ(w.check(10, 1), Verdict::kReplayed);
  EXPECT_EQ(w.check(12, 2), Verdict::kNewer);
  EXPECT_EQ(w.check(11, 3), Verdict::kLate);  // reordered: never seen, but older
  EXPECT_EQ(w.check(10, 4), Verdict::kReplayed);
  EXPECT_EQ(w.check(12, 5), Verdict::kReplayed);
  EXPECT_EQ(w.check(13, 6), Verdict::kNewer);
  EXPECT_EQ(w.check(13 - 64, 7), Verdict::kTooOld);
  EXPECT_EQ(w.check(13 - 63, 8), Verdict::kLate);
}

TEST(ReplayWindow, OrdersAcrossTheWrapOfTheSequenceNumber) {
  ReplayWindow w;
  EXPECT_EQ(w.check(0xFFFFFFFEU, 0), Verdict::kNewer);
  EXPECT_EQ(w.check(0xFFFFFFFFU, 1), Verdict::kNewer);
  EXPECT_EQ(w.check(0, 2), Verdict::kNewer);
  EXPECT_EQ(w.check(1, 3), Verdict::kNewer);
  EXPECT_EQ(w.check(0xFFFFFFFFU, 4), Verdict::kReplayed);
  EXPECT_EQ(w.check(0x80000001U, 5), Verdict::kTooOld);
}

TEST(ReplayWindow, ALongJumpForwardClearsTheHistory) {
  ReplayWindow w;
  w.check(5, 0);
  EXPECT_EQ(w.check(1005, 1), Verdict::kNewer);
  EXPECT_EQ(w.check(1004, 2), Verdict::kLate);
  EXPECT_EQ(w.check(5, 3), Verdict::kTooOld);
}

TEST(ReplayWindow, ASenderRestartIsAcceptedOnlyAfterTheSilence) {
  ReplayWindow w(1'000'000'000);
  w.check(5000, 0);
  EXPECT_EQ(w.check(0, 500'000'000), Verdict::kTooOld);  // restart too soon: refused
  EXPECT_EQ(w.check(5001, 900'000'000), Verdict::kNewer);
  EXPECT_EQ(w.check(0, 2'000'000'000), Verdict::kNewer);  // silent > 1 s: re-armed
  EXPECT_EQ(w.check(1, 2'000'000'001), Verdict::kNewer);
}

}  // namespace
}  // namespace walker::protocol
