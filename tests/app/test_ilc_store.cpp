// The learning file: atomic, checksummed, versioned, and refused — never trusted — when it does
// not belong to this repetition.
#include "walker/app/ilc_store.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "walker/path/training_path.hpp"

namespace walker::app {
namespace {

namespace fs = std::filesystem;

const path::TrainingPath kPath(Vec2(2.0, 2.0), Vec2(1.0, 1.0), 0.5, std::numbers::pi / 4);

class LearningFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        fs::temp_directory_path() /
        ("walker_ilc_store_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
         "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    file_ = (dir_ / "session.ilc").string();
    id_ = learningIdentity(kPath, 2000, 0.01);
    learning_ = std::make_unique<control::ActiveLearning>();
    learning_->samples = 2000;
    learning_->repetitions = 7;
    for (std::size_t i = 0; i < 2000; ++i) {
      const auto x = static_cast<double>(i);
      learning_->eta[i] = Vec3(std::sin(0.01 * x), 1.0 / (1.0 + x), -std::numbers::pi * 1e-3 * x);
    }
    learning_->q[2][1][0] = -123.456789;
    learning_->q[0][2][2] = 99.999;
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::vector<char> bytes() const {
    std::ifstream in(file_, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }
  void write(const std::vector<char>& b) const {
    std::ofstream out(file_, std::ios::binary | std::ios::trunc);
    out.write(b.data(), static_cast<std::streamsize>(b.size()));
  }

  fs::path dir_;
  std::string file_;
  LearningIdentity id_;
  std::unique_ptr<control::ActiveLearning> learning_;
};

TEST_F(LearningFile, RoundTripsBitForBit) {
  saveLearning(file_, *learning_, id_);
  const LoadedLearning l = loadLearning(file_, id_);
  ASSERT_EQ(l.status, LoadedLearning::Status::kLoaded) << l.message;
  EXPECT_EQ(l.learning->samples, 2000u);
  EXPECT_EQ(l.learning->repetitions, 7u);
  for (std::size_t i = 0; i < 2000; ++i)
    ASSERT_EQ(l.learning->eta[i], learning_->eta[i]) << i;
  EXPECT_EQ(l.learning->q, learning_->q);
  EXPECT_FALSE(fs::exists(file_ + ".tmp"));  // renamed into place
}

TEST_F(LearningFile, AMissingFileIsNotAnError) {
  EXPECT_EQ(loadLearning(file_, id_).status, LoadedLearning::Status::kMissing);
}

TEST_F(LearningFile, AnyFlippedByteIsRefused) {
  saveLearning(file_, *learning_, id_);
  const std::vector<char> good = bytes();
  for (std::size_t at : {std::size_t{16}, std::size_t{40}, good.size() / 2, good.size() - 30}) {
    std::vector<char> bad = good;
    bad[at] = static_cast<char>(bad[at] ^ 0x10);
    write(bad);
    const LoadedLearning l = loadLearning(file_, id_);
    EXPECT_EQ(l.status, LoadedLearning::Status::kRefused) << at;
    EXPECT_NE(l.message.find("CRC-32"), std::string::npos) << at << ": " << l.message;
    EXPECT_EQ(l.learning, nullptr);
  }
}

TEST_F(LearningFile, ATruncatedFileIsRefused) {
  saveLearning(file_, *learning_, id_);
  std::vector<char> b = bytes();
  b.resize(b.size() - 100);  // a write that stopped half way
  write(b);
  const LoadedLearning l = loadLearning(file_, id_);
  EXPECT_EQ(l.status, LoadedLearning::Status::kRefused);
  EXPECT_NE(l.message.find("truncated"), std::string::npos) << l.message;
}

TEST_F(LearningFile, AnotherPathLengthIsRefusedWithBothLengths) {
  auto shorter = std::make_unique<control::ActiveLearning>();
  shorter->samples = 1000;
  saveLearning(file_, *shorter, learningIdentity(kPath, 1000, 0.01));
  const LoadedLearning l = loadLearning(file_, id_);
  EXPECT_EQ(l.status, LoadedLearning::Status::kRefused);
  EXPECT_NE(l.message.find("repetition of 1000 samples, this one has 2000"), std::string::npos)
      << l.message;
}

TEST_F(LearningFile, AnotherLoopPeriodOrPathIsRefused) {
  saveLearning(file_, *learning_, learningIdentity(kPath, 2000, 0.005));
  EXPECT_NE(loadLearning(file_, id_).message.find("loop period"), std::string::npos);
  const path::TrainingPath other(Vec2(2.0, 2.0), Vec2(0.8, 0.8), 0.5, std::numbers::pi / 4);
  saveLearning(file_, *learning_, learningIdentity(other, 2000, 0.01));
  EXPECT_NE(loadLearning(file_, id_).message.find("another training path"), std::string::npos);
}

TEST_F(LearningFile, SomethingElseOrAnotherVersionIsRefused) {
  write({'h', 'e', 'l', 'l', 'o'});
  EXPECT_NE(loadLearning(file_, id_).message.find("not a walkerd learning file"),
            std::string::npos);
  saveLearning(file_, *learning_, id_);
  std::vector<char> b = bytes();
  b[8] = 2;  // version 2
  write(b);
  EXPECT_NE(loadLearning(file_, id_).message.find("version 2"), std::string::npos);
}

// Found by tests/fuzz/fuzz_learning.cpp (tests/fuzz/corpus/learning/crash-nonfinite-q): with a
// right CRC, a NaN or infinity was loaded into η̂ or the Q-tables, i.e. into the controller.
TEST_F(LearningFile, ANonFiniteValueIsRefusedThoughItsCrcMatches) {
  learning_->q[1][0][2] = std::numeric_limits<double>::quiet_NaN();
  saveLearning(file_, *learning_, id_);
  LoadedLearning l = loadLearning(file_, id_);
  EXPECT_EQ(l.status, LoadedLearning::Status::kRefused);
  EXPECT_EQ(l.message, "its Q-table of axis 1 is not finite");
  EXPECT_EQ(l.learning, nullptr);
  learning_->q[1][0][2] = 0.0;
  learning_->eta[1999].z() = -std::numeric_limits<double>::infinity();
  saveLearning(file_, *learning_, id_);
  l = loadLearning(file_, id_);
  EXPECT_EQ(l.status, LoadedLearning::Status::kRefused);
  EXPECT_EQ(l.message, "its eta of sample 1999 is not finite");
}

TEST_F(LearningFile, ALeftoverTemporaryFileDoesNotMatter) {
  saveLearning(file_, *learning_, id_);
  {
    std::ofstream junk(file_ + ".tmp");  // a save that was killed before its rename
    junk << "half a file";
  }
  EXPECT_EQ(loadLearning(file_, id_).status, LoadedLearning::Status::kLoaded);
  learning_->repetitions = 8;
  saveLearning(file_, *learning_, id_);  // and the next save simply replaces it
  EXPECT_EQ(loadLearning(file_, id_).learning->repetitions, 8u);
  EXPECT_FALSE(fs::exists(file_ + ".tmp"));
}

TEST_F(LearningFile, AnUnwritableDirectoryIsAnErrorNamingTheFile) {
  const std::string nowhere = (dir_ / "no" / "such" / "dir" / "x.ilc").string();
  try {
    saveLearning(nowhere, *learning_, id_);
    FAIL() << "saved";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("x.ilc.tmp"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace walker::app
