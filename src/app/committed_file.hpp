#pragma once
// An output file that grows by whole units (CSV rows, binary telemetry blocks): append() puts
// all of a unit in the file or, when the write fails part-way (full disk, file-size limit, I/O
// error), cuts the file back to where it was and stops for good. The file therefore always
// ends after a complete unit, and the failure is reported exactly once.
// Internal to walker_app (telemetry writers). Non-copyable: it owns the file descriptor.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

namespace walker::app {

class CommittedFile {
 public:
  using ErrorReport = std::function<void(const std::string&)>;

  /// Creates (truncates) `path`; throws std::runtime_error naming it when that fails. `report`
  /// receives the first failure's message; empty: spdlog::error.
  CommittedFile(std::string path, ErrorReport report);
  ~CommittedFile();
  CommittedFile(const CommittedFile&) = delete;
  CommittedFile& operator=(const CommittedFile&) = delete;

  /// Appends `size` bytes as one unit. False — and nothing of it in the file — once failed.
  bool append(const void* data, std::size_t size) noexcept;
  /// fdatasync: what was appended is on the disk (a power cut keeps it). False when that fails
  /// (reported like a failed write; writing stops). A no-op for special files.
  bool sync() noexcept;
  /// fsync (where the file supports it) and close. False when that (or anything earlier)
  /// failed. Later calls are no-ops.
  bool close() noexcept;

  bool failed() const noexcept { return failed_; }
  const std::string& error() const noexcept { return error_; }
  /// Bytes in the file, all of them complete units.
  std::uint64_t size() const noexcept { return committed_; }

 private:
  void fail(const std::string& what, int error) noexcept;

  std::string path_;
  ErrorReport report_;
  int fd_ = -1;
  bool regular_ = false;  // a regular file can be cut back; /dev/full and pipes cannot
  bool failed_ = false;
  std::uint64_t committed_ = 0;
  std::string error_;
};

}  // namespace walker::app
