// The paced reference (control/paced_reference.hpp): the prescription's clock against the
// patient's lag, edge by edge — untouched below wait_start, stopped beyond wait_full, never a
// step in the reference's velocity, the horizon consistent with the pace.
#include "walker/control/paced_reference.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include <gtest/gtest.h>

namespace walker::control {
namespace {

const path::LinePath kLine(Vec2::Zero(), 0.0, 0.4, 100.0, 0.0);  // 0.4 m/s along x

struct Clock {
  PacedReference ref;
  double t = 0.0;
  explicit Clock(const PacingParams& p) : ref(p) { ref.start(kLine); }
  path::PathSample step(double lag, bool caution = false) {
    t += 0.01;
    ref.advance(t, lag, caution);
    return ref.at(t);
  }
};

TEST(PacedReference, ALagBelowWaitStartLeavesThePrescriptionsTiming) {
  Clock r(PacingParams{});
  for (int k = 0; k < 1000; ++k) {
    const path::PathSample s = r.step(0.049);
    ASSERT_NEAR(s.pose.x(), 0.4 * r.t, 1e-9);
    ASSERT_NEAR(s.velocity.x(), 0.4, 1e-12);
  }
  EXPECT_EQ(r.ref.rate(), 1.0);
}

TEST(PacedReference, ALagBeyondWaitFullStopsTheReferenceWithoutAStep) {
  Clock r(PacingParams{});
  for (int k = 0; k < 100; ++k)
    r.step(0.0);
  double last_v = r.ref.at(r.t).velocity.x();
  double x_at_stop = 0.0;
  for (int k = 0; k < 200; ++k) {
    const path::PathSample s = r.step(0.2);
    // The rate falls at 2 /s at most: the velocity changes by at most 0.4 × 0.02 per cycle.
    EXPECT_LE(std::abs(s.velocity.x() - last_v), 0.4 * 2.0 * 0.01 + 1e-12);
    last_v = s.velocity.x();
    x_at_stop = s.pose.x();
  }
  EXPECT_EQ(r.ref.rate(), 0.0);
  EXPECT_EQ(r.ref.at(r.t).velocity.x(), 0.0);
  for (int k = 0; k < 100; ++k)
    EXPECT_EQ(r.step(0.2).pose.x(), x_at_stop);  // the walker waits on the path
}

TEST(PacedReference, BetweenTheThresholdsThePaceIsLinearInTheLag) {
  Clock r(PacingParams{});  // 0.05 … 0.15 m
  for (int k = 0; k < 300; ++k)
    r.step(0.07);
  EXPECT_NEAR(r.ref.rate(), 0.8, 1e-12);
  EXPECT_NEAR(r.ref.at(r.t).velocity.x(), 0.32, 1e-12);
  EXPECT_NEAR(r.ref.at(r.t).acceleration.x(), 0.0, 1e-12);
}

TEST(PacedReference, TheHorizonLooksAheadAtTheCurrentPace) {
  Clock r(PacingParams{});
  for (int k = 0; k < 300; ++k)
    r.step(0.10);  // ρ = 0.5
  const double tau = r.ref.pathTime();
  EXPECT_NEAR(r.ref.at(r.t + 1.0).pose.x(), 0.4 * (tau + 0.5), 1e-9);
}

TEST(PacedReference, ThePatientCatchingUpResumesThePrescription) {
  Clock r(PacingParams{});
  for (int k = 0; k < 200; ++k)
    r.step(0.3);
  ASSERT_EQ(r.ref.rate(), 0.0);
  for (int k = 0; k < 100; ++k)
    r.step(0.0);
  EXPECT_EQ(r.ref.rate(), 1.0);
}

TEST(PacedReference, AnUnknownLagWaits) {
  Clock r(PacingParams{});
  for (int k = 0; k < 100; ++k)
    r.step(std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(r.ref.rate(), 0.0);
  EXPECT_TRUE(r.ref.at(r.t).pose.allFinite());
}

TEST(PacedReference, DisabledItIsThePrescription) {
  PacingParams p;
  p.enabled = false;
  Clock r(p);
  for (int k = 0; k < 100; ++k) {
    const path::PathSample s = r.step(1.0);
    EXPECT_NEAR(s.pose.x(), 0.4 * r.t, 1e-9);
  }
  EXPECT_EQ(r.ref.duration(), kLine.duration());
}

TEST(PacedReference, DurationStretchesWithThePace) {
  Clock r(PacingParams{});
  for (int k = 0; k < 300; ++k)
    r.step(0.10);
  const double rest = kLine.duration() - r.ref.pathTime();
  EXPECT_NEAR(r.ref.duration(), r.t + rest / 0.5, 1e-9);
  for (int k = 0; k < 300; ++k)
    r.step(0.5);
  EXPECT_TRUE(std::isinf(r.ref.duration()));
}

// Issue 21: CAUTION eases the pace to caution_pace_scale at caution_rate_change_per_s, and
// the prescription comes back at the same rate once it ends — never a step in the velocity.
TEST(PacedReference, CautionEasesThePaceAndItResumesWithoutAStep) {
  PacingParams p;  // pace 0.6, 1 /s, lag thresholds halved
  Clock r(p);
  for (int k = 0; k < 100; ++k)
    r.step(0.0);
  double last_v = r.ref.at(r.t).velocity.x();
  auto within = [&](const path::PathSample& s, double rate) {
    const bool ok = std::abs(s.velocity.x() - last_v) <= 0.4 * rate * 0.01 + 1e-12;
    last_v = s.velocity.x();
    return ok;
  };
  for (int k = 0; k < 100; ++k)  // 1 s of CAUTION: 1 − 0.6 takes 0.4 s at 1 /s
    ASSERT_TRUE(within(r.step(0.0, true), 1.0)) << k;
  EXPECT_DOUBLE_EQ(r.ref.rate(), 0.6);
  EXPECT_TRUE(r.ref.recovering());
  for (int k = 0; k < 100; ++k)  // CAUTION ended: back at 1 /s, not at max_rate_change's 2 /s
    ASSERT_TRUE(within(r.step(0.0, false), 1.0)) << k;
  EXPECT_DOUBLE_EQ(r.ref.rate(), 1.0);
  EXPECT_FALSE(r.ref.recovering());
}

TEST(PacedReference, CautionTightensTheLagPacing) {
  Clock plain(PacingParams{}), careful(PacingParams{});
  for (int k = 0; k < 300; ++k) {
    plain.step(0.06);
    careful.step(0.06, true);
  }
  EXPECT_NEAR(plain.ref.rate(), 0.9, 1e-9);    // (0.15 − 0.06) / 0.10
  EXPECT_NEAR(careful.ref.rate(), 0.3, 1e-9);  // (0.075 − 0.06) / (0.075 − 0.025)
}

TEST(PacedReference, DisabledCautionChangesNothing) {
  PacingParams p;
  p.enabled = false;  // the baselines: the prescription whatever the patient does
  Clock r(p);
  for (int k = 0; k < 300; ++k)
    r.step(0.5, true);
  EXPECT_EQ(r.ref.rate(), 1.0);
}

TEST(PacedReference, BadParametersAreNamed) {
  auto message = [](const PacingParams& p) {
    try {
      PacedReference r(p);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  PacingParams p;
  p.wait_full_m = 0.05;
  EXPECT_EQ(message(p), "pacing.wait_full_m must be > wait_start_m (0.05), got 0.05");
  p = {};
  p.wait_start_m = -1.0;
  EXPECT_NE(message(p).find("pacing.wait_start_m must be >= 0"), std::string::npos);
  p = {};
  p.max_rate_change_per_s = 0.0;
  EXPECT_NE(message(p).find("max_rate_change_per_s"), std::string::npos);
  p = {};
  p.caution_pace_scale = 1.5;
  EXPECT_NE(message(p).find("pacing.caution_pace_scale must be in (0, 1]"), std::string::npos);
  p = {};
  p.caution_rate_change_per_s = -1.0;
  EXPECT_NE(message(p).find("pacing.caution_rate_change_per_s must be > 0"), std::string::npos);
  p = {};
  p.caution_lag_scale = 0.0;
  EXPECT_NE(message(p).find("pacing.caution_lag_scale must be in (0, 1]"), std::string::npos);
}

}  // namespace
}  // namespace walker::control
