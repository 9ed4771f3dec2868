#pragma once
// HMAC-SHA256 (RFC 2104 / FIPS 198-1) through libsodium, for the speed datagrams' optional
// authentication. libsodium rather than OpenSSL 3: OpenSSL's EVP_MAC re-initialisation
// allocates twice per message (measured), and the datagrams are verified on the real-time
// path; crypto_auth_hmacsha256_* keep their state on the stack and allocate nothing.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "walker/protocol/authenticator.hpp"

namespace walker::hal {

class HmacSha256 final : public protocol::MessageAuthenticator {
 public:
  /// Keys shorter than 16 bytes are refused (std::invalid_argument): HMAC's strength is the
  /// key's, and such a key is a configuration mistake.
  explicit HmacSha256(std::span<const std::uint8_t> key);
  ~HmacSha256() override;
  HmacSha256(const HmacSha256&) = delete;
  HmacSha256& operator=(const HmacSha256&) = delete;

  void sign(std::span<const std::uint8_t> message,
            std::span<std::uint8_t, kTagSize> tag) const noexcept override;
  bool verify(std::span<const std::uint8_t> message,
              std::span<const std::uint8_t, kTagSize> tag) const noexcept override;

 private:
  std::vector<std::uint8_t> key_;
};

/// Reads a key file: the key as hexadecimal text (whitespace ignored, at least 32 hex digits =
/// 16 bytes). Throws std::runtime_error naming the path when it is missing, unreadable, not
/// hex, too short, or readable by group or others (a shared secret must not be).
std::vector<std::uint8_t> loadHmacKeyFile(const std::string& path);

}  // namespace walker::hal
