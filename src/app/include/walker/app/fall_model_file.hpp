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
// Format 3 (issue 21): two operating points (FALL_GUARD's and CAUTION's), the convolutional
// front end's size and the ensemble's members. Formats 1 (six raw channels) and 2 (issue 14:
// one operating point) are refused by name.
inline constexpr unsigned kFallModelVersion = 3;
inline constexpr std::size_t kFallModelHeaderBytes = 256;

/// Format 3's header offsets (docs/fall_predictor.md, "Model file"; tools/fall/modelfile.py).
namespace fall_file {
inline constexpr std::size_t kShape = 12;         // u16 × 7: inputs … classes, feature set
inline constexpr std::size_t kConvChannels = 26;  // u16
inline constexpr std::size_t kConvKernel = 28;    // u16
inline constexpr std::size_t kMembers = 30;       // u16
inline constexpr std::size_t kRate = 32;          // f32
inline constexpr std::size_t kGuard = 36;         // f32 × 4: threshold, debounce, release thr., s
inline constexpr std::size_t kCaution = 52;       // f32 × 4, the same for CAUTION
inline constexpr std::size_t kMean = 68;          // f32 × 10
inline constexpr std::size_t kStd = 108;          // f32 × 10
inline constexpr std::size_t kTiltTau = 148;      // f32
inline constexpr std::size_t kWeightCount = 152;  // u32
inline constexpr std::size_t kMetadataBytes = 156;  // u32
}  // namespace fall_file

/// Parses a model file's bytes; `source` names it in messages.
predict::FallModel parseFallModel(std::span<const unsigned char> bytes, const std::string& source);
/// Reads and parses `path`.
predict::FallModel loadFallModel(const std::string& path);

}  // namespace walker::app
