#include "walker/predict/psr_baselines.hpp"

#include <algorithm>
#include <cmath>

#include <array>

#include "walker/predict/psr_cholesky.hpp"

namespace walker::predict {

void persistenceForecast(std::span<const double> y, std::span<double> out) noexcept {
  std::fill(out.begin(), out.end(), y.empty() ? 0.0 : y.back());
}

bool constantVelocityForecast(std::span<const double> y, int samples,
                              std::span<double> out) noexcept {
  const auto m = static_cast<std::size_t>(std::max(samples, 2));
  if (y.size() < m) {
    persistenceForecast(y, out);
    return false;
  }
  // Line a + b·t through t = 0 … m−1 (the newest at m−1), centred at t̄ = (m−1)/2.
  const std::span<const double> w = y.last(m);
  const double t_mean = 0.5 * static_cast<double>(m - 1);
  double y_mean = 0.0;
  for (const double v : w)
    y_mean += v;
  y_mean /= static_cast<double>(m);
  double sty = 0.0;
  double stt = 0.0;
  for (std::size_t i = 0; i < m; ++i) {
    const double t = static_cast<double>(i) - t_mean;
    sty += t * (w[i] - y_mean);
    stt += t * t;
  }
  const double slope = sty / stt;
  for (std::size_t h = 0; h < out.size(); ++h)
    out[h] = y_mean + slope * (static_cast<double>(m - 1 + h + 1) - t_mean);
  return true;
}

bool ar2Forecast(std::span<const double> y, std::span<double> out) noexcept {
  const std::size_t n = y.size();
  if (n < 8) {
    persistenceForecast(y, out);
    return false;
  }
  // Normal equations of y(i) = a₁ y(i−1) + a₂ y(i−2) + c, centred on the window mean so that
  // the intercept does not spoil the conditioning.
  double mean = 0.0;
  for (const double v : y)
    mean += v;
  mean /= static_cast<double>(n);
  SmallCholesky<3>::Matrix a{};  // row-major, lower triangle
  std::array<double, 3> c{};
  for (std::size_t i = 2; i < n; ++i) {
    const std::array<double, 3> r{y[i - 1] - mean, y[i - 2] - mean, 1.0};
    for (int p = 0; p < 3; ++p) {
      for (int q = 0; q <= p; ++q)
        a[SmallCholesky<3>::at(p, q)] += r[p] * r[q];
      c[p] += r[p] * (y[i] - mean);
    }
  }
  // Unit-scaled conditioning test, as for the PSR fit: a constant window is singular.
  SmallCholesky<3> chol;
  const double trace = a[0] + a[4] + a[8];
  if (!chol.factorise(a, 3) || !(chol.minPivotSquared() > 1e-12 * trace)) {
    persistenceForecast(y, out);
    return false;
  }
  chol.solveInPlace(c);
  // Only a stationary AR(2) is a forecaster (roots of z² − a₁z − a₂ inside the unit circle: the
  // stability triangle); an explosive fit of a transient would extrapolate to infinity.
  if (!(std::abs(c[1]) < 1.0 && c[1] + c[0] < 1.0 && c[1] - c[0] < 1.0)) {
    persistenceForecast(y, out);
    return false;
  }
  double y1 = y[n - 1] - mean;
  double y2 = y[n - 2] - mean;
  for (double& o : out) {
    const double next = c[0] * y1 + c[1] * y2 + c[2];
    o = next + mean;
    y2 = y1;
    y1 = next;
  }
  return true;
}

}  // namespace walker::predict
