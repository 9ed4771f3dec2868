#include "walker/app/psr_reestimator.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "walker/hal/thread_start.hpp"

namespace walker::app {

PsrReestimatorOptions psrReestimatorOptions(const PsrConfig& c, double rate_hz) {
  PsrReestimatorOptions o;
  o.embedding = embeddingOptions(c, rate_hz);
  o.window_samples = static_cast<std::size_t>(samplesOf(c.estimation_window_s, rate_hz));
  o.first_samples = static_cast<std::size_t>(samplesOf(c.first_estimate_s, rate_hz));
  o.period_samples = static_cast<std::size_t>(samplesOf(c.reestimate_period_s, rate_hz));
  return o;
}

PsrReestimator::PsrReestimator(const PsrReestimatorOptions& options,
                               util::SeqLock<predict::PsrParameters>& output)
    : options_(options),
      output_(output),
      next_due_(std::max<std::size_t>(options.first_samples, 1)) {
  options_.window_samples = std::max<std::size_t>(options_.window_samples, 1);
  options_.period_samples = std::max<std::size_t>(options_.period_samples, 1);
}

PsrReestimator::~PsrReestimator() {
  stop();
}

void PsrReestimator::start() {
  const std::lock_guard<std::mutex> lock(mutex_);
  if (thread_.joinable()) return;
  stopping_ = false;
  thread_ = hal::startThread("the PSR re-estimation's thread", [this] { run(); });
}

void PsrReestimator::stop() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void PsrReestimator::add(const Vec3& angular_rate_world, const Vec3& patient_velocity) {
  const Vec3& rate = angular_rate_world;
  const Vec3& velocity = patient_velocity;
  bool due = false;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    samples_.push_back({rate.x(), rate.y(), rate.z(), velocity.x(), velocity.y(), velocity.z()});
    if (samples_.size() > options_.window_samples) samples_.pop_front();
    ++received_;
    due = received_ >= next_due_;
  }
  if (due) wake_.notify_one();
}

void PsrReestimator::publish(const telemetry::TelemetryRecord& r) {
  add(r.imu_gyro_world, r.patient_velocity_measured);
}

predict::PsrParameters PsrReestimator::estimate(
    const std::array<std::vector<double>, 6>& window) const {
  predict::PsrParameters p;
  for (std::size_t a = 0; a < 3; ++a) {
    // Non-finite samples (a sensor glitch) are left out, as the real-time history does.
    std::vector<double> x, y;
    for (std::size_t i = 0; i < window[a].size(); ++i) {
      if (!std::isfinite(window[a][i]) || !std::isfinite(window[a + 3][i])) continue;
      x.push_back(window[a][i]);
      y.push_back(window[a + 3][i]);
    }
    const predict::EmbeddingEstimate e = predict::estimateEmbedding(x, y, options_.embedding);
    p.valid[a] = e.ok();
    if (e.ok()) p.axes[a] = e.embedding;
  }
  return p;
}

std::array<std::vector<double>, 6> PsrReestimator::takeWindow() {
  std::array<std::vector<double>, 6> window;
  for (auto& column : window)
    column.reserve(samples_.size());
  for (const auto& s : samples_)
    for (std::size_t c = 0; c < 6; ++c)
      window[c].push_back(s[c]);
  next_due_ = received_ + options_.period_samples;
  return window;
}

void PsrReestimator::store(const predict::PsrParameters& p) {
  output_.store(p);
  failed_axes_ += static_cast<std::uint64_t>(std::count(p.valid.begin(), p.valid.end(), false));
  ++estimates_;
}

bool PsrReestimator::estimateNowIfDue() {
  std::array<std::vector<double>, 6> window;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (received_ < next_due_) return false;
    window = takeWindow();
  }
  store(estimate(window));
  return true;
}

void PsrReestimator::run() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (true) {
    wake_.wait(lock, [this] { return stopping_ || received_ >= next_due_; });
    if (stopping_) return;
    const std::array<std::vector<double>, 6> window = takeWindow();
    lock.unlock();  // the estimate runs without holding up the producer
    store(estimate(window));
    lock.lock();
  }
}

}  // namespace walker::app
