#pragma once
// Reads the fall-model file written by tools/train_fall.py (format: docs/fall_predictor.md and
// tools/fall/modelfile.py). Every problem is a FallModelError whose message starts with the
// file's path and names what is wrong: missing file, truncation, bad magic, unsupported version,
// CRC mismatch, shapes other than this build's, non-finite weights, out-of-range parameters.
// Nothing is half-loaded: either a valid predict::FallModel or an error.
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>

#include "walker/predict/fall_model.hpp"

namespace walker::app {

class FallModelError : public std::runtime_error {
 public:
  explicit FallModelError(const std::string& what) : std::runtime_error(what) {}
};

inline constexpr char kFallModelMagic[8] = {'W', 'A', 'L', 'K', 'F', 'A', 'L', 'L'};
// Format 2 (issue 14): ten input channels (feature set 1) and the tilt time constant; format 1
// (six raw channels, 128-byte header) is refused by name.
inline constexpr unsigned kFallModelVersion = 2;
inline constexpr std::size_t kFallModelHeaderBytes = 192;

/// Parses a model file's bytes; `source` names it in messages.
predict::FallModel parseFallModel(std::span<const unsigned char> bytes, const std::string& source);
/// Reads and parses `path`.
predict::FallModel loadFallModel(const std::string& path);

}  // namespace walker::app
