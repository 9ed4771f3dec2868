#pragma once
// A scratch folder for one test: unique per test (and gtest's random seed), removed when done.
#include <filesystem>
#include <string>

namespace walker::test {

class TempFolder {
 public:
  /// Under the system's temporary folder, named `prefix`-<seed>-<test name>.
  explicit TempFolder(const std::string& prefix);
  ~TempFolder();
  TempFolder(const TempFolder&) = delete;
  TempFolder& operator=(const TempFolder&) = delete;

  /// Writes `text` to `rel` (folders created), byte for byte.
  void write(const std::string& rel, const std::string& text) const;
  const std::filesystem::path& path() const noexcept { return path_; }

 private:
  std::filesystem::path path_;
};

}  // namespace walker::test
