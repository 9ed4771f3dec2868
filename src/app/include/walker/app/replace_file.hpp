#pragma once
// Replacing a whole file so that a reader never sees part of it: the bytes go to FILE.tmp in the
// same folder, get their mode, are (optionally) fsync'ed, and are renamed over FILE; rename(2)
// within a file system is atomic, so a reader opens either the old file or the new one. Durable
// replacement also fsyncs the folder, without which the rename itself may not survive a crash.
// Used by the learning file (durable: a crash must not cost what was learned) and the metrics
// file (not durable: it lives on a tmpfs and is written again seconds later).
#include <sys/types.h>

#include <optional>
#include <string>
#include <string_view>

namespace walker::app {

struct ReplaceFileOptions {
  /// Set with fchmod, whatever the process' umask (walkerd's unit has UMask=0077); none: 0644
  /// less the umask, as open(2) makes it.
  std::optional<mode_t> mode;
  bool durable = true;  // fsync the file and its folder
};

/// What went wrong: the file it happened to (FILE.tmp before the rename), the step ("create",
/// "write", "fsync", "close", "rename", ...), and errno.
struct ReplaceFileError {
  std::string file;
  std::string step;
  int error = 0;
  /// "FILE: STEP: strerror(error)".
  std::string message() const;
};

/// Replaces `file` by `bytes`; nothing on success. On failure FILE is as it was and FILE.tmp is
/// removed (where it could be made). Never throws for an I/O failure.
std::optional<ReplaceFileError> replaceFile(const std::string& file, std::string_view bytes,
                                            const ReplaceFileOptions& options = {});

}  // namespace walker::app
