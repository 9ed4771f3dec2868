#pragma once
// Periodic re-estimation of the PSR delay τ and dimension k (SPEC §2 non-real-time threads,
// §5) on a thread of its own, handed to the real-time predictor through a util::SeqLock.
//
// Data path: the non-real-time side of the loop (the telemetry consumer) feeds every cycle's
// record to publish() — the IMU rate in the world frame and the IR patient velocity are
// telemetry columns — so the real-time loop owes this thread nothing but the records it
// publishes anyway. The thread keeps the newest `window_samples` cycles (bounded), and every
// `period_samples` new cycles (the first time after `first_samples`) estimates τ, k for the
// three axes (predict::estimateEmbedding) and stores them; an axis whose estimate is "not
// enough information" is marked invalid, and the predictor keeps what it had for it.
//
// The loop reads with SeqLock::tryLoad() and applies a new version with
// PsrVelocityPredictor::apply(); nothing here ever blocks it.
#include <array>
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <mutex>
#include <thread>

#include "walker/app/psr_config.hpp"
#include "walker/model/types.hpp"
#include "walker/predict/embedding.hpp"
#include "walker/predict/psr_velocity_predictor.hpp"
#include "walker/telemetry/telemetry_record.hpp"
#include "walker/util/seqlock.hpp"

namespace walker::app {

struct PsrReestimatorOptions {
  predict::EmbeddingOptions embedding;
  std::size_t window_samples = 2000;  // 20 s at 100 Hz
  std::size_t first_samples = 1000;
  std::size_t period_samples = 500;
};

/// The [psr] estimation keys at the loop rate.
PsrReestimatorOptions psrReestimatorOptions(const PsrConfig& config, double rate_hz);

class PsrReestimator final : public telemetry::TelemetrySink {
 public:
  PsrReestimator(const PsrReestimatorOptions& options,
                 util::SeqLock<predict::PsrParameters>& output);
  ~PsrReestimator() override;  // stops and joins the thread
  PsrReestimator(const PsrReestimator&) = delete;
  PsrReestimator& operator=(const PsrReestimator&) = delete;

  /// Starts the thread (idempotent).
  void start();
  /// Asks the thread to finish its current estimate and joins it (idempotent).
  void stop();
  /// Without the thread (a simulated run, which must not depend on thread timing): estimates
  /// at once, on the caller's thread, when an estimate is due. True when one was stored.
  bool estimateNowIfDue();

  /// One cycle's sample (non-real-time callers only: takes a mutex).
  void add(const Vec3& angular_rate_world, const Vec3& patient_velocity);
  /// TelemetrySink: add(record.imu_gyro_world, record.patient_velocity_measured).
  void publish(const telemetry::TelemetryRecord& record) override;

  /// Estimates stored so far, and axes that were "not enough information" in them.
  std::uint64_t estimates() const noexcept { return estimates_.load(); }
  std::uint64_t failedAxes() const noexcept { return failed_axes_.load(); }

 private:
  void run();
  std::array<std::vector<double>, 6> takeWindow();  // with mutex_ held
  void store(const predict::PsrParameters& p);
  predict::PsrParameters estimate(const std::array<std::vector<double>, 6>& window) const;

  PsrReestimatorOptions options_;
  util::SeqLock<predict::PsrParameters>& output_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::array<double, 6>> samples_;  // ω_x, ω_y, ω_z, v_x, v_y, ω_patient
  std::uint64_t received_ = 0;
  std::uint64_t next_due_ = 0;
  bool stopping_ = false;
  std::thread thread_;
  std::atomic<std::uint64_t> estimates_{0};
  std::atomic<std::uint64_t> failed_axes_{0};
};

}  // namespace walker::app
