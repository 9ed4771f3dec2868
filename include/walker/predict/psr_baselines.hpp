#pragma once
// The reference forecasters the PSR predictor must beat (SPEC §5), on the same window of
// history it sees (oldest first, newest last); out[h−1] is the forecast h steps ahead.
//  - persistence: every step = the newest value.
//  - constant velocity: the series' rate of change held constant — the least-squares line
//    through the newest `samples` values, extended (a line through two noisy samples would
//    extrapolate the sensor noise; the default 10 samples is 0.1 s at 100 Hz). For a velocity
//    series this is a constant-acceleration extrapolation of the motion.
//  - AR(2): y(n+1) = a₁ y(n) + a₂ y(n−1) + c, least squares on the whole window, iterated.
// Allocation-free; degenerate fits (too few samples, singular normal equations, an AR(2) that
// is not stationary and would diverge) return persistence and false.
#include <span>

namespace walker::predict {

void persistenceForecast(std::span<const double> y, std::span<double> out) noexcept;
bool constantVelocityForecast(std::span<const double> y, int samples,
                              std::span<double> out) noexcept;
bool ar2Forecast(std::span<const double> y, std::span<double> out) noexcept;

}  // namespace walker::predict
