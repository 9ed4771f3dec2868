#include "walker/app/active_training.hpp"

#include <spawn.h>
#include <sys/wait.h>

#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <stdexcept>

#include "walker/app/csv_telemetry.hpp"
#include "walker/app/ilc_store.hpp"
#include "walker/app/scenario.hpp"
#include "walker/control/ilc_controller.hpp"
#include "walker/sim/closed_loop.hpp"

extern char** environ;  // NOLINT(readability-redundant-declaration): POSIX, for posix_spawn

namespace walker::app {

namespace {

constexpr const char* kExtraColumns =
    ",walk_vx,walk_vy,walk_vth,est_vx,est_vy,est_vth,decided_vx,decided_vy,decided_vth,"
    "e1_x,e1_y,e1_th,z_x,z_y,z_th,eta_x,eta_y,eta_th,saturated,learned";

void appendNumber(std::string& out, double v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  out += ',';
  out.append(buf, res.ptr);
}

/// Per-cycle figures of one repetition that sim::RunSummary does not keep, and the CSV rows.
class IterationRecorder final : public telemetry::TelemetrySink {
 public:
  IterationRecorder(const sim::SimulatedWalker& walker, const control::IlcController* ilc,
                    const ActiveConfig& cfg, const std::string& csv_path)
      : walker_(walker), ilc_(ilc), cfg_(cfg), csv_path_(csv_path) {
    if (csv_path.empty()) return;
    csv_ = std::fopen(csv_path.c_str(), "w");
    if (csv_ == nullptr) throw std::runtime_error(csv_path + ": cannot create telemetry file");
    const std::string header = telemetryCsvHeader() + kExtraColumns + "\n";
    failed_ = std::fputs(header.c_str(), csv_) < 0;
  }
  ~IterationRecorder() override {
    if (csv_ != nullptr) std::fclose(csv_);
  }
  IterationRecorder(const IterationRecorder&) = delete;
  IterationRecorder& operator=(const IterationRecorder&) = delete;

  void publish(const telemetry::TelemetryRecord& r) override {
    const Vec3 walking = walker_.patient().walkingVelocity();
    const double e = (r.pose.head<2>() - r.ref_pose.head<2>()).norm();
    sum_pos2_all_ += e * e;
    ++n_all_;
    if (r.t_s >= cfg_.settle_s) {
      const double ev = (r.velocity.head<2>() - walking.head<2>()).norm();
      sum_vel2_ += ev * ev;
      ++n_settled_;
      max_displacement_ = std::max(max_displacement_, r.displacement_m);
    }
    control::IlcController::Cycle c;
    if (ilc_ != nullptr) {
      c = ilc_->lastCycle();
      saturated_ += c.saturated ? 1 : 0;
      if (r.t_s >= cfg_.decision_settle_s) {
        const Vec3 tau = cfg_.decision.tolerance;
        const auto in_est =
            ((c.decided_velocity - c.patient_velocity).cwiseAbs().array() <= tau.array());
        const auto in_true =
            ((c.decided_velocity - walking).cwiseAbs().array() <= tau.array()).all();
        for (int i = 0; i < kDof; ++i)
          in_step_axis_[i] += in_est[i] ? 1.0 : 0.0;
        in_step_ += in_est.all() ? 1 : 0;
        in_step_true_ += in_true ? 1 : 0;
        estimate_err2_ += (c.patient_velocity - walking).head<2>().squaredNorm();
        ++n_decision_;
      }
      if (r.t_s >= cfg_.settle_s)
        held2_ += control::heldPositionError(c.velocity_reference - r.ref_velocity, cfg_.ilc)
                      .head<2>()
                      .squaredNorm();
    }
    if (csv_ == nullptr) return;
    std::string row = telemetryCsvRow(r);
    const std::array<const Vec3*, 6> extra = {
        &walking, &c.patient_velocity, &c.decided_velocity, &c.e1, &c.z, &c.eta};
    for (const Vec3* v : extra)
      for (int i = 0; i < kDof; ++i)
        appendNumber(row, (*v)[i]);
    appendNumber(row, c.saturated ? 1.0 : 0.0);
    appendNumber(row, c.learned ? 1.0 : 0.0);
    row += '\n';
    failed_ = failed_ || std::fputs(row.c_str(), csv_) < 0;
  }

  /// Fills the figures of `it` and closes the CSV file (throws if it could not be written).
  void finish(ActiveIteration& it) {
    auto rms = [](double sum, long n) {
      return n > 0 ? std::sqrt(sum / static_cast<double>(n)) : 0.0;
    };
    it.rms_position_error_all_m = rms(sum_pos2_all_, n_all_);
    it.rms_velocity_error_mps = rms(sum_vel2_, n_settled_);
    it.max_displacement_m = max_displacement_;
    if (ilc_ != nullptr && n_decision_ > 0) {
      const auto n = static_cast<double>(n_decision_);
      it.in_step_fraction = static_cast<double>(in_step_) / n;
      it.in_step_axis = in_step_axis_ / n;
      it.in_step_true_fraction = static_cast<double>(in_step_true_) / n;
      it.patient_estimate_rms_mps = std::sqrt(estimate_err2_ / n);
      it.rms_held_position_error_m = rms(held2_, n_settled_);
    }
    if (ilc_ != nullptr && n_all_ > 0)
      it.saturated_fraction = static_cast<double>(saturated_) / static_cast<double>(n_all_);
    if (csv_ != nullptr) {
      const bool ok = std::fclose(csv_) == 0 && !failed_;
      csv_ = nullptr;
      if (!ok) throw std::runtime_error(csv_path_ + ": error writing telemetry file");
    }
  }

 private:
  const sim::SimulatedWalker& walker_;
  const control::IlcController* ilc_;
  const ActiveConfig& cfg_;
  std::string csv_path_;
  std::FILE* csv_ = nullptr;
  bool failed_ = false;
  double sum_pos2_all_ = 0.0;
  double sum_vel2_ = 0.0;
  double estimate_err2_ = 0.0;
  double held2_ = 0.0;
  long n_all_ = 0;
  long n_settled_ = 0;
  long n_decision_ = 0;
  long saturated_ = 0;
  long in_step_ = 0;
  long in_step_true_ = 0;
  Vec3 in_step_axis_ = Vec3::Zero();
  double max_displacement_ = 0.0;
};

std::string csvName(const std::string& dir, const std::string& controller, int k) {
  const std::string number = std::to_string(k);
  return dir + "/" + controller + "_" + (k < 10 ? "0" : "") + number + ".csv";
}

/// Loads the learning file into the controller; returns the notice for the operator.
std::string resume(control::IlcController& ilc, const std::string& file,
                   const LearningIdentity& identity) {
  LoadedLearning loaded = loadLearning(file, identity);
  std::string refusal = loaded.message;
  if (loaded.status == LoadedLearning::Status::kMissing)
    return "learning file " + file + ": none yet, learning starts from zero";
  if (loaded.status == LoadedLearning::Status::kLoaded) {
    refusal = ilc.restore(*loaded.learning);
    if (refusal.empty())
      return "learning file " + file + ": resuming after " +
             std::to_string(loaded.learning->repetitions) + " learned repetitions";
  }
  // Never trusted, never silently overwritten either: kept aside for whoever wants to know.
  const std::string aside = file + ".refused";
  const bool kept = std::rename(file.c_str(), aside.c_str()) == 0;
  return "learning file " + file + " refused: " + refusal + "; " +
         (kept ? "kept as " + aside + ", " : "") + "learning restarts from zero";
}

}  // namespace

ActiveSession runActiveTraining(const WalkerConfig& config, const ActiveOptions& options) {
  if (options.iterations < 1) throw ConfigError("--iterations must be >= 1");
  const model::RobotModel model(config.robot);
  auto controller = makeController(options.controller, model, config);
  auto* ilc = dynamic_cast<control::IlcController*>(controller.get());
  auto path = makePath(config.path);
  const control::ActiveTrainingParams params =
      activeTrainingParams(config.active, config.loop.rate_hz, config.sim.seed);

  const std::string file =
      options.learning_file.empty() ? config.active.learning_file : options.learning_file;
  const LearningIdentity identity = learningIdentity(*path, params.samples, params.period_s);
  if (ilc != nullptr && !file.empty()) {
    const std::string note = resume(*ilc, file, identity);
    if (options.notice) options.notice(note);
  }

  // The same patient and walker in every repetition: the COG offset is drawn once.
  sim::SimParams sim = config.sim;
  {
    const sim::SimulatedWalker probe(config.sim, path.get());
    sim.plant.body.cog_offset_m = probe.plant().params().body.cog_offset_m;
    sim.randomize_cog = false;
  }

  ActiveSession session;
  session.controller = options.controller;
  session.seed = config.sim.seed;
  session.true_cog_offset_m = sim.plant.body.cog_offset_m;
  const int first = ilc != nullptr ? static_cast<int>(ilc->learning().repetitions) + 1 : 1;
  for (int k = first; k < first + options.iterations; ++k) {
    sim::SimParams rep = sim;
    rep.seed = config.sim.seed + static_cast<std::uint64_t>(k);  // fresh noise and gait
    sim::SimulatedWalker walker(rep, path.get());
    sim::ClosedLoop loop(walker, *controller, *path, config.loop.rate_hz, config.active.settle_s);
    IterationRecorder recorder(
        walker, ilc, config.active,
        options.telemetry_dir.empty() ? "" : csvName(options.telemetry_dir, options.controller, k));
    const sim::RunSummary summary = loop.run(config.active.repetition_s, &recorder);

    ActiveIteration it;
    it.k = k;
    it.completed = summary.completed;
    it.error = summary.error;
    it.rms_position_error_m = summary.rms_position_error_m;
    it.max_position_error_m = summary.max_position_error_m;
    it.max_force_n = summary.max_force_n;
    recorder.finish(it);
    if (ilc != nullptr) {
      if (summary.completed) {
        it.learned = ilc->finishRepetition();
      } else {
        ilc->abandonRepetition();
      }
      if (it.learned && !file.empty()) saveLearning(file, ilc->learning(), identity);
    }
    session.iterations.push_back(it);
    if (options.progress) options.progress(it);
  }
  return session;
}

int plotActiveTraining(const std::string& dir) {
  const char* env = std::getenv("WALKER_TOOLS_DIR");
  const std::string script =
      std::string(env != nullptr ? env : WALKER_TOOLS_DIR) + "/plot_active.py";
  const std::string python = "/usr/bin/python3";
  std::string script_arg = script;
  std::string dir_arg = dir;
  std::string python_arg = python;
  char* argv[] = {python_arg.data(), script_arg.data(), dir_arg.data(), nullptr};
  pid_t pid = 0;
  if (posix_spawn(&pid, python.c_str(), nullptr, nullptr, argv, environ) != 0)
    throw std::runtime_error("cannot start " + python + " " + script);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw std::runtime_error("lost the plotting process");
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 1;
}

}  // namespace walker::app
