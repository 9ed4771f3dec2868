// SpeedDatagramFilter: what is the sensors' own and what is an attack (issue 22). Only the
// sensors' own CRC errors feed the checksum storm; a sender that cannot forge a datagram —
// wrong key, no key, unknown address, the other role's message, a replay — is counted as an
// attack and never as the sensor's health.
#include "walker/hal/speed_datagram_filter.hpp"

#include <gtest/gtest.h>

#include <vector>

#include "walker/hal/hmac_sha256.hpp"

namespace walker::hal {
namespace {

using protocol::DatagramError;
using protocol::DatagramType;
using protocol::SpeedDatagram;

constexpr Endpoint kCamera{0x0A000014, 5000};  // 10.0.0.20
constexpr Endpoint kOther{0x0A000063, 5000};   // 10.0.0.99
constexpr SocketRoles kCameraSocket{true, false};
constexpr SocketRoles kIrSocket{false, true};

std::vector<std::uint8_t> encode(DatagramType type, std::uint32_t seq,
                                 const protocol::MessageAuthenticator* auth) {
  SpeedDatagram d;
  d.type = type;
  d.sequence = seq;
  d.velocity = {0.3, 0.0, 0.0};
  std::vector<std::uint8_t> b(protocol::kDatagramMaxSize);
  b.resize(protocol::encodeDatagram(d, auth, b));
  return b;
}

constexpr std::size_t kCrcAt = protocol::kDatagramHeaderSize + protocol::kRobotPosePayloadSize;

struct Filter {
  explicit Filter(const protocol::MessageAuthenticator* auth) : f({{}, auth, 2'000'000'000}) {}
  bool take(const std::vector<std::uint8_t>& b, SocketRoles roles, Endpoint from = kCamera) {
    SpeedDatagram d;
    return f.accept(b, b.size(), from, roles, ++now, d);
  }
  const UdpRoleStats& camera() const { return f.stats().role(UdpRole::kCamera); }
  SpeedDatagramFilter f;
  std::int64_t now = 0;
};

TEST(SpeedDatagramFilter, AnAuthenticatedDatagramOnItsRolesSocketIsAccepted) {
  const HmacSha256 key(randomHmacKey());
  Filter f(&key);
  EXPECT_TRUE(f.take(encode(DatagramType::kRobotPose, 1, &key), kCameraSocket));
  EXPECT_EQ(f.camera().accepted, 1u);
  EXPECT_EQ(f.camera().attacks, 0u);
}

TEST(SpeedDatagramFilter, WhatReachesTheCatchAllWhileRolesAreNamedIsAnUnknownSender) {
  const HmacSha256 key(randomHmacKey());
  Filter f(&key);
  EXPECT_FALSE(f.take(encode(DatagramType::kRobotPose, 1, &key), SocketRoles::none(), kOther));
  const UdpRoleStats& u = f.f.stats().role(UdpRole::kUnknown);
  EXPECT_EQ(u.received, 1u);
  EXPECT_EQ(u.unknown_sender, 1u);
  EXPECT_EQ(u.attacks, 1u);
  EXPECT_EQ(u.rejectedTotal(), 1u);
}

TEST(SpeedDatagramFilter, TheOtherRolesMessageIsRefusedBeforeItsHmacIsComputed) {
  const HmacSha256 key(randomHmacKey());
  Filter f(&key);
  EXPECT_FALSE(f.take(encode(DatagramType::kPatientSpeed, 1, &key), kCameraSocket));
  EXPECT_EQ(f.camera().wrong_role, 1u);
  EXPECT_EQ(f.camera().attacks, 1u);
  EXPECT_TRUE(f.take(encode(DatagramType::kPatientSpeed, 1, &key), kIrSocket));
}

TEST(SpeedDatagramFilter, AWrongOrMissingHmacIsAnAttackNeverAChecksumError) {
  const HmacSha256 key(randomHmacKey());
  const HmacSha256 other(randomHmacKey());
  Filter f(&key);
  EXPECT_FALSE(f.take(encode(DatagramType::kRobotPose, 1, &other), kCameraSocket));
  EXPECT_FALSE(f.take(encode(DatagramType::kRobotPose, 2, nullptr), kCameraSocket));
  EXPECT_EQ(f.camera().rejected[static_cast<std::size_t>(DatagramError::kBadHmac)], 1u);
  EXPECT_EQ(f.camera().rejected[static_cast<std::size_t>(DatagramError::kMissingHmac)], 1u);
  EXPECT_EQ(f.camera().attacks, 2u);
  EXPECT_EQ(f.f.stats().sensor_checksum_errors, 0u);
}

TEST(SpeedDatagramFilter, ACrcErrorIsTheSensorsOwnOnlyUnderItsOwnValidTag) {
  const HmacSha256 key(randomHmacKey());
  const HmacSha256 other(randomHmacKey());
  Filter f(&key);
  // The sensor signed a wrong CRC: its encoder is broken — a health fault.
  auto own = encode(DatagramType::kRobotPose, 1, nullptr);
  own[kCrcAt] ^= 0x01;
  own[6] |= protocol::kDatagramFlagHmac;
  own.resize(kCrcAt + protocol::kDatagramCrcSize + protocol::MessageAuthenticator::kTagSize);
  key.sign(std::span<const std::uint8_t>(own).first(kCrcAt + protocol::kDatagramCrcSize),
           std::span<std::uint8_t>(own).subspan(kCrcAt + 4).first<32>());
  EXPECT_FALSE(f.take(own, kCameraSocket));
  EXPECT_EQ(f.f.stats().sensor_checksum_errors, 1u);
  EXPECT_EQ(f.camera().attacks, 0u);
  // A corrupted CRC under a tag that does not verify (anybody can send that): an attack.
  auto forged = encode(DatagramType::kRobotPose, 2, &other);
  forged[kCrcAt] ^= 0x01;
  EXPECT_FALSE(f.take(forged, kCameraSocket));
  auto untagged = encode(DatagramType::kRobotPose, 3, nullptr);
  untagged[kCrcAt] ^= 0x01;
  EXPECT_FALSE(f.take(untagged, kCameraSocket));
  EXPECT_EQ(f.camera().rejected[static_cast<std::size_t>(DatagramError::kBadCrc)], 3u);
  EXPECT_EQ(f.f.stats().sensor_checksum_errors, 1u);
  EXPECT_EQ(f.camera().attacks, 2u);
}

TEST(SpeedDatagramFilter, WithoutAuthenticationTheSendersAddressIsAllThereIs) {
  Filter f(nullptr);
  auto bad = encode(DatagramType::kRobotPose, 1, nullptr);
  bad[kCrcAt] ^= 0x01;
  EXPECT_FALSE(f.take(bad, kCameraSocket));
  EXPECT_EQ(f.f.stats().sensor_checksum_errors, 1u);
  EXPECT_EQ(f.camera().attacks, 0u);
  // ... and an unknown sender is still nobody's health.
  EXPECT_FALSE(f.take(bad, SocketRoles::none(), kOther));
  EXPECT_EQ(f.f.stats().sensor_checksum_errors, 1u);
}

TEST(SpeedDatagramFilter, AReplayIsAnAttackALateDatagramIsNot) {
  const HmacSha256 key(randomHmacKey());
  Filter f(&key);
  const auto first = encode(DatagramType::kRobotPose, 10, &key);
  EXPECT_TRUE(f.take(first, kCameraSocket));
  EXPECT_FALSE(f.take(first, kCameraSocket));
  EXPECT_TRUE(f.take(encode(DatagramType::kRobotPose, 12, &key), kCameraSocket));
  EXPECT_FALSE(f.take(encode(DatagramType::kRobotPose, 11, &key), kCameraSocket));
  EXPECT_EQ(f.camera().replayed, 1u);
  EXPECT_EQ(f.camera().out_of_order, 1u);
  EXPECT_EQ(f.camera().attacks, 1u);
}

TEST(SpeedDatagramFilter, OneSocketForBothRolesCountsEachByItsType) {
  Filter f(nullptr);
  EXPECT_TRUE(f.take(encode(DatagramType::kRobotPose, 1, nullptr), SocketRoles::any()));
  EXPECT_TRUE(f.take(encode(DatagramType::kPatientSpeed, 1, nullptr), SocketRoles::any()));
  EXPECT_FALSE(f.take({0x00, 0x01}, SocketRoles::any()));
  EXPECT_EQ(f.camera().accepted, 1u);
  EXPECT_EQ(f.f.stats().role(UdpRole::kIr).accepted, 1u);
  EXPECT_EQ(f.f.stats()
                .role(UdpRole::kUnknown)
                .rejected[static_cast<std::size_t>(DatagramError::kTruncated)],
            1u);
  EXPECT_EQ(f.f.stats().total().received, 3u);
}

TEST(SpeedDatagramFilter, KernelDropsAddUpPerRole) {
  Filter f(nullptr);
  f.f.kernelDropped(UdpRole::kUnknown, 7);
  f.f.kernelDropped(UdpRole::kUnknown, 5);
  EXPECT_EQ(f.f.stats().role(UdpRole::kUnknown).kernel_dropped, 12u);
  EXPECT_EQ(f.f.stats().total().kernel_dropped, 12u);
}

}  // namespace
}  // namespace walker::hal
