// The fall-model loader (src/app/fall_model_file.cpp, parseFallModel) on arbitrary files.
// Random bytes almost never carry the right CRC-32, so every input is parsed a second time with
// its CRC recomputed (where its header's sizes put it), which reaches the shape and value
// checks behind it.
// Checked: a file gives a model or a FallModelError — nothing else escapes — whose message
// starts with the file's name and says something; an accepted model passes validate() and its
// weights load into the network.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <vector>

#include "fuzz_check.hpp"
#include "walker/app/fall_model_file.hpp"
#include "walker/protocol/crc32.hpp"

namespace {

using namespace walker::app;

constexpr char kSource[] = "<fuzz>";

void parse(std::span<const unsigned char> bytes) {
  try {
    const walker::predict::FallModel m = parseFallModel(bytes, kSource);
    FUZZ_CHECK(m.validate().empty());
    (void)m.networkWeights();
  } catch (const FallModelError& e) {
    const std::string what = e.what();
    FUZZ_CHECK(what.rfind(std::string(kSource) + ": ", 0) == 0);
    FUZZ_CHECK(what.size() > sizeof kSource + 1);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const unsigned char> bytes(data, size);
  parse(bytes);
  if (size < kFallModelHeaderBytes + 4) return 0;
  std::vector<unsigned char> fixed(bytes.begin(), bytes.end());
  const std::uint32_t crc = walker::protocol::crc32(std::span(fixed).first(size - 4));
  std::memcpy(fixed.data() + size - 4, &crc, 4);  // little-endian (the loader asserts it)
  parse(fixed);
  return 0;
}
