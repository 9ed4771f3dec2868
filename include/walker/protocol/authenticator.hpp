#pragma once
// A message authentication code over a byte span (HMAC-SHA256 for the speed datagrams). The
// codecs only know this interface; the implementation (libsodium, hal/hmac_sha256.hpp) lives
// with the key file it is loaded from, so the pure library links no crypto library.
#include <cstddef>
#include <cstdint>
#include <span>

namespace walker::protocol {

class MessageAuthenticator {
 public:
  static constexpr std::size_t kTagSize = 32;
  virtual ~MessageAuthenticator() = default;
  /// Writes the tag of `message`. Allocation-free.
  virtual void sign(std::span<const std::uint8_t> message,
                    std::span<std::uint8_t, kTagSize> tag) const noexcept = 0;
  /// Constant-time comparison of `tag` with the tag of `message`. Allocation-free.
  virtual bool verify(std::span<const std::uint8_t> message,
                      std::span<const std::uint8_t, kTagSize> tag) const noexcept = 0;
};

}  // namespace walker::protocol
