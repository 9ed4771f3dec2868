#pragma once
// HMAC-SHA256 (RFC 2104 / FIPS 198-1) through libsodium, for the speed datagrams' optional
// authentication. libsodium rather than OpenSSL 3: OpenSSL's EVP_MAC re-initialisation
// allocates twice per message (measured), and the datagrams are verified on the real-time
// path; crypto_auth_hmacsha256_* keep their state on the stack and allocate nothing.
#include <cstddef>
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

inline constexpr std::size_t kRandomKeySize = 32;
inline constexpr std::size_t kMaxKeyFileBytes = 4096;

/// Reads a key file: the key as hexadecimal text (whitespace ignored, at least 32 hex digits =
/// 16 bytes). The one rule for the file (docs/protocols.md): a regular file with no permission
/// bit for group or others (0600, 0400) — its owner (walkerd's user, made so by the package) is
/// then the only one but root who can read it. Throws std::runtime_error naming the path and the
/// problem otherwise, or when it is missing, unreadable, not hex or too short. The key's text
/// never appears in a message.
std::vector<std::uint8_t> loadHmacKeyFile(const std::string& path);

/// Why a key file of `mode` (st_mode) is refused; empty when it is accepted (the rule above,
/// exposed so that every mode can be tested).
std::string keyFileModeProblem(unsigned mode);

/// kRandomKeySize bytes from libsodium's CSPRNG (the in-process simulated walker's key).
std::vector<std::uint8_t> randomHmacKey();

/// Creates `path` (never over an existing file or through a symbolic link) holding a new random
/// key as loadHmacKeyFile reads it, mode exactly 0600. Returns 0, or the errno that stopped it
/// (nothing is left behind then).
int createHmacKeyFile(const std::string& path);

}  // namespace walker::hal
