// HMAC-SHA256 through libsodium: RFC 4231 test vectors, and the key file's checks.
#include "walker/hal/hmac_sha256.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <fstream>
#include <string>
#include <vector>

#include "alloc_counter.hpp"

namespace walker::hal {
namespace {

std::string hex(std::span<const std::uint8_t> b) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string s;
  for (const std::uint8_t x : b) {
    s += kDigits[x >> 4];
    s += kDigits[x & 15];
  }
  return s;
}

std::string tagOf(const HmacSha256& h, const std::string& message) {
  std::array<std::uint8_t, 32> tag{};
  h.sign(std::span(reinterpret_cast<const std::uint8_t*>(message.data()), message.size()), tag);
  return hex(tag);
}

TEST(HmacSha256, MatchesRfc4231TestCases1And6) {
  const std::vector<std::uint8_t> key1(20, 0x0b);
  EXPECT_EQ(tagOf(HmacSha256(key1), "Hi There"),
            "b0344c61d8db38535ca8afceaf0bf12b881dc200c9833da726e9376c2e32cff7");
  const std::vector<std::uint8_t> key6(131, 0xaa);  // longer than a block: hashed first
  EXPECT_EQ(tagOf(HmacSha256(key6), "Test Using Larger Than Block-Size Key - Hash Key First"),
            "60e431591ee0b67f0d8a26aacbf5b77f8e0bc6213728c5140546040f0ee37f54");
}

TEST(HmacSha256, VerifyAcceptsTheTagOnlyAndAllocatesNothing) {
  const HmacSha256 h(std::vector<std::uint8_t>(32, 7));
  const std::vector<std::uint8_t> msg = {1, 2, 3};
  std::array<std::uint8_t, 32> tag{};
  h.sign(msg, tag);
  test::AllocationCounter c;
  EXPECT_TRUE(h.verify(msg, tag));
  tag[31] ^= 1;
  EXPECT_FALSE(h.verify(msg, tag));
  EXPECT_EQ(c.count(), 0u);
}

TEST(HmacSha256, ShortKeysAreRefused) {
  EXPECT_THROW(HmacSha256(std::vector<std::uint8_t>(15, 1)), std::invalid_argument);
}

class KeyFile : public ::testing::Test {
 protected:
  std::string path = ::testing::TempDir() + "walker_hmac_key_" + std::to_string(::getpid());
  void write(const std::string& text, mode_t mode) {
    std::ofstream(path) << text;
    ::chmod(path.c_str(), mode);
  }
  std::string errorOf() {
    try {
      loadHmacKeyFile(path);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "accepted";
  }
  void TearDown() override { ::unlink(path.c_str()); }
};

TEST_F(KeyFile, ReadsHexTextIgnoringWhitespace) {
  write("0001020304050607 08090a0b0c0d0e0f\n1011121314151617\n", 0600);
  const auto key = loadHmacKeyFile(path);
  ASSERT_EQ(key.size(), 24u);
  EXPECT_EQ(key[0], 0x00);
  EXPECT_EQ(key[23], 0x17);
}

TEST_F(KeyFile, ProblemsAreRefusedNamingTheFile) {
  write("00112233445566778899aabbccddeeff", 0644);
  EXPECT_NE(errorOf().find(path + ": HMAC key file has mode 0644: group or others have a "
                                  "permission on it"),
            std::string::npos);
  write("not hex at all, not hex at all!!", 0600);
  EXPECT_NE(errorOf().find(path + ": HMAC key file must hold the key as hexadecimal"),
            std::string::npos);
  write("0011", 0600);
  EXPECT_NE(errorOf().find("at least 32"), std::string::npos);
  ::unlink(path.c_str());
  EXPECT_NE(errorOf().find(path + ": cannot read HMAC key file: No such file"), std::string::npos);
}

// The one rule (docs/protocols.md), mode by mode: every one of the 512 permission sets is
// accepted exactly when neither group nor others have any bit (0620 and 0601 included: found by
// another maker's integration, refused then while the document said "readable").
TEST(KeyFileRule, NoPermissionBitForGroupOrOthers) {
  for (unsigned mode = 0; mode < 010000U; ++mode) {  // setuid, setgid and sticky bits too
    const bool accepted = (mode & 077U) == 0;
    EXPECT_EQ(keyFileModeProblem(S_IFREG | mode).empty(), accepted) << std::oct << mode;
  }
  EXPECT_NE(keyFileModeProblem(S_IFREG | 0601).find("mode 0601"), std::string::npos);
}

TEST_F(KeyFile, TheRuleIsCheckedOnTheFileItselfAndSymlinksToAGoodFileAreFollowed) {
  write("00112233445566778899aabbccddeeff", 0620);
  EXPECT_NE(errorOf().find("mode 0620"), std::string::npos);
  write("00112233445566778899aabbccddeeff", 0400);
  EXPECT_EQ(errorOf(), "accepted");
  const std::string link = path + ".link";
  ASSERT_EQ(::symlink(path.c_str(), link.c_str()), 0);
  EXPECT_EQ(loadHmacKeyFile(link).size(), 16u);
  ::unlink(link.c_str());
  // A folder or a FIFO is not a key file, whatever its mode.
  const std::string dir = path + ".d";
  ASSERT_EQ(::mkdir(dir.c_str(), 0700), 0);
  try {
    loadHmacKeyFile(dir);
    ADD_FAILURE() << "a folder was read as a key file";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("not a regular file"), std::string::npos) << e.what();
  }
  ::rmdir(dir.c_str());
}

TEST_F(KeyFile, AKeyTheErrorsNeverShow) {
  // A key with one bad character: the message names the file, never the key's text.
  write("00112233445566778899aabbccddeefZ", 0600);
  EXPECT_EQ(errorOf().find("00112233"), std::string::npos);
  write("00112233445566778899aabbccddeeff", 0644);
  EXPECT_EQ(errorOf().find("00112233"), std::string::npos);
}

TEST(CreateKeyFile, WritesANewRandomKeyOfMode0600AndNeverOverwrites) {
  const std::string path = ::testing::TempDir() + "walker_new_key_" + std::to_string(::getpid());
  ::unlink(path.c_str());
  const mode_t old_umask = ::umask(0);  // a permissive umask must not widen the file
  ASSERT_EQ(createHmacKeyFile(path), 0);
  ::umask(old_umask);
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777U, 0600U);
  const std::vector<std::uint8_t> key = loadHmacKeyFile(path);
  EXPECT_EQ(key.size(), kRandomKeySize);
  EXPECT_EQ(createHmacKeyFile(path), EEXIST);
  EXPECT_EQ(loadHmacKeyFile(path), key);  // untouched
  const std::string other = path + ".2";
  ASSERT_EQ(createHmacKeyFile(other), 0);
  EXPECT_NE(loadHmacKeyFile(other), key);  // random, not a constant
  ::unlink(other.c_str());
  ::unlink(path.c_str());
}

}  // namespace
}  // namespace walker::hal
