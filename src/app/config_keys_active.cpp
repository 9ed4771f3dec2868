// The configuration table, part 3: active training, PSR velocity prediction and the fall
// predictor.
#include "config_table_builder.hpp"

namespace walker::app::table {

namespace {

void activeKeys(Builder& b) {
  b.section("active", kRule +
                          "\nActive training (SPEC §7, paper 001): the patient leads, the walker "
                          "decides its velocity by SARSA and tracks it with a time-limited "
                          "iterative learning controller (controller \"ilc\"). "
                          "docs/active_training.md explains every choice below and what was "
                          "measured.");
  auto a = b.keysOf([](auto& c) -> auto& { return c.active; });
  a.key("repetition_s", &ActiveConfig::repetition_s)
      .positive()
      .unit("s")
      .doc("one repetition of the training path = the learning memory's length");
  a.key("settle_s", &ActiveConfig::settle_s)
      .nonNegative()
      .unit("s")
      .doc("error figures start after the approach to the path");
  a.key("decision_settle_s", &ActiveConfig::decision_settle_s)
      .nonNegative()
      .unit("s")
      .doc("the decision's in-step figure starts here");
  a.key("learning_file", &ActiveConfig::learning_file)
      .path()
      .doc("eta and Q saved here after every repetition (\"\" = not saved)");

  using D = control::VelocityDecisionParams;
  b.section("active.decision", {}, "paper 001 §2, eq. 3-6");
  auto d = b.keysOf([](auto& c) -> auto& { return c.active.decision; });
  d.key("learning_rate", &D::learning_rate).leftOpen(0.0, 1.0).doc("alpha");
  d.key("discount", &D::discount).closed(0.0, 1.0).doc("gamma");
  d.key("greedy_probability", &D::greedy_probability)
      .closed(0.0, 1.0)
      .doc("epsilon: probability of the greedy action");
  d.key("step", &D::step).positive().unit("m/s, m/s, rad/s").doc("delta v per cycle");
  d.key("tolerance", &D::tolerance).positive().unit("m/s, m/s, rad/s").doc("tau_v");
  d.key("limit", &D::limit).positive().unit("m/s, m/s, rad/s").doc("|v| never exceeds this");
  d.key("hold_when_matched", &D::hold_when_matched)
      .doc("paper step 4: |v - V| <= tau ends a decision episode");
  d.key("follow_prescription", &D::follow_prescription)
      .doc("v also moves with the prescribed velocity (false = plain eq. 4)");
  // In [active.decision], but a time that activeTrainingParams() turns into samples.
  b.keysOf([](auto& c) -> auto& { return c.active; })
      .key("patient_velocity_window_s", &ActiveConfig::patient_velocity_window_s)
      .closed(0.0, 10.0)
      .unit("s")
      .doc("stride-long mean of the IR speed's departure from the path; 0 = raw");

  using I = control::IlcParams;
  b.section("active.ilc", {}, "paper 001 §3, eq. 7-10");
  auto i = b.keysOf([](auto& c) -> auto& { return c.active.ilc; });
  i.key("omega", &I::omega).nonNegative().unit("m/s^2").doc("(Table 1: 25)");
  i.key("r1", &I::r1).positive().doc("(Table 1: 35, 45, 24)");
  i.key("r2", &I::r2).positive().doc("(Table 1: 3.8, 5, 7)");
  i.key("varpi", &I::varpi)
      .range({0.0, 1.0, false, false})
      .doc("Table 1 (delta = (1 + varpi)/2 = 0.9)");
  i.key("learning_gain", &I::learning_gain).nonNegative().unit("1/s").doc("theta, Table 1");
  i.key("delta_e", &I::delta_e)
      .positive()
      .unit("m")
      .doc("sig(e)^varpi -> e (e^2 + delta_e^2)^((varpi-1)/2)");
  i.key("delta_z", &I::delta_z)
      .positive()
      .unit("m/s")
      .doc("z/|z| -> z/(|z| + delta_z), z/|z|^2 -> z/(|z|^2 + delta_z^2)");
  i.key("sigma_max", &I::sigma_max).nonNegative().doc("sigma = min(e^t, sigma_max)");
  i.key("eta_max", &I::eta_max)
      .positive()
      .unit("m/s^2, m/s^2, rad/s^2")
      .doc("bound of the learned eta");
  i.key("freeze_when_saturated", &I::freeze_when_saturated)
      .doc("no learning where the wheel forces hit their limit");
  i.key("learning_smoothing_s", &I::learning_smoothing_s)
      .nonNegative()
      .unit("s")
      .doc("zero-phase mean over eta between repetitions (robust ILC's Q-filter)");
  i.key("track_decided_velocity", &I::track_decided_velocity)
      .doc("e2 against the decided V (eq. 8); false: against the path's (eq. 9)");
}

void psrKeys(Builder& b) {
  using P = PsrConfig;
  b.section("psr",
            "PSR walking-velocity prediction (SPEC §5, paper 000 §2.2; docs/psr.md). Times in "
            "seconds, turned into samples at the loop rate (or at `walkerctl psr --rate`).");
  auto p = b.keysOf([](auto& c) -> auto& { return c.psr; });
  p.key("history_s", &P::history_s)
      .closed(0.5, 60.0)
      .unit("s")
      .doc("fixed-capacity history per axis");
  p.key("min_history_s", &P::min_history_s)
      .positive()
      .unit("s")
      .doc("persistence until the history holds this much (<= history_s)");
  p.key("neighbours", &P::neighbours)
      .closed(3, predict::kPsrMaxNeighbours)
      .doc("nearest delay vectors per fit (at least k + 2)");
  p.key("ridge", &P::ridge)
      .range({0.0, 1.0, true, false})
      .doc("Tikhonov term of the unit-scaled local least squares");
  p.key("min_rcond", &P::min_rcond)
      .range({0.0, 1.0, false, false})
      .doc("below: the fit is ill-conditioned, persistence is predicted");
  p.key("method", &P::method).oneOf({"direct", "iterated"}).doc("multi-step prediction");
  p.key("blend_alpha", &P::blend_alpha)
      .range({0.0, 1.0, true, false})
      .doc("per-step blend with persistence by tracked error (0: off)");
  p.key("initial_delay_s", &P::initial_delay_s)
      .positive()
      .unit("s")
      .doc("tau until the first estimate");
  p.key("initial_dimension", &P::initial_dimension)
      .closed(1, predict::kPsrMaxDimension)
      .doc("k until the first estimate");
  p.key("max_delay_s", &P::max_delay_s)
      .positive()
      .unit("s")
      .doc("first MI minimum searched up to here")
      .note("Estimation of tau and k (off the real-time path, re-estimation thread).");
  p.key("max_dimension", &P::max_dimension).closed(1, predict::kPsrMaxDimension);
  p.key("mi_bins", &P::mi_bins)
      .closed(0, 1024)
      .doc("0: floor(sqrt(N/5)) clamped to [4, 64]; not 1");
  p.key("minimum_half_window_s", &P::minimum_half_window_s)
      .positive()
      .unit("s")
      .doc("the first minimum must be the smallest within +- this");
  p.key("minimum_drop", &P::minimum_drop)
      .range({0.0, 1.0, true, false})
      .doc("... and reached by falling >= this fraction of the curve's range");
  p.key("entropy_bins", &P::entropy_bins).closed(2, 64).doc("per coordinate, for H(Y | v^(k))");
  p.key("entropy_epsilon", &P::entropy_epsilon)
      .range({0.0, 1.0, false, false})
      .doc("k: smallest with H(Y|v^k) - H(Y|v^(k+1)) < epsilon * H(Y)");
  p.key("estimation_window_s", &P::estimation_window_s)
      .positive()
      .unit("s")
      .doc("newest samples used per estimate");
  p.key("first_estimate_s", &P::first_estimate_s).positive().unit("s");
  p.key("reestimate_period_s", &P::reestimate_period_s).positive().unit("s");
  p.key("baseline_trend_s", &P::baseline_trend_s)
      .positive()
      .unit("s")
      .doc("walkerctl psr: the constant-velocity baseline's line fit");
}

void fallKeys(Builder& b) {
  using F = FallConfig;
  b.section("fall",
            "Fall predictor (SPEC §4; docs/fall_predictor.md). The model file holds the network, "
            "its input normalisation, model rate, alarm threshold and debounce (chosen on "
            "validation data by tools/train_fall.py); a corrupt, truncated or mismatching file "
            "stops the start.");
  auto f = b.keysOf([](auto& c) -> auto& { return c.fall; });
  f.key("enabled", &F::enabled);
  f.key("model_file", &F::model_file).path().nonEmpty();
  f.key("axis_map", &F::axis_map)
      .note(
          "The model consumes body-frame signals: x forward, y left, z up (acc in m/s^2, rate in "
          "rad/s).\naxis_map names, for body x, y and z in turn, the IMU axis (with sign) that "
          "points that way:\n\"x y z\" for an IMU whose axes already are the body frame; a "
          "SisFall belt sensor is \"z -x -y\".\nIt must be a rotation (no mirror). "
          "mount_rpy_rad then rotates by the sensor's residual tilt.");
  f.key("mount_rpy_rad", &F::mount_rpy_rad).unit("rad").doc("roll, pitch, yaw");
  f.key("max_gap_s", &F::max_gap_s)
      .leftOpen(0.0, 10.0)
      .unit("s")
      .doc("an IMU dropout longer than this resets the predictor");
  f.key("guard_threshold", &F::guard_threshold)
      .closed(0.0, 1.0)
      .doc(
          "P(fall) at which FALL_PREDICTED raises FALL_GUARD; 0: the model file's (the largest "
          "mean lead at 99 % activity specificity on validation)");
  f.key("caution_threshold", &F::caution_threshold)
      .closed(0.0, 1.0)
      .doc(
          "P(fall) at which the predictor raises CAUTION, below guard_threshold; 0: the model "
          "file's (the largest mean lead at 95 % specificity)");
}

}  // namespace

void addActiveKeys(Builder& b) {
  activeKeys(b);
  psrKeys(b);
  fallKeys(b);
}

}  // namespace walker::app::table
