// The re-estimation thread: fed from the telemetry of a simulated walk, it estimates τ and k
// on its own thread and hands them to a real-time reader through the SeqLock.
#include "walker/app/psr_reestimator.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>
#include <vector>

#include "walker/app/scenario.hpp"
#include "walker/app/walker_config.hpp"

namespace walker::app {
namespace {

const std::vector<telemetry::TelemetryRecord>& walk() {
  static const std::vector<telemetry::TelemetryRecord> records = [] {
    const std::string config = std::string(WALKER_SOURCE_DIR) + "/config/walkerd.toml";
    WalkerConfig c = loadConfig(config);
    c.sim.seed = 31;
    std::vector<telemetry::TelemetryRecord> r;
    runScenario(
        c, config, "ellipse", "tracking", 30.0, "", nullptr,
        [&](const cycle::CycleOutput& out, const sim::TruthRecord&) { r.push_back(out.record); });
    return r;
  }();
  return records;
}

bool waitFor(const PsrReestimator& e, std::uint64_t estimates) {
  for (int i = 0; i < 2000 && e.estimates() < estimates; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  return e.estimates() >= estimates;
}

TEST(PsrReestimator, EstimatesOnItsThreadAndHandsOverToARealTimeReader) {
  util::SeqLock<predict::PsrParameters> handover;
  const std::uint64_t initial_version = handover.version();
  PsrReestimatorOptions o = psrReestimatorOptions(PsrConfig{}, 100.0);
  PsrReestimator estimator(o, handover);
  estimator.start();

  // A "real-time" reader polling as the loop would, while the records stream in.
  std::atomic<bool> done{false};
  std::atomic<int> versions_seen{0};
  std::thread reader([&] {
    std::uint64_t seen = initial_version;
    while (!done.load()) {
      predict::PsrParameters p;
      std::uint64_t v = 0;
      if (handover.tryLoad(p, &v) && v != seen) {
        seen = v;
        ++versions_seen;
      }
    }
  });
  // 3000 records at the loop's pace in chunks: the first estimate after 1000, then one per
  // 500 new records (a producer that outruns the thread gets one estimate on the newest
  // window, not a backlog of stale ones).
  const auto& records = walk();
  bool all_arrived = true;
  for (std::size_t i = 0; i < records.size(); ++i) {
    estimator.publish(records[i]);
    if (i + 1 >= 1000 && (i + 1 - 1000) % 500 == 0)
      all_arrived = all_arrived && waitFor(estimator, 1 + (i + 1 - 1000) / 500);
  }
  done = true;
  reader.join();
  estimator.stop();

  EXPECT_TRUE(all_arrived);
  EXPECT_EQ(estimator.estimates(), 5u);
  EXPECT_EQ(estimator.failedAxes(), 0u);
  EXPECT_GE(versions_seen.load(), 1);
  predict::PsrParameters p;
  ASSERT_TRUE(handover.tryLoad(p));
  for (std::size_t a = 0; a < 3; ++a) {
    EXPECT_TRUE(p.valid[a]);
    // The gait's stride is ~1 s: a delay within a step, a small dimension.
    EXPECT_GE(p.axes[a].delay, 5) << a;
    EXPECT_LE(p.axes[a].delay, 60) << a;
    EXPECT_GE(p.axes[a].dimension, 1) << a;
    EXPECT_LE(p.axes[a].dimension, o.embedding.max_dimension) << a;
  }
}

TEST(PsrReestimator, ASilentSensorIsMarkedInvalidNotEstimated) {
  util::SeqLock<predict::PsrParameters> handover;
  PsrReestimatorOptions o;
  o.first_samples = 500;
  o.period_samples = 500;
  PsrReestimator estimator(o, handover);
  estimator.start();
  for (int i = 0; i < 500; ++i)
    estimator.add(Vec3(0.01 * std::sin(0.1 * i), 0.0, 0.0),
                  Vec3(0.3 + 0.01 * std::cos(0.13 * i), 0.0, 0.0));
  ASSERT_TRUE(waitFor(estimator, 1));
  predict::PsrParameters p;
  ASSERT_TRUE(handover.tryLoad(p));
  EXPECT_FALSE(p.valid[1]);  // constant 0: not enough information
  EXPECT_FALSE(p.valid[2]);
  EXPECT_EQ(estimator.failedAxes(), 2u);
}

TEST(PsrReestimator, StopsPromptlyAndTwice) {
  util::SeqLock<predict::PsrParameters> handover;
  PsrReestimator estimator({}, handover);
  estimator.start();
  estimator.start();
  estimator.stop();
  estimator.stop();
  EXPECT_EQ(estimator.estimates(), 0u);
}

}  // namespace
}  // namespace walker::app
