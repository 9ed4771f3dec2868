// Closed loop of the tracking-only controller around the simulated walker (issue 2 acceptance).
#include "walker/sim/closed_loop.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "walker/app/csv_telemetry.hpp"
#include "walker/control/tracking_controller.hpp"
#include "walker/path/path.hpp"

namespace walker::sim {
namespace {

struct Recorder final : telemetry::TelemetrySink {
  void publish(const telemetry::TelemetryRecord& r) override {
    rows.push_back(app::telemetryCsvRow(r));
  }
  std::vector<std::string> rows;
};

const path::EllipsePath kEllipse(20.0, 10.0, 4.0, 0.7853981633974483);

RunSummary runEllipse(const SimParams& p, double seconds, Recorder* rec = nullptr) {
  const model::RobotModel model{model::RobotParams{}};
  control::TrackingController ctrl(model, {}, {});
  SimulatedWalker w(p);
  ClosedLoop loop(w, ctrl, kEllipse, 100.0);
  return loop.run(seconds, rec);
}

TEST(ClosedLoop, TrackingControllerFollowsTheEllipseWithoutIncoordination) {
  const RunSummary s = runEllipse(SimParams{}, 60.0);
  ASSERT_TRUE(s.completed) << s.error;
  RecordProperty("rms_position_error_m", std::to_string(s.rms_position_error_m));
  EXPECT_LT(s.rms_position_error_m, 0.01);
  EXPECT_LT(s.rms_velocity_error.head<2>().maxCoeff(), 0.01);
  EXPECT_FALSE(s.fall.fell);
  EXPECT_LE(s.max_force_n, 60.0);
  EXPECT_LE(s.max_force_rate_nps, 600.0 + 1e-6);
  EXPECT_EQ(s.invalid_outputs, 0);
}

TEST(ClosedLoop, TrackingControllerFollowsDespitePlantMismatch) {
  SimParams p;
  p.plant.body.robot_mass_kg *= 1.2;
  p.plant.body.patient_mass_kg *= 1.2;
  p.plant.body.cog_offset_m *= 2.0;
  const RunSummary s = runEllipse(p, 60.0);
  ASSERT_TRUE(s.completed) << s.error;
  EXPECT_LT(s.rms_position_error_m, 0.02);
}

TEST(ClosedLoop, TrackingControllerLetsTheIncoordinatedPatientFall) {
  // The tracking-only controller ignores the patient (paper 000 §3.3): whenever the legs give
  // out for good (fatigue) the patient falls; a stumble may be recovered.
  int fell = 0, fatigue = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    SimParams p;
    p.seed = seed;
    p.incoordination.enabled = true;
    const RunSummary s = runEllipse(p, 60.0);
    ASSERT_TRUE(s.completed) << s.error;
    if (s.event.kind == IncoordinationKind::kFatigue) {
      ++fatigue;
      EXPECT_TRUE(s.fall.fell) << "seed " << seed;
    }
    if (s.fall.fell) {
      ++fell;
      EXPECT_GT(s.fall.onset_s, s.event.onset_s);
    }
  }
  RecordProperty("falls_of_20", std::to_string(fell));
  std::printf("tracking-only controller: patient fell in %d of 20 seeds (%d fatigue events)\n",
              fell, fatigue);
  EXPECT_GE(fell, 10);
}

TEST(ClosedLoop, SameSeedGivesIdenticalTelemetry) {
  SimParams p;
  p.seed = 77;
  p.incoordination.enabled = true;
  p.randomize_cog = true;
  Recorder a, b, c;
  runEllipse(p, 20.0, &a);
  runEllipse(p, 20.0, &b);
  p.seed = 78;
  runEllipse(p, 20.0, &c);
  ASSERT_EQ(a.rows.size(), 2000u);
  EXPECT_EQ(a.rows, b.rows);
  EXPECT_NE(a.rows, c.rows);
}

}  // namespace
}  // namespace walker::sim
