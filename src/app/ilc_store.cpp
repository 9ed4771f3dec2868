#include "walker/app/ilc_store.hpp"

#include <sys/stat.h>

#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <span>
#include <stdexcept>
#include <vector>

#include "walker/app/replace_file.hpp"
#include "walker/protocol/crc32.hpp"

namespace walker::app {

namespace {

constexpr std::array<char, 8> kMagic = {'W', 'K', 'I', 'L', 'C', '\r', '\n', '\x1a'};
constexpr std::uint32_t kVersion = 1;
constexpr std::size_t kHeaderBytes = 32;
constexpr std::size_t kQEntries = kDof * control::kSpeedStates * control::kSpeedActions;

std::size_t fileBytes(std::size_t samples) {
  return kHeaderBytes + 8 * (3 * samples + kQEntries) + 4;
}

void putU32(std::vector<unsigned char>& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i)
    out.push_back(static_cast<unsigned char>(v >> (8 * i)));
}
void putU64(std::vector<unsigned char>& out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i)
    out.push_back(static_cast<unsigned char>(v >> (8 * i)));
}
void putF64(std::vector<unsigned char>& out, double d) {
  std::uint64_t v = 0;
  std::memcpy(&v, &d, sizeof v);
  putU64(out, v);
}

std::uint64_t getU64(const unsigned char* p) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i)
    v = (v << 8) | p[i];
  return v;
}
std::uint32_t getU32(const unsigned char* p) {
  return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
         static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
}
double getF64(const unsigned char* p) {
  const std::uint64_t v = getU64(p);
  double d = 0.0;
  std::memcpy(&d, &v, sizeof d);
  return d;
}

}  // namespace

LearningIdentity learningIdentity(const path::Path& path, std::size_t samples, double period_s) {
  LearningIdentity id;
  id.samples = static_cast<std::uint32_t>(samples);
  id.period_ns = static_cast<std::uint64_t>(std::llround(period_s * 1e9));
  std::vector<unsigned char> poses;
  poses.reserve(samples * 24);
  for (std::size_t i = 0; i < samples; ++i) {
    const Vec3 pose = path.at(static_cast<double>(i) * period_s).pose;
    for (int a = 0; a < 3; ++a)
      putF64(poses, pose[a]);
  }
  id.path_crc = protocol::crc32(poses);
  return id;
}

std::vector<unsigned char> encodeLearning(const control::ActiveLearning& learning,
                                          const LearningIdentity& identity) {
  // Constructed from the magic, not inserted into an empty vector: GCC 12 sees a bogus
  // overflow (-Wstringop-overflow) in the inlined insert.
  std::vector<unsigned char> bytes(kMagic.begin(), kMagic.end());
  bytes.reserve(fileBytes(learning.samples));
  putU32(bytes, kVersion);
  putU32(bytes, static_cast<std::uint32_t>(learning.samples));
  putU32(bytes, learning.repetitions);
  putU32(bytes, identity.path_crc);
  putU64(bytes, identity.period_ns);
  for (std::size_t i = 0; i < learning.samples; ++i)
    for (int a = 0; a < 3; ++a)
      putF64(bytes, learning.eta[i][a]);
  for (const auto& table : learning.q)
    for (const auto& row : table)
      for (double v : row)
        putF64(bytes, v);
  putU32(bytes, protocol::crc32(bytes));
  return bytes;
}

void saveLearning(const std::string& file, const control::ActiveLearning& learning,
                  const LearningIdentity& identity) {
  const std::vector<unsigned char> bytes = encodeLearning(learning, identity);
  const auto e = replaceFile(
      file, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
  if (e)
    throw std::runtime_error(e->file + ": cannot save the learning (" + e->step +
                             "): " + std::strerror(e->error));
}

LoadedLearning parseLearning(std::span<const unsigned char> bytes,
                             const LearningIdentity& expected) {
  LoadedLearning out;
  out.status = LoadedLearning::Status::kRefused;
  if (bytes.size() < kHeaderBytes + 4 ||
      !std::equal(kMagic.begin(), kMagic.end(), reinterpret_cast<const char*>(bytes.data()))) {
    out.message = "it is not a walkerd learning file";
    return out;
  }
  const std::uint32_t version = getU32(&bytes[8]);
  if (version != kVersion) {
    out.message = "it has format version " + std::to_string(version) + ", this build reads " +
                  std::to_string(kVersion);
    return out;
  }
  const std::uint32_t samples = getU32(&bytes[12]);
  if (samples > control::kIlcMaxSamples || bytes.size() != fileBytes(samples)) {
    out.message = "it is truncated or has trailing bytes (" + std::to_string(bytes.size()) +
                  " bytes for " + std::to_string(samples) + " samples)";
    return out;
  }
  const std::size_t body = bytes.size() - 4;
  if (protocol::crc32(std::span(bytes).first(body)) != getU32(&bytes[body])) {
    out.message = "its CRC-32 does not match: the file is corrupt";
    return out;
  }
  if (samples != expected.samples) {
    out.message = "it was learned on a repetition of " + std::to_string(samples) +
                  " samples, this one has " + std::to_string(expected.samples) +
                  " (another active.repetition_s or loop.rate_hz)";
    return out;
  }
  if (getU64(&bytes[24]) != expected.period_ns) {
    out.message = "it was learned at a loop period of " + std::to_string(getU64(&bytes[24])) +
                  " ns, this loop runs at " + std::to_string(expected.period_ns) + " ns";
    return out;
  }
  if (getU32(&bytes[20]) != expected.path_crc) {
    out.message = "it was learned on another training path";
    return out;
  }
  auto learning = std::make_unique<control::ActiveLearning>();
  learning->samples = samples;
  learning->repetitions = getU32(&bytes[16]);
  const unsigned char* p = &bytes[kHeaderBytes];
  // The CRC only says the file is what was written: a learning that diverged (or a file made by
  // hand) can hold NaN or infinity, which would become the controller's force.
  for (std::size_t i = 0; i < samples; ++i)
    for (int a = 0; a < 3; ++a, p += 8) {
      learning->eta[i][a] = getF64(p);
      if (!std::isfinite(learning->eta[i][a])) {
        out.message = "its eta of sample " + std::to_string(i) + " is not finite";
        return out;
      }
    }
  for (std::size_t axis = 0; axis < learning->q.size(); ++axis)
    for (auto& row : learning->q[axis])
      for (double& v : row) {
        v = getF64(p);
        p += 8;
        if (!std::isfinite(v)) {
          out.message = "its Q-table of axis " + std::to_string(axis) + " is not finite";
          return out;
        }
      }
  out.status = LoadedLearning::Status::kLoaded;
  out.learning = std::move(learning);
  return out;
}

LoadedLearning loadLearning(const std::string& file, const LearningIdentity& expected) {
  LoadedLearning out;
  struct stat st {};
  if (::stat(file.c_str(), &st) != 0 && errno == ENOENT) return out;  // no learning yet
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    out.status = LoadedLearning::Status::kRefused;
    out.message = "cannot open it";
    return out;
  }
  const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)),
                                         std::istreambuf_iterator<char>());
  return parseLearning(bytes, expected);
}

}  // namespace walker::app
