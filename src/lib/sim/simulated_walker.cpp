#include "walker/sim/simulated_walker.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace walker::sim {

namespace {
// Independent random streams: a change in how one component draws never shifts another.
enum Stream : std::uint64_t { kParams = 1, kEvent = 2, kImu = 3, kCamera = 4, kIr = 5 };

int divisor(int base, double rate, const char* name) {
  const double ratio = base / rate;
  const long r = std::lround(ratio);
  if (r < 1 || std::abs(ratio - static_cast<double>(r)) > 1e-9) {
    std::ostringstream s;
    s << name << " = " << rate << " Hz must divide the simulator base rate " << base << " Hz";
    throw std::invalid_argument(s.str());
  }
  return static_cast<int>(r);
}

Vec3 gaussian3(util::Rng& rng, double sxy, double sz) noexcept {
  const double x = rng.normal();
  const double y = rng.normal();
  const double z = rng.normal();
  return {sxy * x, sxy * y, sz * z};
}
}  // namespace

std::string SimParams::validate() const {
  std::ostringstream s;
  if (base_rate_hz < 100 || base_rate_hz > 100000 || 1000000000 % base_rate_hz != 0)
    s << "base_rate_hz must be in [100, 100000] and divide 1e9, got " << base_rate_hz;
  else if (auto e = plant.body.validate(); !e.empty())
    s << "plant." << e;
  else if (!(std::isfinite(plant.friction_ns_per_m) && plant.friction_ns_per_m >= 0.0))
    s << "plant.friction_ns_per_m must be a finite number >= 0, got " << plant.friction_ns_per_m;
  else if (!(std::isfinite(plant.force_limit_n) && plant.force_limit_n > 0.0))
    s << "plant.force_limit_n must be a finite number > 0, got " << plant.force_limit_n;
  else if (!(std::isfinite(plant.force_rate_limit_nps) && plant.force_rate_limit_nps > 0.0))
    s << "plant.force_rate_limit_nps must be a finite number > 0, got "
      << plant.force_rate_limit_nps;
  else if (randomize_cog && !(cog_offset_min_m >= 0.0 && cog_offset_min_m <= cog_offset_max_m &&
                              cog_offset_max_m < plant.body.wheel_distance_m))
    s << "cog_offset_min_m/cog_offset_max_m must satisfy 0 <= min <= max < wheel distance";
  else if (!initial.pose.allFinite() || !initial.velocity.allFinite())
    s << "initial pose and velocity must be finite";
  else if (auto p = patient.validate(); !p.empty())
    s << "patient." << p;
  else if (auto i = incoordination.validate(); !i.empty())
    s << "incoordination." << i;
  else if (auto n = sensors.validate(); !n.empty())
    s << "sensors." << n;
  else if (auto v = event_override ? event_override->validate() : std::string(); !v.empty())
    s << "event_override." << v;
  else if (recorded_imu && recorded_imu->rateHz() != sensors.imu.rate_hz)
    s << "recorded_imu: the track is read at " << recorded_imu->rateHz()
      << " Hz, sensors.imu.rate_hz is " << sensors.imu.rate_hz;
  return s.str();
}

SimParams SimulatedWalker::resolve(const SimParams& in, util::Rng& rng) {
  if (auto e = in.validate(); !e.empty()) throw std::invalid_argument("sim." + e);
  SimParams p = in;
  util::Rng draws = rng.fork(kParams);
  const double cog = draws.uniform(in.cog_offset_min_m, in.cog_offset_max_m);
  const double cadence = draws.uniform(1.8, 2.0);
  if (in.randomize_cog) p.plant.body.cog_offset_m = cog;
  if (in.randomize_cadence) p.patient.gait.step_frequency_hz = cadence;
  // Drawn after the others, so that the draws above stay what they were for every seed.
  const double patient_mass = draws.uniform(45.0, 90.0);
  const double noise = std::exp(draws.uniform(std::log(0.5), std::log(2.0)));
  const double friction = draws.uniform(1.0, 4.0);
  if (in.randomize_patient) {
    p.plant.body.patient_mass_kg = patient_mass;
    p.plant.friction_ns_per_m = friction;
    SensorParams& n = p.sensors;
    for (double* v :
         {&n.imu.accel_density_mps2, &n.imu.gyro_density_rps, &n.imu.accel_bias_sigma_mps2,
          &n.imu.gyro_bias_sigma_rps, &n.imu.angle_noise_rad, &n.camera_position_noise_m,
          &n.camera_heading_noise_rad, &n.camera_velocity_noise_mps, &n.camera_rate_noise_rps,
          &n.ir_speed_noise_mps, &n.ir_rate_noise_rps})
      *v *= noise;
  }
  return p;
}

SimulatedWalker::SimulatedWalker(const SimParams& params, const path::Path* patient_path)
    : rng_(params.seed),
      params_(resolve(params, rng_)),
      plant_(params_.plant, params_.initial),
      patient_(
          params_.patient,
          [&] {
            util::Rng r = rng_.fork(kEvent);
            const IncoordinationEvent drawn = IncoordinationEvent::draw(params_.incoordination, r);
            return params_.event_override ? *params_.event_override : drawn;
          }(),
          params_.initial.pose, params_.initial.velocity, patient_path),
      imu_(params_.sensors.imu, rng_.fork(kImu)),
      camera_rng_(rng_.fork(kCamera)),
      ir_rng_(rng_.fork(kIr)),
      tick_ns_(1000000000LL / params_.base_rate_hz),
      imu_every_(divisor(params_.base_rate_hz, params_.sensors.imu.rate_hz, "sensors.imu.rate_hz")),
      camera_every_(
          divisor(params_.base_rate_hz, params_.sensors.camera_rate_hz, "sensors.camera_rate_hz")),
      ir_every_(divisor(params_.base_rate_hz, params_.sensors.ir_rate_hz, "sensors.ir_rate_hz")) {
  sampleSensors();
}

bool SimulatedWalker::advanceTo(std::int64_t t_ns) noexcept {
  if (!error_.empty()) return false;
  const double dt = static_cast<double>(tick_ns_) * 1e-9;
  while (nowNs() < t_ns) {
    if (!command_.allFinite()) {
      error_ = "wheel command is not finite at t = " + std::to_string(nowS()) + " s";
      return false;
    }
    if (!plant_.step(command_, dt)) {
      error_ = "plant state became non-finite at t = " + std::to_string(nowS()) + " s";
      return false;
    }
    ++tick_;
    const PlantState& x = plant_.state();
    patient_.step(nowS(), dt, x.pose, x.velocity);
    const PatientState& ps = patient_.state();
    if (!ps.trunk_position.allFinite() || !ps.trunk_acceleration.allFinite() ||
        !ps.trunk_rate_body.allFinite()) {
      error_ = "patient state became non-finite at t = " + std::to_string(nowS()) + " s";
      return false;
    }
    sampleSensors();
  }
  return true;
}

void SimulatedWalker::sampleSensors() noexcept {
  const SensorParams& sp = params_.sensors;
  if (tick_ % imu_every_ == 0) {
    if (const RecordedImuTrack* track = params_.recorded_imu.get()) {
      // The k-th IMU tick plays the track's k-th sample: exact, whatever the clock's rounding.
      msg::ImuSample m = track->sample(tick_ / imu_every_);
      m.t_ns = nowNs();
      imu_queue_.push(m);
    } else {
      imu_queue_.push(imu_.sample(nowNs(), patient_.state()));
    }
  }
  if (tick_ % camera_every_ == 0) {
    const PlantState& x = plant_.state();
    pose_.t_ns = nowNs();
    pose_.pose =
        x.pose + gaussian3(camera_rng_, sp.camera_position_noise_m, sp.camera_heading_noise_rad);
    pose_.velocity =
        x.velocity + gaussian3(camera_rng_, sp.camera_velocity_noise_mps, sp.camera_rate_noise_rps);
    pose_fresh_ = true;
  }
  if (tick_ % ir_every_ == 0) {
    speed_.t_ns = nowNs();
    speed_.velocity = patient_.measuredVelocity() +
                      gaussian3(ir_rng_, sp.ir_speed_noise_mps, sp.ir_rate_noise_rps);
    speed_fresh_ = true;
  }
}

bool SimulatedWalker::takePose(msg::RobotPoseSample& out) noexcept {
  if (!pose_fresh_) return false;
  out = pose_;
  pose_fresh_ = false;
  return true;
}

bool SimulatedWalker::takePatientSpeed(msg::PatientSpeedSample& out) noexcept {
  if (!speed_fresh_) return false;
  out = speed_;
  speed_fresh_ = false;
  return true;
}

}  // namespace walker::sim
