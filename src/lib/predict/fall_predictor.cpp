#include "walker/predict/fall_predictor.hpp"

#include <cmath>
#include <stdexcept>

#include <Eigen/LU>

namespace walker::predict {

const char* toString(FallStatus s) noexcept {
  switch (s) {
    case FallStatus::kAbsorbed:
      return "absorbed";
    case FallStatus::kStepped:
      return "stepped";
    case FallStatus::kInvalidInput:
      return "invalid input";
    case FallStatus::kGapReset:
      return "gap reset";
  }
  return "?";
}

std::string FallPredictorConfig::validate() const {
  if (!body_from_sensor.allFinite()) return "mounting rotation is not finite";
  if (!(body_from_sensor.transpose() * body_from_sensor).isIdentity(1e-9) ||
      body_from_sensor.determinant() < 0.0)
    return "mounting matrix is not a rotation";
  if (!(max_gap_s > 0.0 && max_gap_s <= 10.0)) return "max_gap_s must be in (0, 10] s";
  return {};
}

namespace {
FallModel checked(const FallModel& model, const FallPredictorConfig& config) {
  if (auto e = model.validate(); !e.empty()) throw std::invalid_argument("fall model: " + e);
  if (auto e = config.validate(); !e.empty()) throw std::invalid_argument("fall: " + e);
  return model;
}
}  // namespace

FallPredictor::FallPredictor(const FallModel& model, const FallPredictorConfig& config)
    : net_(checked(model, config).networkWeights()),
      resampler_(std::llround(1e9 / model.rate_hz),
                 static_cast<int>(std::floor(config.max_gap_s * model.rate_hz))),
      features_(model.rate_hz),
      alarm_(model.guard, model.rate_hz),
      caution_(model.caution, model.rate_hz),
      body_from_sensor_(config.body_from_sensor),
      rate_hz_(model.rate_hz) {
  for (int i = 0; i < kFallInputs; ++i) {
    mean_(i) = model.mean[i];
    std_(i) = model.std[i];
  }
}

void FallPredictor::reset() noexcept {
  resampler_.reset();
  restart();
}

void FallPredictor::restart() noexcept {
  net_.reset();
  features_.reset();
  alarm_.reset();
  caution_.reset();
  tilt_ = std::numeric_limits<double>::quiet_NaN();
}

FallUpdate FallPredictor::push(const msg::ImuSample& sample) noexcept {
  ++counters_.samples;
  FallUpdate u;
  u.t_ns = sample.t_ns;
  const bool finite = sample.accel_mps2.allFinite() && sample.gyro_rps.allFinite();
  if (!finite || sample.accel_mps2.cwiseAbs().maxCoeff() > kMaxAccelMps2 ||
      sample.gyro_rps.cwiseAbs().maxCoeff() > kMaxRateRps) {
    ++counters_.invalid_samples;
    reset();
    u.status = FallStatus::kInvalidInput;
    return u;
  }
  ImuResampler::Sample x;
  x.head<3>() = body_from_sensor_ * sample.accel_mps2;
  x.tail<3>() = body_from_sensor_ * sample.gyro_rps;

  switch (resampler_.push(sample.t_ns, x)) {
    case ImuResampler::Status::kAbsorbed:
      u.probability = net_.probability();
      u.alarm = alarm_.active();
      u.caution = caution_.active();
      return u;
    case ImuResampler::Status::kBackwards:
      ++counters_.invalid_samples;
      reset();
      u.status = FallStatus::kInvalidInput;
      return u;
    case ImuResampler::Status::kGap:
      ++counters_.gap_resets;
      restart();
      u.status = FallStatus::kGapReset;
      return u;
    case ImuResampler::Status::kEmitted:
      break;
  }
  u.status = FallStatus::kStepped;
  u.steps = resampler_.steps();
  for (int i = 0; i < u.steps; ++i) {
    // A held step is a step of its own for the features (no jerk, the tilt average moves on).
    // Normalised as in training (tools/train_fall.py: double arithmetic, then float32).
    const FallFeatures::Channels& f = features_.step(resampler_.average());
    tilt_ = f(FallFeatures::kTiltChannel);
    const ShippedFallNetwork::Input in =
        ((f - mean_).array() / std_.array()).cast<float>().matrix();
    const float p = net_.step(in);
    if (alarm_.update(p).onset) {
      u.onset = true;
      ++counters_.alarms;
    }
    if (caution_.update(p).onset) {
      u.caution_onset = true;
      ++counters_.caution_alarms;
    }
  }
  counters_.steps += static_cast<std::uint64_t>(u.steps);
  counters_.held_steps += static_cast<std::uint64_t>(u.steps - 1);
  u.probability = net_.probability();
  u.alarm = alarm_.active();
  u.caution = caution_.active();
  return u;
}

}  // namespace walker::predict
