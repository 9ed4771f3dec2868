// The shipped model in C++ against PyTorch: the committed test vectors (tests/data/fall/, written
// by tools/train_fall.py with the weights of config/fall_model.bin) streamed through the
// predictor the loop runs, one push() per IMU sample. Acceptance: max |ΔP| ≤ 1e-5.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "walker/app/fall_model_file.hpp"
#include "walker/predict/fall_predictor.hpp"

namespace walker::predict {
namespace {

const std::string kSource = WALKER_SOURCE_DIR;

struct Vector {
  double rate_hz = 0;
  std::vector<std::array<double, 6>> samples;
  std::vector<double> p;
};

Vector readVector(const std::string& path) {
  std::ifstream in(path);
  Vector v;
  std::string line, word;
  std::size_t n = 0;
  while (std::getline(in, line) && (line.empty() || line[0] == '#')) {
  }
  std::istringstream(line) >> word >> v.rate_hz;
  in >> word >> n;
  v.samples.resize(n);
  for (auto& s : v.samples)
    for (auto& x : s)
      in >> x;
  in >> word >> n;
  v.p.resize(n);
  for (auto& p : v.p)
    in >> p;
  EXPECT_TRUE(in) << path << ": malformed test vector";
  return v;
}

class FallVectors : public ::testing::TestWithParam<std::string> {};

TEST_P(FallVectors, CppMatchesPyTorchToOneInAHundredThousand) {
  const FallModel model = app::loadFallModel(kSource + "/config/fall_model.bin");
  auto predictor = std::make_unique<FallPredictor>(model, FallPredictorConfig{});
  const Vector v = readVector(kSource + "/tests/data/fall/" + GetParam() + ".txt");
  ASSERT_FALSE(v.samples.empty());
  const auto period = static_cast<std::int64_t>(std::llround(1e9 / v.rate_hz));
  std::vector<float> got;
  for (std::size_t i = 0; i < v.samples.size(); ++i) {
    msg::ImuSample s;
    s.t_ns = static_cast<std::int64_t>(i) * period;
    s.accel_mps2 = Vec3(v.samples[i][0], v.samples[i][1], v.samples[i][2]);
    s.gyro_rps = Vec3(v.samples[i][3], v.samples[i][4], v.samples[i][5]);
    const FallUpdate u = predictor->push(s);
    ASSERT_NE(u.status, FallStatus::kInvalidInput) << "sample " << i;
    if (u.status == FallStatus::kStepped) got.push_back(u.probability);
  }
  ASSERT_EQ(got.size(), v.p.size());
  double worst = 0.0, lo = 1.0, hi = 0.0;
  for (std::size_t k = 0; k < got.size(); ++k) {
    worst = std::max(worst, std::abs(static_cast<double>(got[k]) - v.p[k]));
    lo = std::min(lo, v.p[k]);
    hi = std::max(hi, v.p[k]);
  }
  RecordProperty("max_abs_dp", std::to_string(worst));
  std::printf("%s: %zu steps, P in [%.4f, %.4f], max |dP| = %.3g\n", GetParam().c_str(), got.size(),
              lo, hi, worst);
  EXPECT_LE(worst, 1e-5);
}

INSTANTIATE_TEST_SUITE_P(Committed, FallVectors,
                         ::testing::Values("walk_fall_200hz", "rotations_400hz", "extreme_200hz"));

}  // namespace
}  // namespace walker::predict
