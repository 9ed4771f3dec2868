#pragma once
// Persistence of what active training has learned (η̂ over the repetition and the velocity
// decision's Q-tables), so that killing the process between repetitions loses no learning.
//
// Written after every repetition, atomically (replace_file.hpp): the whole file goes to FILE.tmp
// in the same directory, is fsync'ed, renamed over FILE, and the directory is fsync'ed — a crash
// at any instant leaves either the old file or the new one, never a mixture. Reloaded at start and
// never trusted blindly: a file that is truncated, fails its CRC-32, has another version, or
// was learned on another repetition (number of samples, loop period, or path — a CRC of the
// sampled path) is refused with a message that says which, and learning restarts from zero.
//
// Layout (little-endian), docs/active_training.md:
//   0  char[8]  magic "WKILC\r\n\x1a"        8  u32 version (1)     12 u32 samples N
//   16 u32 repetitions completed             20 u32 path CRC-32     24 u64 loop period (ns)
//   32 f64[3N] η̂ (x, y, θ per sample)       …  f64[27] Q (axis, state, action)
//   …  u32 CRC-32 (IEEE 802.3) of every byte before it
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "walker/control/ilc_controller.hpp"
#include "walker/path/path.hpp"

namespace walker::app {

/// What a learning belongs to: the same number of samples, loop period and path.
struct LearningIdentity {
  std::uint32_t samples = 0;
  std::uint64_t period_ns = 0;
  std::uint32_t path_crc = 0;
};

/// The identity of a repetition of `samples` loop periods of `period_s` on `path`.
LearningIdentity learningIdentity(const path::Path& path, std::size_t samples, double period_s);

/// The file's bytes (the layout above), CRC included.
std::vector<unsigned char> encodeLearning(const control::ActiveLearning& learning,
                                          const LearningIdentity& identity);

/// Writes `learning` to `file` atomically (see above). Throws std::runtime_error naming the file
/// and the failing step.
void saveLearning(const std::string& file, const control::ActiveLearning& learning,
                  const LearningIdentity& identity);

struct LoadedLearning {
  enum class Status { kLoaded, kMissing, kRefused };
  Status status = Status::kMissing;
  std::string message;  // why it was refused
  std::unique_ptr<control::ActiveLearning> learning;
};

/// Checks a learning file's bytes against `expected`: kLoaded or kRefused with the reason.
LoadedLearning parseLearning(std::span<const unsigned char> bytes,
                             const LearningIdentity& expected);

/// Reads `file`; a missing file is kMissing, any problem kRefused with the reason.
LoadedLearning loadLearning(const std::string& file, const LearningIdentity& expected);

}  // namespace walker::app
