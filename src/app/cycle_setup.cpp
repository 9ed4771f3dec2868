#include "walker/app/cycle_setup.hpp"

#include <cstdlib>

#include "walker/app/fall_model_file.hpp"

namespace walker::app {

std::vector<std::string> trackControllerNames() {
  return {"mpc", "tracking"};
}

cycle::CycleSetup makeCycleSetup(const WalkerConfig& c, const std::string& config_path,
                                 const CycleOptions& o) {
  cycle::CycleSetup s;
  s.rate_hz = c.loop.rate_hz;
  s.imu_rate_hz = c.hal.imu.rate_hz;
  s.robot = c.robot;
  s.limits = c.limits;
  if (o.track_controller == "mpc") {
    s.track = cycle::TrackControllerKind::kMpc;
  } else if (o.track_controller == "tracking") {
    s.track = cycle::TrackControllerKind::kTracking;
  } else {
    std::string known;
    for (const auto& n : trackControllerNames())
      known += (known.empty() ? "" : ", ") + n;
    throw ConfigError("unknown controller \"" + o.track_controller + "\" (known: " + known + ")");
  }
  s.mpc = c.mpc;
  s.tracking = c.tracking;
  s.active = activeTrainingParams(c.active, c.loop.rate_hz, c.sim.seed);
  s.supervisor.hold_idle = o.hold_idle;
  if (std::getenv("WALKER_NOJOIN")) s.join.enabled = false;  // TEMP
  s.psr = psrOptions(c.psr, c.loop.rate_hz);
  const predict::PsrEmbedding initial = initialEmbedding(c.psr, c.loop.rate_hz);
  for (std::size_t a = 0; a < 3; ++a) {
    s.psr_initial.axes[a] = initial;
    s.psr_initial.valid[a] = true;
  }
  if (c.fall.enabled && o.load_fall_model) s.fall_model = loadFallModel(fallModelPath(c.fall, config_path));
  s.fall = c.fall.predictorConfig();
  s.path = makePath(c.path);
  return s;
}

}  // namespace walker::app
