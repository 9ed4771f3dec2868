// Whole-file replacement (walker/app/replace_file.hpp): the new bytes replace the old ones with
// the mode asked for (the umask's otherwise), no temporary file stays, and a failure names the
// file, the step and the error while the old file is left as it was.
#include "walker/app/replace_file.hpp"

#include <sys/stat.h>

#include <gtest/gtest.h>

#include <cerrno>
#include <filesystem>
#include <fstream>

#include "temp_folder.hpp"

namespace walker::app {
namespace {

namespace fs = std::filesystem;

std::string read(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

mode_t modeOf(const fs::path& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0 ? st.st_mode & 07777 : 0;
}

TEST(ReplaceFile, ReplacesTheWholeFileAndLeavesNoTemporary) {
  test::TempFolder tmp("replace");
  const fs::path f = tmp.path() / "a.bin";
  for (const bool durable : {true, false}) {
    ASSERT_FALSE(replaceFile(f.string(), "first, longer content", {{}, durable}));
    ASSERT_FALSE(replaceFile(f.string(), std::string("sec\0nd", 6), {{}, durable}));
    EXPECT_EQ(read(f), std::string("sec\0nd", 6));
    EXPECT_FALSE(fs::exists(f.string() + ".tmp"));
  }
}

TEST(ReplaceFile, TheModeAskedForHoldsWhateverTheUmaskAndWithoutOneTheUmaskDecides) {
  test::TempFolder tmp("replace");
  const mode_t before = ::umask(077);
  const auto forced = replaceFile((tmp.path() / "forced").string(), "x", {0644, false});
  const auto masked = replaceFile((tmp.path() / "masked").string(), "x", {{}, false});
  ::umask(before);
  ASSERT_FALSE(forced);
  ASSERT_FALSE(masked);
  EXPECT_EQ(modeOf(tmp.path() / "forced"), 0644U);
  EXPECT_EQ(modeOf(tmp.path() / "masked"), 0600U);
}

TEST(ReplaceFile, AMissingFolderNamesTheTemporaryTheStepAndTheError) {
  test::TempFolder tmp("replace");
  const std::string f = (tmp.path() / "no" / "a.bin").string();
  const auto e = replaceFile(f, "x");
  ASSERT_TRUE(e);
  EXPECT_EQ(e->file, f + ".tmp");
  EXPECT_EQ(e->step, "create");
  EXPECT_EQ(e->error, ENOENT);
  EXPECT_EQ(e->message(), f + ".tmp: create: No such file or directory");
}

TEST(ReplaceFile, AFailedRenameLeavesTheOldEntryAndRemovesTheTemporary) {
  test::TempFolder tmp("replace");
  // A non-empty folder where the file should be: rename(2) cannot replace it.
  tmp.write("a.bin/inside", "old");
  const std::string f = (tmp.path() / "a.bin").string();
  const auto e = replaceFile(f, "new");
  ASSERT_TRUE(e);
  EXPECT_EQ(e->step, "rename");
  EXPECT_EQ(e->file, f);
  EXPECT_EQ(read(tmp.path() / "a.bin" / "inside"), "old");
  EXPECT_FALSE(fs::exists(f + ".tmp"));
}

}  // namespace
}  // namespace walker::app
