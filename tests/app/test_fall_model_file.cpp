// The fall-model file: the shipped one loads; every kind of damage is refused by name.
#include "walker/app/fall_model_file.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <limits>
#include <vector>

#include "walker/predict/fall_predictor.hpp"
#include "walker/protocol/crc32.hpp"

namespace walker::app {
namespace {

const std::string kShipped = std::string(WALKER_SOURCE_DIR) + "/config/fall_model.bin";

template <typename T>
void put(std::vector<unsigned char>& b, std::size_t at, T v) {
  std::memcpy(b.data() + at, &v, sizeof v);
}

/// A valid file written independently of tools/fall/modelfile.py, from the documented layout.
std::vector<unsigned char> validFile(std::uint16_t hidden1 = predict::kFallHidden1) {
  const std::size_t n = predict::ShippedFallNetwork::Weights::kCount;
  const std::string meta = R"({"test":true})";
  std::vector<unsigned char> b(kFallModelHeaderBytes + 4 * n + meta.size() + 4, 0);
  std::memcpy(b.data(), kFallModelMagic, 8);
  put<std::uint16_t>(b, 8, 1);
  put<std::uint16_t>(b, 10, 128);
  const std::uint16_t shape[6] = {6, hidden1, 32, 32, 25, 2};
  for (int i = 0; i < 6; ++i)
    put<std::uint16_t>(b, 12 + 2 * static_cast<std::size_t>(i), shape[i]);
  const float params[5] = {50.0F, 0.6F, 0.1F, 0.3F, 1.0F};
  for (int i = 0; i < 5; ++i)
    put<float>(b, 24 + 4 * static_cast<std::size_t>(i), params[i]);
  for (int i = 0; i < 6; ++i) {
    put<float>(b, 44 + 4 * static_cast<std::size_t>(i), i == 2 ? 9.8F : 0.0F);
    put<float>(b, 68 + 4 * static_cast<std::size_t>(i), 2.0F);
  }
  put<std::uint32_t>(b, 92, static_cast<std::uint32_t>(n));
  put<std::uint32_t>(b, 96, static_cast<std::uint32_t>(meta.size()));
  for (std::size_t i = 0; i < n; ++i)
    put<float>(b, 128 + 4 * i, 0.01F * static_cast<float>(i % 7));
  std::memcpy(b.data() + 128 + 4 * n, meta.data(), meta.size());
  put<std::uint32_t>(b, b.size() - 4, protocol::crc32(std::span(b).first(b.size() - 4)));
  return b;
}

void reseal(std::vector<unsigned char>& b) {
  put<std::uint32_t>(b, b.size() - 4, protocol::crc32(std::span(b).first(b.size() - 4)));
}

std::string errorOf(const std::vector<unsigned char>& b) {
  try {
    parseFallModel(b, "m.bin");
  } catch (const FallModelError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(FallModelFile, TheShippedModelLoadsAndFitsThisBuild) {
  const predict::FallModel m = loadFallModel(kShipped);
  EXPECT_EQ(m.hidden1, predict::kFallHidden1);
  EXPECT_EQ(m.window, predict::kFallWindow);
  EXPECT_DOUBLE_EQ(m.rate_hz, 50.0);
  EXPECT_NE(m.metadata.find("\"split\""), std::string::npos);  // provenance travels with it
  EXPECT_NO_THROW(predict::FallPredictor(m, {}));
  std::ifstream f(kShipped, std::ios::binary | std::ios::ate);
  EXPECT_LT(static_cast<long>(f.tellg()), 1 << 20);  // < 1 MB
}

TEST(FallModelFile, AnIndependentlyWrittenFileParses) {
  const predict::FallModel m = parseFallModel(validFile(), "m.bin");
  EXPECT_FLOAT_EQ(static_cast<float>(m.alarm.threshold), 0.6F);
  EXPECT_DOUBLE_EQ(m.std[3], 2.0);
  EXPECT_EQ(m.metadata, R"({"test":true})");
}

TEST(FallModelFile, AFlippedByteIsACrcMismatch) {
  auto b = validFile();
  b[500] ^= 0x40;
  EXPECT_EQ(errorOf(b), "m.bin: CRC mismatch: the file is corrupt");
}

TEST(FallModelFile, TruncationIsNamedWithTheSizes) {
  auto b = validFile();
  b.resize(b.size() - 100);
  EXPECT_NE(errorOf(b).find("m.bin: truncated: "), std::string::npos) << errorOf(b);
  b.resize(60);
  EXPECT_NE(errorOf(b).find("shorter than the 128-byte header"), std::string::npos);
  EXPECT_NE(errorOf({}).find("no WALKFALL magic"), std::string::npos);
}

TEST(FallModelFile, TrailingGarbageIsRefused) {
  auto b = validFile();
  b.push_back(0);
  EXPECT_NE(errorOf(b).find("trailing garbage"), std::string::npos);
}

TEST(FallModelFile, OtherFilesAndVersionsAreRefused) {
  auto b = validFile();
  b[0] = 'X';
  EXPECT_NE(errorOf(b).find("not a walkerd fall-model file"), std::string::npos);
  b = validFile();
  put<std::uint16_t>(b, 8, 2);
  reseal(b);
  EXPECT_NE(errorOf(b).find("format version 2, this build reads version 1"), std::string::npos);
}

TEST(FallModelFile, AModelOfOtherSizesIsAMismatchNamingTheShape) {
  // A consistent 2×64 file (correct CRC): refused because this build is compiled for 32.
  auto b = validFile(64);
  EXPECT_NE(errorOf(b).find("hidden1 is 64, this build is compiled for 32"), std::string::npos)
      << errorOf(b);
}

TEST(FallModelFile, NonFiniteWeightsAndBadParametersAreRefused) {
  auto b = validFile();
  put<float>(b, 128 + 4 * 17, std::numeric_limits<float>::quiet_NaN());
  reseal(b);
  EXPECT_NE(errorOf(b).find("weight 17 is not finite"), std::string::npos);
  b = validFile();
  put<float>(b, 68 + 4, 0.0F);  // std of channel 1
  reseal(b);
  EXPECT_NE(errorOf(b).find("input std 1 must be finite and > 0"), std::string::npos);
  b = validFile();
  put<float>(b, 28, 1.5F);  // threshold
  reseal(b);
  EXPECT_NE(errorOf(b).find("alarm threshold must be in (0, 1)"), std::string::npos);
}

// Found by tests/fuzz/fuzz_fall_model.cpp (tests/fuzz/corpus/fall_model/crash-no-weights): a
// header announcing no weights made the loader memcpy into an empty vector's null data(),
// undefined behaviour before the shape check refused it: `make asan` (UBSan: "null pointer
// passed as argument 1") fails this test without the fix.
TEST(FallModelFile, AFileWithoutWeightsIsRefusedByTheShapeCheck) {
  auto b = validFile();
  const std::size_t n = predict::ShippedFallNetwork::Weights::kCount;
  b.erase(b.begin() + 128, b.begin() + 128 + static_cast<std::ptrdiff_t>(4 * n));
  put<std::uint32_t>(b, 92, 0);
  reseal(b);
  EXPECT_NE(errorOf(b).find("m.bin: weight block has 0 values"), std::string::npos) << errorOf(b);
}

TEST(FallModelFile, AMissingFileNamesThePath) {
  try {
    loadFallModel("/nonexistent/fall_model.bin");
    FAIL();
  } catch (const FallModelError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/fall_model.bin: cannot open fall-model file");
  }
}

}  // namespace
}  // namespace walker::app
