#include "walker/app/fall_model_file.hpp"

#include <bit>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <vector>

#include "walker/protocol/crc32.hpp"

namespace walker::app {

namespace {

static_assert(std::endian::native == std::endian::little,
              "the model file is little-endian; add byte swapping for this platform");

class Reader {
 public:
  Reader(std::span<const unsigned char> b, std::string source) : b_(b), src_(std::move(source)) {}

  template <typename T>
  T at(std::size_t offset) const {
    T v;
    std::memcpy(&v, b_.data() + offset, sizeof(T));
    return v;
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw FallModelError(src_ + ": " + what);
  }

 private:
  std::span<const unsigned char> b_;
  std::string src_;
};

}  // namespace

predict::FallModel parseFallModel(std::span<const unsigned char> bytes, const std::string& source) {
  const Reader r(bytes, source);
  if (bytes.size() < 8 || std::memcmp(bytes.data(), kFallModelMagic, 8) != 0)
    r.fail("not a walkerd fall-model file (no WALKFALL magic)");
  // The version first (it sits in every format's first 10 bytes): a file of another format is
  // named as such, not as a truncated file of this one.
  if (bytes.size() < 10)
    r.fail("truncated: " + std::to_string(bytes.size()) + " bytes, no format version");
  const auto version = r.at<std::uint16_t>(8);
  if (version != kFallModelVersion)
    r.fail("format version " + std::to_string(version) + ", this build reads version " +
           std::to_string(kFallModelVersion) +
           (version == 1 ? " (format 1 models have the six raw inputs of issue 4; retrain with "
                           "`make train` for this build's ten channels)"
            : version == 2
                ? " (format 2 models carry one operating point, issue 14's; retrain with `make "
                  "train` for FALL_GUARD's and CAUTION's)"
                : ""));
  if (bytes.size() < kFallModelHeaderBytes + 4)
    r.fail("truncated: " + std::to_string(bytes.size()) + " bytes, shorter than the " +
           std::to_string(kFallModelHeaderBytes) + "-byte header");
  const auto header = r.at<std::uint16_t>(10);
  if (header != kFallModelHeaderBytes)
    r.fail("header size " + std::to_string(header) + ", expected " +
           std::to_string(kFallModelHeaderBytes));
  using namespace fall_file;
  const auto n_weights = r.at<std::uint32_t>(kWeightCount);
  const auto n_meta = r.at<std::uint32_t>(kMetadataBytes);
  const std::uint64_t expected =
      kFallModelHeaderBytes + 4ULL * n_weights + static_cast<std::uint64_t>(n_meta) + 4ULL;
  if (bytes.size() < expected)
    r.fail("truncated: " + std::to_string(bytes.size()) + " bytes, the header announces " +
           std::to_string(expected));
  if (bytes.size() > expected)
    r.fail(std::to_string(bytes.size() - expected) + " bytes of trailing garbage after the CRC");
  const auto stored_crc = r.at<std::uint32_t>(bytes.size() - 4);
  const std::uint32_t crc = protocol::crc32(bytes.first(bytes.size() - 4));
  if (crc != stored_crc) r.fail("CRC mismatch: the file is corrupt");

  predict::FallModel m;
  int* const shape[] = {&m.inputs, &m.hidden1, &m.hidden2,    &m.attention,
                        &m.window, &m.classes, &m.feature_set};
  for (std::size_t i = 0; i < std::size(shape); ++i)
    *shape[i] = r.at<std::uint16_t>(kShape + 2 * i);
  m.conv_channels = r.at<std::uint16_t>(kConvChannels);
  m.conv_kernel = r.at<std::uint16_t>(kConvKernel);
  m.members = r.at<std::uint16_t>(kMembers);
  m.rate_hz = r.at<float>(kRate);
  auto point = [&](std::size_t at) {
    return predict::FallAlarmParams{r.at<float>(at), r.at<float>(at + 4), r.at<float>(at + 8),
                                    r.at<float>(at + 12)};
  };
  m.guard = point(kGuard);
  m.caution = point(kCaution);
  for (int i = 0; i < predict::kFallInputs; ++i) {
    m.mean[i] = r.at<float>(kMean + 4 * static_cast<std::size_t>(i));
    m.std[i] = r.at<float>(kStd + 4 * static_cast<std::size_t>(i));
  }
  m.tilt_tau_s = r.at<float>(kTiltTau);
  m.weights.resize(n_weights);
  // An empty vector's data() may be null, and memcpy's arguments must not be, even for 0 bytes
  // (a header announcing no weights; validate() below names the shape).
  if (n_weights != 0)
    std::memcpy(m.weights.data(), bytes.data() + kFallModelHeaderBytes, 4ULL * n_weights);
  const auto* meta = bytes.data() + kFallModelHeaderBytes + 4ULL * n_weights;
  m.metadata.assign(meta, meta + n_meta);
  if (auto e = m.validate(); !e.empty()) r.fail(e);
  return m;
}

predict::FallModel loadFallModel(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FallModelError(path + ": cannot open fall-model file");
  const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)),
                                         std::istreambuf_iterator<char>());
  if (in.bad()) throw FallModelError(path + ": read error");
  return parseFallModel(bytes, path);
}

}  // namespace walker::app
