// CRC-32: the one implementation (zlib's) gives the standard check value, equals the bitwise
// definition the file formats were written with, and allocates nothing (real-time path).
#include "walker/protocol/crc32.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "walker/util/rng.hpp"

namespace walker::protocol {
namespace {

std::span<const std::uint8_t> bytesOf(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

/// CRC-32/ISO-HDLC bit by bit, as the speed datagram, fall-model and learning files were
/// specified (reflected polynomial 0xEDB88320, initial value and final XOR 0xFFFFFFFF).
std::uint32_t bitwiseCrc32(std::span<const std::uint8_t> bytes) {
  std::uint32_t crc = 0xFFFFFFFFU;
  for (const std::uint8_t b : bytes) {
    crc ^= b;
    for (int k = 0; k < 8; ++k)
      crc = (crc >> 1) ^ (0xEDB88320U & (0U - (crc & 1U)));
  }
  return ~crc;
}

TEST(Crc32, GivesTheStandardCheckValue) {
  EXPECT_EQ(crc32(bytesOf("123456789")), 0xCBF43926U);
  EXPECT_EQ(crc32({}), 0U);
}

TEST(Crc32, EqualsTheBitwiseDefinitionOnEveryLengthUpTo1024) {
  util::Rng rng(7);
  std::vector<std::uint8_t> data(1024);
  for (auto& b : data)
    b = static_cast<std::uint8_t>(rng.uniform() * 256.0);
  for (std::size_t n = 0; n <= data.size(); ++n) {
    const std::span<const std::uint8_t> s(data.data(), n);
    ASSERT_EQ(crc32(s), bitwiseCrc32(s)) << n << " bytes";
  }
}

TEST(Crc32, AllocatesNothing) {
  const std::string s(4096, 'w');
  std::uint32_t crc = 0;
  {
    test::AllocationCounter counter;
    crc = crc32(bytesOf(s));
    EXPECT_EQ(counter.count(), 0U);
  }
  EXPECT_EQ(crc, bitwiseCrc32(bytesOf(s)));
}

}  // namespace
}  // namespace walker::protocol
