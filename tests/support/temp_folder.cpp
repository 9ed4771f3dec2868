#include "temp_folder.hpp"

#include <fstream>

#include <gtest/gtest.h>

namespace walker::test {

namespace fs = std::filesystem;

TempFolder::TempFolder(const std::string& prefix) {
  const ::testing::UnitTest& t = *::testing::UnitTest::GetInstance();
  path_ = fs::temp_directory_path() /
          (prefix + "-" + std::to_string(t.random_seed()) + "-" + t.current_test_info()->name());
  fs::remove_all(path_);
  fs::create_directories(path_);
}

TempFolder::~TempFolder() {
  std::error_code ignored;
  fs::remove_all(path_, ignored);
}

void TempFolder::write(const std::string& rel, const std::string& text) const {
  fs::create_directories((path_ / rel).parent_path());
  std::ofstream(path_ / rel, std::ios::binary) << text;
}

}  // namespace walker::test
