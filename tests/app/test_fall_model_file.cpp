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

// Format 3's offsets (docs/fall_predictor.md, "Model file"), written out here on purpose: the
// test checks the reader against the documented layout, not against the reader's constants.
constexpr std::size_t kMembers = 30, kRate = 32, kGuard = 36, kCaution = 52, kMean = 68, kStd = 108,
                      kTau = 148, kWeightCount = 152, kMetaBytes = 156, kWeights = 256;

/// A valid file written independently of tools/fall/modelfile.py, from the documented layout.
std::vector<unsigned char> validFile(std::uint16_t hidden1 = predict::kFallHidden1,
                                     std::uint16_t feature_set = 1) {
  const std::size_t n = predict::ShippedFallNetwork::Weights::kCount;
  const std::string meta = R"({"test":true})";
  std::vector<unsigned char> b(kFallModelHeaderBytes + 4 * n + meta.size() + 4, 0);
  std::memcpy(b.data(), kFallModelMagic, 8);
  put<std::uint16_t>(b, 8, 3);
  put<std::uint16_t>(b, 10, 256);
  const std::uint16_t shape[10] = {10,
                                   hidden1,
                                   32,
                                   32,
                                   25,
                                   2,
                                   feature_set,
                                   predict::kFallConvChannels,
                                   predict::kFallConvKernel,
                                   predict::kFallMembers};
  for (int i = 0; i < 10; ++i)
    put<std::uint16_t>(b, 12 + 2 * static_cast<std::size_t>(i), shape[i]);
  // rate; FALL_GUARD's threshold, debounce, release threshold, release s; CAUTION's
  const float params[9] = {50.0F, 0.6F, 0.1F, 0.3F, 1.0F, 0.3F, 0.0F, 0.15F, 1.0F};
  for (int i = 0; i < 9; ++i)
    put<float>(b, kRate + 4 * static_cast<std::size_t>(i), params[i]);
  for (int i = 0; i < 10; ++i) {
    put<float>(b, kMean + 4 * static_cast<std::size_t>(i), i == 2 ? 9.8F : 0.0F);
    put<float>(b, kStd + 4 * static_cast<std::size_t>(i), 2.0F);
  }
  put<float>(b, kTau, 0.25F);
  put<std::uint32_t>(b, kWeightCount, static_cast<std::uint32_t>(n));
  put<std::uint32_t>(b, kMetaBytes, static_cast<std::uint32_t>(meta.size()));
  for (std::size_t i = 0; i < n; ++i)
    put<float>(b, kWeights + 4 * i, 0.01F * static_cast<float>(i % 7));
  std::memcpy(b.data() + kWeights + 4 * n, meta.data(), meta.size());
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
  // Issue 14 bounded one network at 256 KiB; issue 21 ships four members (67 848 bytes each).
  EXPECT_LE(static_cast<long>(f.tellg()), 320 << 10);
}

TEST(FallModelFile, AnIndependentlyWrittenFileParses) {
  const predict::FallModel m = parseFallModel(validFile(), "m.bin");
  EXPECT_FLOAT_EQ(static_cast<float>(m.guard.threshold), 0.6F);
  EXPECT_FLOAT_EQ(static_cast<float>(m.guard.debounce_s), 0.1F);
  EXPECT_FLOAT_EQ(static_cast<float>(m.caution.threshold), 0.3F);
  EXPECT_FLOAT_EQ(static_cast<float>(m.caution.release_threshold), 0.15F);
  EXPECT_EQ(m.members, predict::kFallMembers);
  EXPECT_DOUBLE_EQ(m.std[9], 2.0);
  EXPECT_EQ(m.feature_set, 1);
  EXPECT_FLOAT_EQ(static_cast<float>(m.tilt_tau_s), 0.25F);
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
  EXPECT_NE(errorOf(b).find("shorter than the 256-byte header"), std::string::npos);
  b.resize(9);
  EXPECT_NE(errorOf(b).find("9 bytes, no format version"), std::string::npos) << errorOf(b);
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
  put<std::uint16_t>(b, 8, 4);
  reseal(b);
  EXPECT_NE(errorOf(b).find("format version 4, this build reads version 3"), std::string::npos);
}

// The model of issue 4, as it shipped (format 1: six raw inputs, a 128-byte header): refused by
// its version, whatever else its header says, with the way out.
TEST(FallModelFile, AModelOfTheOldFormatIsRefusedNamingBothVersions) {
  const std::string old = std::string(WALKER_SOURCE_DIR) + "/tests/data/fall/format1_model.bin";
  try {
    loadFallModel(old);
    FAIL() << "a format-1 file was accepted";
  } catch (const FallModelError& e) {
    EXPECT_NE(std::string(e.what()).find("format1_model.bin: format version 1, this build reads "
                                         "version 3 (format 1 models have the six raw inputs"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("make train"), std::string::npos);
  }
}

// Issue 14's model as it shipped (format 2: one operating point): refused by its version.
TEST(FallModelFile, AModelWithOneOperatingPointIsRefusedNamingBothVersions) {
  const std::string old = std::string(WALKER_SOURCE_DIR) + "/tests/data/fall/format2_model.bin";
  try {
    loadFallModel(old);
    FAIL() << "a format-2 file was accepted";
  } catch (const FallModelError& e) {
    EXPECT_NE(std::string(e.what()).find("format2_model.bin: format version 2, this build reads "
                                         "version 3 (format 2 models carry one operating point"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("FALL_GUARD's and CAUTION's"), std::string::npos);
  }
}

// Issue 21, bad input: a tier without its threshold, or CAUTION's at or above FALL_GUARD's, is
// refused at load naming the field.
TEST(FallModelFile, ATierWithoutItsThresholdOrCautionAboveTheGuardIsRefused) {
  auto b = validFile();
  put<float>(b, kCaution, 0.0F);
  reseal(b);
  EXPECT_NE(errorOf(b).find("caution operating point: threshold missing (0)"), std::string::npos)
      << errorOf(b);
  b = validFile();
  put<float>(b, kGuard, 0.0F);
  reseal(b);
  EXPECT_NE(errorOf(b).find("guard (FALL_GUARD) operating point: threshold missing (0)"),
            std::string::npos)
      << errorOf(b);
  b = validFile();
  put<float>(b, kCaution, 0.6F);  // = FALL_GUARD's
  put<float>(b, kCaution + 8, 0.3F);
  reseal(b);
  EXPECT_NE(errorOf(b).find("caution threshold 0.600000 is not below the guard threshold "
                            "0.600000"),
            std::string::npos)
      << errorOf(b);
}

TEST(FallModelFile, AnotherEnsembleSizeIsAMismatchNamingTheShape) {
  auto b = validFile();
  put<std::uint16_t>(b, kMembers, predict::kFallMembers + 1);
  reseal(b);
  EXPECT_NE(
      errorOf(b).find("ensemble members is " + std::to_string(predict::kFallMembers + 1) +
                      ", this build is compiled for " + std::to_string(predict::kFallMembers)),
      std::string::npos)
      << errorOf(b);
}

TEST(FallModelFile, AnotherFeatureSetOrTiltConstantIsRefused) {
  EXPECT_NE(errorOf(validFile(32, 0)).find("feature set is 0, this build is compiled for 1"),
            std::string::npos)
      << errorOf(validFile(32, 0));
  auto b = validFile();
  put<float>(b, kTau, 0.5F);
  reseal(b);
  EXPECT_NE(errorOf(b).find("tilt time constant is 0.500000 s, this build computes 0.250000 s"),
            std::string::npos)
      << errorOf(b);
}

TEST(FallModelFile, AModelOfOtherSizesIsAMismatchNamingTheShape) {
  // A consistent 2×64 file (correct CRC): refused because this build is compiled for 32.
  auto b = validFile(64);
  EXPECT_NE(errorOf(b).find("hidden1 is 64, this build is compiled for 32"), std::string::npos)
      << errorOf(b);
}

TEST(FallModelFile, NonFiniteWeightsAndBadParametersAreRefused) {
  auto b = validFile();
  put<float>(b, kWeights + 4 * 17, std::numeric_limits<float>::quiet_NaN());
  reseal(b);
  EXPECT_NE(errorOf(b).find("weight 17 is not finite"), std::string::npos);
  b = validFile();
  put<float>(b, kStd + 4, 0.0F);  // std of channel 1
  reseal(b);
  EXPECT_NE(errorOf(b).find("input std 1 must be finite and > 0"), std::string::npos);
  b = validFile();
  put<float>(b, kGuard, 1.5F);
  reseal(b);
  EXPECT_NE(errorOf(b).find("guard (FALL_GUARD) operating point: threshold 1.500000 must be in "
                            "(0, 1)"),
            std::string::npos)
      << errorOf(b);
}

// Found by tests/fuzz/fuzz_fall_model.cpp (tests/fuzz/corpus/fall_model/crash-no-weights): a
// header announcing no weights made the loader memcpy into an empty vector's null data(),
// undefined behaviour before the shape check refused it: `make asan` (UBSan: "null pointer
// passed as argument 1") fails this test without the fix.
TEST(FallModelFile, AFileWithoutWeightsIsRefusedByTheShapeCheck) {
  auto b = validFile();
  const std::size_t n = predict::ShippedFallNetwork::Weights::kCount;
  b.erase(b.begin() + kWeights, b.begin() + kWeights + static_cast<std::ptrdiff_t>(4 * n));
  put<std::uint32_t>(b, kWeightCount, 0);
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
