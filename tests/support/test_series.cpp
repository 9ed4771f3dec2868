#include "test_series.hpp"

#include <array>

namespace walker::test {

std::vector<double> lorenzX(std::size_t n, double dt, std::size_t transient) {
  using State = std::array<double, 3>;
  auto f = [](const State& v) {
    return State{10.0 * (v[1] - v[0]), v[0] * (28.0 - v[2]) - v[1], v[0] * v[1] - 8.0 / 3.0 * v[2]};
  };
  auto axpy = [](const State& v, double a, const State& d) {
    return State{v[0] + a * d[0], v[1] + a * d[1], v[2] + a * d[2]};
  };
  State v{1.0, 1.0, 1.0};
  std::vector<double> out;
  out.reserve(n);
  for (std::size_t i = 0; i < n + transient; ++i) {
    const State k1 = f(v);
    const State k2 = f(axpy(v, dt / 2, k1));
    const State k3 = f(axpy(v, dt / 2, k2));
    const State k4 = f(axpy(v, dt, k3));
    for (int c = 0; c < 3; ++c)
      v[c] += dt / 6 * (k1[c] + 2 * k2[c] + 2 * k3[c] + k4[c]);
    if (i >= transient) out.push_back(v[0]);
  }
  return out;
}

std::vector<double> henonX(std::size_t n, std::size_t transient) {
  double x = 0.1;
  double y = 0.1;
  std::vector<double> out;
  out.reserve(n);
  for (std::size_t i = 0; i < n + transient; ++i) {
    const double xn = 1.0 - 1.4 * x * x + y;
    y = 0.3 * x;
    x = xn;
    if (i >= transient) out.push_back(x);
  }
  return out;
}

}  // namespace walker::test
