#include "walker/hal/hmac_sha256.hpp"

#include <fcntl.h>
#include <sodium.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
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

std::vector<std::uint8_t> randomHmacKey() {
  if (sodium_init() < 0) throw std::runtime_error("libsodium failed to initialise");
  std::vector<std::uint8_t> key(kRandomKeySize);
  randombytes_buf(key.data(), key.size());
  return key;
}

int createHmacKeyFile(const std::string& path) {
  std::vector<std::uint8_t> key = randomHmacKey();
  std::string hex(2 * key.size() + 1, '\0');
  sodium_bin2hex(hex.data(), hex.size(), key.data(), key.size());
  sodium_memzero(key.data(), key.size());
  hex.back() = '\n';
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC | O_NOFOLLOW, 0600);
  if (fd < 0) {
    const int e = errno;
    sodium_memzero(hex.data(), hex.size());
    return e;
  }
  // The umask may have taken bits off 0600, never added any; fchmod makes it exactly 0600.
  const bool ok = ::fchmod(fd, 0600) == 0 &&
                  ::write(fd, hex.data(), hex.size()) == static_cast<ssize_t>(hex.size()) &&
                  ::fsync(fd) == 0;
  const int e = ok ? 0 : (errno != 0 ? errno : EIO);
  sodium_memzero(hex.data(), hex.size());
  ::close(fd);
  if (!ok) ::unlink(path.c_str());
  return e;
}

std::string keyFileModeProblem(unsigned mode) {
  if ((mode & 077U) == 0) return {};
  char octal[8];
  std::snprintf(octal, sizeof octal, "%04o", mode & 07777U);
  return std::string("HMAC key file has mode ") + octal +
         ": group or others have a permission on it; a shared secret must be its owner's alone "
         "(chmod 600)";
}

std::vector<std::uint8_t> loadHmacKeyFile(const std::string& path) {
  // The checks are made on the file that was opened (fstat), not on whatever the path names a
  // moment later.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK);
  if (fd < 0)
    throw std::runtime_error(path + ": cannot read HMAC key file: " + std::strerror(errno));
  struct stat st {};
  std::string text;
  std::string problem;
  if (::fstat(fd, &st) != 0) {
    problem = std::string("cannot stat HMAC key file: ") + std::strerror(errno);
  } else if (!S_ISREG(st.st_mode)) {
    problem = "HMAC key file is not a regular file";
  } else {
    problem = keyFileModeProblem(st.st_mode);
  }
  if (problem.empty()) {
    char buffer[4096];
    for (;;) {  // a key file is small: more than a few KiB is not one
      const ssize_t n = ::read(fd, buffer, sizeof buffer);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) {
        problem = std::string("cannot read HMAC key file: ") + std::strerror(errno);
        break;
      }
      if (n == 0) break;
      text.append(buffer, static_cast<std::size_t>(n));
      if (text.size() > kMaxKeyFileBytes) {
        problem = "HMAC key file is larger than " + std::to_string(kMaxKeyFileBytes) + " bytes";
        break;
      }
    }
  }
  ::close(fd);
  if (!problem.empty()) {
    sodium_memzero(text.data(), text.size());
    throw std::runtime_error(path + ": " + problem);
  }
  std::string hex;
  for (const char c : text) {
    if (std::isspace(static_cast<unsigned char>(c))) continue;
    if (!std::isxdigit(static_cast<unsigned char>(c))) {
      sodium_memzero(text.data(), text.size());
      throw std::runtime_error(path + ": HMAC key file must hold the key as hexadecimal text");
    }
    hex += c;
  }
  sodium_memzero(text.data(), text.size());
  if (hex.size() % 2 != 0 || hex.size() < 32) {
    const std::size_t digits = hex.size();
    sodium_memzero(hex.data(), hex.size());
    throw std::runtime_error(path +
                             ": HMAC key must be an even number of hex digits, at least "
                             "32 (16 bytes); got " +
                             std::to_string(digits));
  }
  std::vector<std::uint8_t> key(hex.size() / 2);
  for (std::size_t i = 0; i < key.size(); ++i)
    key[i] = static_cast<std::uint8_t>(std::stoul(hex.substr(2 * i, 2), nullptr, 16));
  sodium_memzero(hex.data(), hex.size());
  return key;
}

}  // namespace walker::hal
