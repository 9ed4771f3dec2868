#include "walker/app/active_training.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "walker/app/csv_record.hpp"
#include "walker/app/csv_telemetry.hpp"
#include "walker/app/ilc_store.hpp"
#include "walker/app/scenario.hpp"
#include "walker/app/sim_session.hpp"
#include "walker/app/tool_runner.hpp"
#include "walker/control/ilc_controller.hpp"

namespace walker::app {

namespace {

constexpr const char* kExtraColumns =
    ",est_vx,est_vy,est_vth,decided_vx,decided_vy,decided_vth,"
    "e1_x,e1_y,e1_th,z_x,z_y,z_th,eta_x,eta_y,eta_th,saturated,learned";

void appendNumber(std::string& out, double v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  out += ',';
  out.append(buf, res.ptr);
}

/// Per-cycle figures of one repetition, from the daemon's record and the simulator's truth, and
/// the CSV rows (telemetry, truth, the ILC's own columns). Times count from the entry into the
/// repetition's mode (ACTIVE, or TRACK for a compared controller); errors are against the
/// prescription at that time, as paper 001 measures e₁ = x − x_d.
class IterationRecorder {
 public:
  IterationRecorder(const path::Path& path, control::Mode mode, const control::IlcController* ilc,
                    const ActiveConfig& cfg, const std::string& csv_path)
      : path_(path), mode_(mode), ilc_(ilc), cfg_(cfg), csv_path_(csv_path) {
    if (csv_path.empty()) return;
    csv_ = std::fopen(csv_path.c_str(), "w");
    if (csv_ == nullptr) throw std::runtime_error(csv_path + ": cannot create telemetry file");
    std::string header = telemetryCsvHeader() + "," + csvHeader<sim::TruthRecord>().substr(4);
    header += std::string(kExtraColumns) + "\n";
    failed_ = std::fputs(header.c_str(), csv_) < 0;
  }
  ~IterationRecorder() {
    if (csv_ != nullptr) std::fclose(csv_);
  }
  IterationRecorder(const IterationRecorder&) = delete;
  IterationRecorder& operator=(const IterationRecorder&) = delete;

  void observe(const cycle::CycleOutput& out, const sim::TruthRecord& truth) {
    const telemetry::TelemetryRecord& r = out.record;
    if (r.mode != static_cast<std::uint8_t>(mode_)) {
      if (entered_at_ >= 0.0) done_ = true;  // the repetition is over (the end brakes)
      return;
    }
    if (done_) return;
    if (entered_at_ < 0.0) entered_at_ = r.t_s;
    const double t = r.t_s - entered_at_;
    const path::PathSample d = path_.at(t);
    const Vec3& walking = truth.walking_velocity;
    const double e = (truth.pose.head<2>() - d.pose.head<2>()).norm();
    sum_pos2_all_ += e * e;
    ++n_all_;
    max_force_ = std::max(max_force_, r.force_command.cwiseAbs().maxCoeff());
    if (t >= cfg_.settle_s) {
      sum_pos2_ += e * e;
      max_pos_ = std::max(max_pos_, e);
      const double ev = (truth.velocity.head<2>() - walking.head<2>()).norm();
      sum_vel2_ += ev * ev;
      ++n_settled_;
      max_displacement_ = std::max(max_displacement_, truth.displacement_m);
    }
    control::IlcController::Cycle c;
    if (ilc_ != nullptr) {
      c = ilc_->lastCycle();
      saturated_ += c.saturated ? 1 : 0;
      if (t >= cfg_.decision_settle_s) {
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
      if (t >= cfg_.settle_s)
        held2_ += control::heldPositionError(c.velocity_reference - c.path_velocity, cfg_.ilc)
                      .head<2>()
                      .squaredNorm();
    }
    if (csv_ == nullptr) return;
    std::string row = telemetryCsvRow(r) + "," + csvRow(truth).substr(csvRow(truth).find(',') + 1);
    const std::array<const Vec3*, 5> extra = {&c.patient_velocity, &c.decided_velocity, &c.e1, &c.z,
                                              &c.eta};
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
    it.rms_position_error_m = rms(sum_pos2_, n_settled_);
    it.max_position_error_m = max_pos_;
    it.max_force_n = max_force_;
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

  long cycles() const noexcept { return n_all_; }

 private:
  const path::Path& path_;
  control::Mode mode_;
  const control::IlcController* ilc_;
  const ActiveConfig& cfg_;
  std::string csv_path_;
  std::FILE* csv_ = nullptr;
  bool failed_ = false;
  double entered_at_ = -1.0;
  bool done_ = false;
  double sum_pos2_ = 0.0;
  double sum_pos2_all_ = 0.0;
  double sum_vel2_ = 0.0;
  double estimate_err2_ = 0.0;
  double held2_ = 0.0;
  double max_pos_ = 0.0;
  double max_force_ = 0.0;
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

/// Loads the learning file into `learning`; returns the notice for the operator. A file that
/// a controller of these parameters refuses is kept aside, never trusted.
std::string resume(control::ActiveLearning& learning, const control::ActiveTrainingParams& params,
                   const std::string& file, const LearningIdentity& identity) {
  LoadedLearning loaded = loadLearning(file, identity);
  std::string refusal = loaded.message;
  if (loaded.status == LoadedLearning::Status::kMissing)
    return "learning file " + file + ": none yet, learning starts from zero";
  if (loaded.status == LoadedLearning::Status::kLoaded) {
    const model::RobotModel probe_model{model::RobotParams{}};
    control::IlcController probe(probe_model, params, control::ForceLimits{});
    refusal = probe.restore(*loaded.learning);
    if (refusal.empty()) {
      learning = *loaded.learning;
      return "learning file " + file + ": resuming after " +
             std::to_string(loaded.learning->repetitions) + " learned repetitions";
    }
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
  SimSessionOptions so = sessionOptionsFor(options.controller);
  const bool ilc = options.controller == "ilc";
  const control::ActiveTrainingParams params =
      activeTrainingParams(config.active, config.loop.rate_hz, config.sim.seed);
  auto path = makePath(config.path);
  const std::string file =
      options.learning_file.empty() ? config.active.learning_file : options.learning_file;
  const LearningIdentity identity = learningIdentity(*path, params.samples, params.period_s);

  // What is learned lives in the ILC of the session that learned it; it is carried into the
  // next repetition's session (and through the learning file across restarts).
  auto learning = std::make_unique<control::ActiveLearning>();
  learning->samples = params.samples;
  if (ilc && !file.empty()) {
    const std::string note = resume(*learning, params, file, identity);
    if (options.notice) options.notice(note);
  }

  // The same patient and walker in every repetition: the COG offset is drawn once.
  WalkerConfig base = config;
  {
    const sim::SimulatedWalker probe(config.sim, path.get());
    base.sim.plant.body.cog_offset_m = probe.plant().params().body.cog_offset_m;
    base.sim.randomize_cog = false;
  }

  ActiveSession session;
  session.controller = options.controller;
  session.seed = config.sim.seed;
  session.true_cog_offset_m = base.sim.plant.body.cog_offset_m;
  const int first = ilc ? static_cast<int>(learning->repetitions) + 1 : 1;
  const double repetition_s = static_cast<double>(params.samples) * params.period_s;
  for (int k = first; k < first + options.iterations; ++k) {
    WalkerConfig rep = base;
    rep.sim.seed = config.sim.seed + static_cast<std::uint64_t>(k);  // fresh noise and gait
    rep.active.learning_file.clear();
    SimSessionOptions o = so;
    std::unique_ptr<IterationRecorder> recorder;
    SimSession run(rep, options.config_path, o);
    recorder = std::make_unique<IterationRecorder>(
        run.cycle().prescription(), o.start, ilc ? &run.cycle().ilc() : nullptr, config.active,
        options.telemetry_dir.empty() ? "" : csvName(options.telemetry_dir, options.controller, k));
    if (ilc && learning->repetitions > 0) {
      const std::string refusal = run.cycle().ilc().restore(*learning);
      if (!refusal.empty())
        throw std::runtime_error("learning could not be carried on: " + refusal);
    }
    IterationRecorder* rec = recorder.get();
    run.setCycleObserver([rec](const cycle::CycleOutput& out, const sim::TruthRecord& truth) {
      rec->observe(out, truth);
    });
    // The repetition's mode, then its end: ACTIVE stops by itself; TRACK is stopped.
    bool entered = false;
    const auto limit = std::lround((repetition_s + 5.0) / params.period_s);
    for (long c = 0; c < limit; ++c) {
      const cycle::CycleOutput& out = run.output();
      const bool in_mode = out.decision.mode == o.start;
      entered = entered || in_mode;
      const bool stop = !ilc && in_mode && rec->cycles() >= static_cast<long>(params.samples);
      if ((entered && !in_mode && c > 0) ||
          !run.step(stop ? control::OperatorCommand::kStop : control::OperatorCommand::kNone))
        break;
    }
    run.finish();
    const sim::RunSummary summary = run.summary();
    ActiveIteration it;
    it.k = k;
    it.completed = summary.completed && run.startError().empty();
    it.error = !summary.error.empty() ? summary.error : run.startError();
    recorder->finish(it);
    if (ilc) {
      it.learned = std::any_of(run.events().begin(), run.events().end(), [](const SessionEvent& e) {
        return e.kind == SessionEvent::Kind::kLearned;
      });
      if (it.learned) {
        *learning = run.cycle().ilc().learning();
        if (!file.empty()) saveLearning(file, *learning, identity);
      }
    }
    session.iterations.push_back(it);
    if (options.progress) options.progress(it);
  }
  return session;
}

int plotActiveTraining(const std::string& dir) {
  return runTool("plot_active.py", {dir});
}

}  // namespace walker::app
