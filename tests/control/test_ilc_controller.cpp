// The active-training controller (paper 001 eq. 7–10): learning over repetitions, the
// regularised singular terms, faults, limits, memory and the real-time path.
#include "walker/control/ilc_controller.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <stdexcept>

#include "alloc_counter.hpp"
#include "walker/path/training_path.hpp"
#include "walker/sim/plant.hpp"
#include "walker/util/rng.hpp"

namespace walker::control {
namespace {

constexpr double kT = 0.01;
const path::TrainingPath kPath(Vec2(2.0, 2.0), Vec2(1.0, 1.0), 0.5, std::numbers::pi / 4);
const model::RobotModel kModel{model::RobotParams{}};

ActiveTrainingParams params(double seconds = 10.0) {
  ActiveTrainingParams p;
  p.period_s = kT;
  p.samples = static_cast<std::size_t>(std::llround(seconds / kT));
  return p;
}

ControllerInput onPath(double t) {
  ControllerInput in;
  in.t_s = t;
  in.dt_s = kT;
  in.desired = kPath.at(t);
  in.pose = in.desired.pose;
  in.velocity = in.desired.velocity;
  in.patient_velocity = in.desired.velocity;
  return in;
}

/// One repetition of the training path on the plant alone (no sensor noise, an ideal patient
/// who walks the prescription): the walker and patient are heavier and the wheels rub harder
/// than the controller's model knows — a disturbance that is the same in every repetition.
double repetition(IlcController& ctrl, double seconds) {
  sim::PlantParams pp;
  pp.body.robot_mass_kg *= 1.3;
  pp.body.patient_mass_kg *= 1.3;
  pp.friction_ns_per_m = 15.0;
  sim::Plant plant(pp, {kPath.at(0).pose, Vec3::Zero(), Vec4::Zero()});
  ctrl.reset(Vec4::Zero());
  double sum = 0.0;
  const int n = static_cast<int>(std::lround(seconds / kT));
  for (int i = 0; i < n; ++i) {
    ControllerInput in = onPath(i * kT);
    in.pose = plant.state().pose;
    in.velocity = plant.state().velocity;
    sum += (in.pose - in.desired.pose).head<2>().squaredNorm();
    const ControllerOutput out = ctrl.update(in);
    EXPECT_EQ(out.status, ControlStatus::kOk);
    for (int s = 0; s < 20; ++s)
      plant.step(out.force_n, kT / 20);
  }
  EXPECT_TRUE(ctrl.finishRepetition());
  return std::sqrt(sum / n);
}

TEST(IlcController, LearnsARepeatableDisturbanceOverRepetitions) {
  auto ctrl = std::make_unique<IlcController>(kModel, params(), ForceLimits{});
  std::vector<double> rms;
  for (int k = 0; k < 6; ++k)
    rms.push_back(repetition(*ctrl, 10.0));
  RecordProperty("rms_by_repetition_m", ::testing::PrintToString(rms));
  EXPECT_GT(rms[0], 0.005);         // the feedback alone leaves the disturbance's error …
  EXPECT_LT(rms[4], 0.1 * rms[0]);  // … which learning removes (eq. 10, ϑ z_k)
  for (std::size_t k = 1; k < rms.size(); ++k)
    EXPECT_LE(rms[k], rms[k - 1] * 1.0001) << k;
  EXPECT_EQ(ctrl->learning().repetitions, 6u);
}

TEST(IlcController, WithoutLearningTheErrorStays) {
  ActiveTrainingParams p = params();
  p.ilc.learning_gain = 0.0;
  auto ctrl = std::make_unique<IlcController>(kModel, p, ForceLimits{});
  const double first = repetition(*ctrl, 10.0);
  double last = first;
  for (int k = 0; k < 4; ++k)
    last = repetition(*ctrl, 10.0);
  EXPECT_NEAR(last, first, 1e-9);  // nothing learned: every repetition is the same
}

TEST(IlcController, ZeroZAndZeroStartErrorDivideByNothing) {
  ActiveTrainingParams p = params();
  p.ilc.sigma_max = 1e9;  // the σ e₁(0)ᵀe₁(0) z/‖z‖² term switched on
  auto ctrl = std::make_unique<IlcController>(kModel, p, ForceLimits{});
  ctrl->reset(Vec4::Zero());
  // On the path at rest with a patient at rest: e₁ = 0, e₁(0) = 0, V = 0, so z = 0 exactly —
  // where z/‖z‖, z/‖z‖², |e₁|^{ϖ−1} of the printed eq. 10 are 0/0 or 1/0.
  ControllerInput in = onPath(0.0);
  const ControllerOutput out = ctrl->update(in);
  EXPECT_EQ(out.status, ControlStatus::kOk);
  EXPECT_TRUE(out.force_n.allFinite());
  EXPECT_EQ(ctrl->lastCycle().z, Vec3::Zero());
  EXPECT_TRUE(ctrl->lastCycle().eta.allFinite());
}

TEST(IlcController, SingularTermsStayBoundedAsZVanishes) {
  // z → 0 from a start error e₁(0) ≠ 0: the regularised z/(‖z‖² + δ_z²) peaks at ‖z‖ = δ_z and
  // vanishes with z, never above σ e₁(0)ᵀe₁(0) / (2 δ_z).
  ActiveTrainingParams p = params();
  p.ilc.sigma_max = 1.0;
  p.ilc.learning_gain = 0.0;
  ForceLimits wide;
  wide.max_force_n = 1e12;
  wide.max_rate_nps = 1e15;
  auto ctrl = std::make_unique<IlcController>(kModel, p, wide);
  for (double scale : {1.0, 1e-3, 1e-9, 1e-200, 0.0}) {
    ctrl->reset(Vec4::Zero());
    ControllerInput in = onPath(0.0);
    in.pose.x() += 1.0;  // e₁(0) = (1, 0, 0)
    ctrl->update(in);
    // next cycle: on the path again, moving exactly as φ(0) = 0 and V demand → z = scale·(1,0,0)
    ControllerInput next = onPath(0.0);
    next.t_s = kT;
    next.velocity = ctrl->lastCycle().decided_velocity + Vec3(scale, 0.0, 0.0);
    const ControllerOutput out = ctrl->update(next);
    EXPECT_TRUE(out.force_n.allFinite()) << scale;
    EXPECT_LT(out.force_n.cwiseAbs().maxCoeff(), 1e4) << scale;
  }
}

TEST(IlcController, SmoothSigIsFiniteAtZeroAndMatchesSigFarFromIt) {
  EXPECT_EQ(smoothSig(0.0, 0.8, 0.05), 0.0);
  EXPECT_TRUE(std::isfinite(smoothSigSlope(0.0, 0.8, 0.05)));
  EXPECT_NEAR(smoothSigSlope(0.0, 0.8, 0.05), std::pow(0.05, -0.2), 1e-12);
  EXPECT_NEAR(smoothSig(-3.0, 0.8, 1e-4), -std::pow(3.0, 0.8), 1e-8);
  const double h = 1e-7;
  for (double e : {-1.0, -0.03, 0.0, 0.01, 0.5})
    EXPECT_NEAR((smoothSig(e + h, 0.8, 0.05) - smoothSig(e - h, 0.8, 0.05)) / (2 * h),
                smoothSigSlope(e, 0.8, 0.05), 1e-6)
        << e;
}

TEST(IlcController, SmoothSigInverseUndoesSmoothSig) {
  for (double delta : {1e-4, 0.05, 0.5})
    for (double e : {0.0, 1e-9, 1e-4, 3e-3, 0.05, 0.7, 2.2, 40.0}) {
      for (double sign : {1.0, -1.0}) {
        const double y = smoothSig(sign * e, 0.8, delta);
        EXPECT_NEAR(smoothSigInverse(y, 0.8, delta), sign * e, 1e-12 * std::max(1.0, e))
            << e << " " << delta;
      }
    }
  EXPECT_TRUE(std::isnan(smoothSigInverse(std::nan(""), 0.8, 0.05)));
}

TEST(IlcController, HeldPositionErrorIsWhereZeroZBalancesTheDeparture) {
  // eq. 8–9 with z = 0 and ė₁ = 0: φ(e₁) + (V − ẋ_d) = 0. A reference 1 cm/s faster than the
  // path holds the walker ahead of x_d (e₁ > 0), by more for a weaker R₁.
  IlcParams p;
  const Vec3 departure(0.01, -0.01, 0.0);
  const Vec3 e = heldPositionError(departure, p);
  for (int i = 0; i < kDof; ++i)
    EXPECT_NEAR(-p.r1[i] * smoothSig(e[i], p.varpi, p.delta_e) + departure[i], 0.0, 1e-15);
  EXPECT_GT(e.x(), 0.0);
  EXPECT_LT(e.y(), 0.0);
  EXPECT_EQ(e.z(), 0.0);
  p.r1 = Vec3(0.5, 0.5, 0.5);
  EXPECT_GT(heldPositionError(departure, p).x(), e.x());
}

TEST(IlcController, ThePrescribedVelocityReferenceIgnoresTheDecision) {
  // track_decided_velocity = false: e₂ = ẋ − ẋ_d (eq. 9 as printed) whatever V the decision
  // takes; the default takes e₂ = ẋ − V (eq. 8).
  for (bool decided : {true, false}) {
    ActiveTrainingParams p = params();
    p.ilc.track_decided_velocity = decided;
    IlcController ctrl(kModel, p, ForceLimits{});
    ctrl.reset(Vec4::Zero());
    ControllerInput in = onPath(6.0);
    in.velocity = in.desired.velocity;  // on the path, at its velocity: e₁ = 0, φ = 0
    in.patient_velocity = in.desired.velocity + Vec3(0.3, 0.3, 0.0);  // far faster than that
    ctrl.update(in);
    const auto& c = ctrl.lastCycle();
    const Vec3 reference = decided ? c.decided_velocity : in.desired.velocity;
    EXPECT_LT((c.z - (in.velocity - reference)).norm(), 1e-12) << decided;
    EXPECT_EQ(c.velocity_reference, reference);
    EXPECT_GT((c.decided_velocity - in.desired.velocity).norm(), 0.0);  // the decision moved V
  }
}

TEST(IlcController, NonFiniteMeasurementFaultsRampsToZeroForceAndLatches) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int field = 0; field < 6; ++field) {
    auto ctrl = std::make_unique<IlcController>(kModel, params(), ForceLimits{});
    ctrl->reset(Vec4::Constant(45.0));  // the wheels were pushing hard
    ControllerInput in = onPath(0.0);
    switch (field) {
      case 0:
        in.pose.x() = nan;
        break;
      case 1:
        in.velocity.z() = INFINITY;
        break;
      case 2:
        in.patient_velocity.y() = nan;
        break;
      case 3:
        in.desired.pose.z() = nan;
        break;
      case 4:
        in.desired.acceleration.x() = -INFINITY;
        break;
      default:
        in.t_s = nan;
        break;
    }
    ControllerOutput out = ctrl->update(in);
    EXPECT_EQ(out.status, ControlStatus::kInvalidInput) << field;
    EXPECT_TRUE(out.force_n.allFinite()) << field;
    // ramps at the rate limit (6 N per 10 ms), reaches zero, and stays there even when the
    // inputs are finite again: latched until reset()
    for (int i = 0; i < 10; ++i)
      out = ctrl->update(onPath(kT * (i + 1)));
    EXPECT_EQ(out.force_n, Vec4::Zero()) << field;
    EXPECT_EQ(out.status, ControlStatus::kInvalidInput) << field;
    EXPECT_FALSE(ctrl->finishRepetition()) << field;  // a faulted repetition is not learned
    EXPECT_EQ(ctrl->learning().repetitions, 0u);
    for (std::size_t i = 0; i < ctrl->learning().samples; ++i)
      ASSERT_EQ(ctrl->learning().eta[i], Vec3::Zero());
    ctrl->reset(Vec4::Zero());
    EXPECT_EQ(ctrl->update(onPath(0.0)).status, ControlStatus::kOk) << field;
  }
}

TEST(IlcController, ForcesNeverLeaveTheWheelLimits) {
  ActiveTrainingParams p = params();
  p.ilc.omega = 25.0;  // Table 1's gains: the most the law can ask for
  p.ilc.r1 = Vec3(35, 45, 24);
  p.ilc.r2 = Vec3(3.8, 5, 7);
  p.ilc.sigma_max = 1e9;
  auto ctrl = std::make_unique<IlcController>(kModel, p, ForceLimits{});
  util::Rng rng(9);
  Vec4 last = Vec4::Zero();
  ctrl->reset(last);
  for (int i = 0; i < 5000; ++i) {
    ControllerInput in = onPath(kT * (i % 1000));
    in.pose += Vec3(rng.normal(0, 3), rng.normal(0, 3), rng.normal(0, 2));
    in.velocity += Vec3(rng.normal(0, 2), rng.normal(0, 2), rng.normal(0, 2));
    in.patient_velocity += Vec3(rng.normal(0, 1), rng.normal(0, 1), rng.normal(0, 1));
    const ControllerOutput out = ctrl->update(in);
    ASSERT_LE(out.force_n.cwiseAbs().maxCoeff(), 60.0) << i;
    ASSERT_LE((out.force_n - last).cwiseAbs().maxCoeff(), 600.0 * kT + 1e-9) << i;
    last = out.force_n;
  }
}

TEST(IlcController, SaturationScalesAllWheelsAlike) {
  // A large translation error asks for far more than 60 N: the command is the desired one
  // scaled down, so the direction of the commanded acceleration B u is kept.
  ActiveTrainingParams p = params();
  p.ilc.learning_gain = 0.0;
  ForceLimits fast;
  fast.max_rate_nps = 1e9;
  auto ctrl = std::make_unique<IlcController>(kModel, p, fast);
  ForceLimits wide = fast;
  wide.max_force_n = 1e9;
  auto unlimited = std::make_unique<IlcController>(kModel, p, wide);
  ControllerInput in = onPath(0.0);
  in.pose.head<2>() += Vec2(5.0, -3.0);
  ctrl->reset(Vec4::Zero());
  unlimited->reset(Vec4::Zero());
  const Vec4 limited = ctrl->update(in).force_n;
  const Vec4 desired = unlimited->update(in).force_n;
  ASSERT_GT(desired.cwiseAbs().maxCoeff(), 60.0);
  EXPECT_NEAR(limited.cwiseAbs().maxCoeff(), 60.0, 1e-9);
  EXPECT_NEAR(limited.normalized().dot(desired.normalized()), 1.0, 1e-12);
  EXPECT_TRUE(ctrl->lastCycle().saturated);
  EXPECT_FALSE(ctrl->lastCycle().learned);  // anti-windup: nothing learned at this sample
}

TEST(IlcController, LearningStaysWithinItsBound) {
  ActiveTrainingParams p = params(2.0);
  p.ilc.eta_max = Vec3(0.3, 0.2, 0.1);
  p.ilc.freeze_when_saturated = false;
  auto ctrl = std::make_unique<IlcController>(kModel, p, ForceLimits{});
  for (int k = 0; k < 5; ++k) {
    ctrl->reset(Vec4::Zero());
    for (int i = 0; i < 200; ++i) {
      ControllerInput in = onPath(i * kT);
      in.velocity += Vec3(0.5, -0.5, 0.5);  // a persistent error: η̂ integrates it
      ctrl->update(in);
    }
    ASSERT_TRUE(ctrl->finishRepetition());
  }
  for (std::size_t i = 0; i < 200; ++i) {
    const Vec3 eta = ctrl->learning().eta[i];
    ASSERT_LE(std::abs(eta.x()), 0.3 + 1e-12);
    ASSERT_LE(std::abs(eta.y()), 0.2 + 1e-12);
    ASSERT_LE(std::abs(eta.z()), 0.1 + 1e-12);
  }
  EXPECT_NEAR(std::abs(ctrl->learning().eta[100].x()), 0.3, 1e-9);  // it did reach the bound
}

TEST(IlcController, RefusesARepetitionLongerThanItsMemory) {
  ActiveTrainingParams p = params();
  p.samples = kIlcMaxSamples + 1;
  try {
    IlcController c(kModel, p, ForceLimits{});
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("active.repetition_s"), std::string::npos) << e.what();
  }
}

TEST(IlcController, RestoreRefusesAnotherLengthAndBadValues) {
  auto ctrl = std::make_unique<IlcController>(kModel, params(), ForceLimits{});
  auto other = std::make_unique<ActiveLearning>();
  other->samples = 500;
  EXPECT_NE(ctrl->restore(*other).find("500 samples"), std::string::npos);
  other->samples = ctrl->learning().samples;
  other->eta[10].y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(ctrl->restore(*other).find("sample 10"), std::string::npos);
  other->eta[10].y() = 5.0;  // beyond eta_max
  EXPECT_NE(ctrl->restore(*other).find("sample 10"), std::string::npos);
  other->eta[10].y() = 0.5;
  other->repetitions = 3;
  EXPECT_EQ(ctrl->restore(*other), "");
  EXPECT_EQ(ctrl->learning().repetitions, 3u);
  EXPECT_EQ(ctrl->learning().eta[10].y(), 0.5);
}

TEST(IlcController, ResetKeepsWhatWasLearned) {
  auto ctrl = std::make_unique<IlcController>(kModel, params(), ForceLimits{});
  repetition(*ctrl, 10.0);
  const Vec3 learned = ctrl->learning().eta[500];
  EXPECT_GT(learned.norm(), 0.0);
  ctrl->reset(Vec4::Zero());
  EXPECT_EQ(ctrl->learning().eta[500], learned);
  ctrl->forget();
  EXPECT_EQ(ctrl->learning().eta[500], Vec3::Zero());
  EXPECT_EQ(ctrl->learning().repetitions, 0u);
}

TEST(IlcController, UpdateAllocatesNothing) {
  auto ctrl = std::make_unique<IlcController>(kModel, params(), ForceLimits{});
  ctrl->reset(Vec4::Zero());
  walker::test::AllocationCounter count;
  for (int i = 0; i < 1000; ++i) {
    ControllerInput in = onPath(i * kT);
    in.pose.x() += 0.01 * std::sin(0.1 * i);
    ctrl->update(in);
  }
  ctrl->finishRepetition();
  ctrl->reset(Vec4::Zero());
  EXPECT_EQ(count.count(), 0u);
}

TEST(IlcParams, InvalidValuesAreNamed) {
  IlcParams p;
  p.varpi = 1.0;
  EXPECT_NE(p.validate().find("varpi"), std::string::npos);
  p = {};
  p.delta_z = 0.0;  // would bring the 1/‖z‖ singularity back
  EXPECT_NE(p.validate().find("delta_z"), std::string::npos);
  p = {};
  p.delta_e = -1.0;
  EXPECT_NE(p.validate().find("delta_e"), std::string::npos);
  p = {};
  p.r1.x() = 0.0;
  EXPECT_NE(p.validate().find("r1"), std::string::npos);
  p = {};
  p.learning_gain = -6.0;  // the sign printed in the paper: positive feedback over repetitions
  EXPECT_NE(p.validate().find("learning_gain"), std::string::npos);
}

}  // namespace
}  // namespace walker::control
