// The active-training learning file (src/app/ilc_store.cpp, parseLearning: what loadLearning
// does with the file's bytes) on arbitrary files. Random bytes almost never carry the right
// CRC-32 or identity, so every input is checked a second time "repaired": its CRC recomputed
// and the identity expected being the one its header names, which reaches the decoding.
// Checked: a file is loaded or refused with a non-empty reason, never half-loaded; a loaded
// learning has the expected number of samples and only finite values (η̂ and the Q-tables feed
// the controller), and encodes back to the very bytes it came from.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

#include "fuzz_check.hpp"
#include "walker/app/ilc_store.hpp"
#include "walker/protocol/crc32.hpp"

namespace {

using namespace walker::app;

std::uint32_t u32(const std::vector<unsigned char>& b, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i)
    v = (v << 8) | b[at + static_cast<std::size_t>(i)];
  return v;
}

void check(std::span<const unsigned char> bytes, const LearningIdentity& expected) {
  const LoadedLearning l = parseLearning(bytes, expected);
  if (l.status != LoadedLearning::Status::kLoaded) {
    FUZZ_CHECK(l.status == LoadedLearning::Status::kRefused);
    FUZZ_CHECK(!l.message.empty() && l.learning == nullptr);
    return;
  }
  FUZZ_CHECK(l.learning != nullptr && l.learning->samples == expected.samples);
  for (std::size_t i = 0; i < l.learning->samples; ++i)
    FUZZ_CHECK(l.learning->eta[i].allFinite());
  for (const auto& table : l.learning->q)
    for (const auto& row : table)
      for (double v : row)
        FUZZ_CHECK(std::isfinite(v));
  const std::vector<unsigned char> again = encodeLearning(*l.learning, expected);
  FUZZ_CHECK(std::equal(bytes.begin(), bytes.end(), again.begin(), again.end()));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const unsigned char> bytes(data, size);
  check(bytes, {10, 10'000'000, 0x12345678});
  if (size < 36) return 0;
  std::vector<unsigned char> fixed(bytes.begin(), bytes.end());
  const std::uint32_t crc = walker::protocol::crc32(std::span(fixed).first(size - 4));
  for (std::size_t i = 0; i < 4; ++i)
    fixed[size - 4 + i] = static_cast<unsigned char>(crc >> (8 * i));
  LearningIdentity named;
  named.samples = u32(fixed, 12);
  named.path_crc = u32(fixed, 20);
  named.period_ns = u32(fixed, 24) | std::uint64_t{u32(fixed, 28)} << 32;
  check(fixed, named);
  return 0;
}
