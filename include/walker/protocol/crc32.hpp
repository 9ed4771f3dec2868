#pragma once
// CRC-32 as used by Ethernet, zlib and PNG (CRC-32/ISO-HDLC: reflected polynomial 0xEDB88320,
// initial value and final XOR 0xFFFFFFFF). Check value: crc32("123456789") = 0xCBF43926. Any
// sender can compute it with a standard library (Python's zlib.crc32, Go's hash/crc32). The
// one implementation of walkerd — the speed datagram, the fall-model file and the learning
// file all use it — is zlib's: pure computation, no allocation, safe on the real-time path.
#include <cstdint>
#include <span>

namespace walker::protocol {

std::uint32_t crc32(std::span<const std::uint8_t> bytes) noexcept;

}  // namespace walker::protocol
