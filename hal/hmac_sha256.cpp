#include "walker/hal/hmac_sha256.hpp"

#include <sodium.h>
#include <sys/stat.h>

#include <cctype>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace walker::hal {

HmacSha256::HmacSha256(std::span<const std::uint8_t> key) : key_(key.begin(), key.end()) {
  if (key_.size() < 16)
    throw std::invalid_argument("HMAC key must be at least 16 bytes, got " +
                                std::to_string(key_.size()));
  if (sodium_init() < 0) throw std::runtime_error("libsodium failed to initialise");
}

HmacSha256::~HmacSha256() {
  sodium_memzero(key_.data(), key_.size());
}

void HmacSha256::sign(std::span<const std::uint8_t> message,
                      std::span<std::uint8_t, kTagSize> tag) const noexcept {
  crypto_auth_hmacsha256_state state;
  crypto_auth_hmacsha256_init(&state, key_.data(), key_.size());
  crypto_auth_hmacsha256_update(&state, message.data(), message.size());
  crypto_auth_hmacsha256_final(&state, tag.data());
  sodium_memzero(&state, sizeof state);
}

bool HmacSha256::verify(std::span<const std::uint8_t> message,
                        std::span<const std::uint8_t, kTagSize> tag) const noexcept {
  std::uint8_t expected[kTagSize];
  sign(message, std::span<std::uint8_t, kTagSize>(expected));
  return crypto_verify_32(expected, tag.data()) == 0;
}

std::vector<std::uint8_t> loadHmacKeyFile(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    throw std::runtime_error(path + ": cannot read HMAC key file: " + std::strerror(errno));
  if ((st.st_mode & (S_IRWXG | S_IRWXO)) != 0)
    throw std::runtime_error(path +
                             ": HMAC key file is accessible by group or others "
                             "(chmod 600 it)");
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open HMAC key file: " + std::strerror(errno));
  std::stringstream text;
  text << in.rdbuf();
  std::string hex;
  for (const char c : text.str()) {
    if (std::isspace(static_cast<unsigned char>(c))) continue;
    if (!std::isxdigit(static_cast<unsigned char>(c)))
      throw std::runtime_error(path + ": HMAC key file must hold the key as hexadecimal text");
    hex += c;
  }
  if (hex.size() % 2 != 0 || hex.size() < 32)
    throw std::runtime_error(path +
                             ": HMAC key must be an even number of hex digits, at least "
                             "32 (16 bytes); got " +
                             std::to_string(hex.size()));
  std::vector<std::uint8_t> key(hex.size() / 2);
  for (std::size_t i = 0; i < key.size(); ++i)
    key[i] = static_cast<std::uint8_t>(std::stoul(hex.substr(2 * i, 2), nullptr, 16));
  return key;
}

}  // namespace walker::hal
