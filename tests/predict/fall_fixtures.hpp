#pragma once
// Shared by the fall-predictor tests: a model with seeded random weights (so the pure code is
// tested without the trained file), and a scalar double-precision reference of the network.
#include <cmath>
#include <vector>

#include "walker/predict/fall_model.hpp"
#include "walker/util/rng.hpp"

namespace walker::predict::testing {

inline FallModel randomModel(std::uint64_t seed, double scale = 0.3) {
  util::Rng rng(seed);
  FallModel m;
  m.weights.resize(ShippedFallNetwork::Weights::kCount);
  for (auto& w : m.weights)
    w = static_cast<float>(rng.uniform(-scale, scale));
  // acc, rate, |acc|, |rate|, jerk, tilt (fall_features.hpp)
  m.mean = {0.0, 0.0, 9.8, 0.0, 0.0, 0.0, 9.8, 0.5, 20.0, 0.3};
  m.std = {3.0, 3.0, 3.0, 1.0, 1.0, 1.0, 3.0, 0.5, 20.0, 0.3};
  m.guard = {0.6, 0.1, 0.3, 0.5};
  m.caution = {0.3, 0.1, 0.15, 0.5};
  return m;
}

/// The ten input channels of FallFeatures from a sequence of raw six-channel step averages,
/// written out independently (SPEC-level definitions, plain loops).
inline std::vector<std::vector<double>> referenceFeatures(
    const std::vector<std::vector<double>>& raw, double rate_hz) {
  const double alpha = 1.0 - std::exp(-1.0 / (0.25 * rate_hz));
  std::vector<std::vector<double>> out;
  double g[3] = {0, 0, 0}, prev[3] = {0, 0, 0};
  for (std::size_t k = 0; k < raw.size(); ++k) {
    const auto& x = raw[k];
    std::vector<double> f(x.begin(), x.begin() + 6);
    double a2 = 0, w2 = 0, d2 = 0;
    for (int i = 0; i < 3; ++i) {
      g[i] = k == 0 ? x[i] : g[i] + alpha * (x[i] - g[i]);
      const double d = k == 0 ? 0.0 : x[i] - prev[i];
      a2 += x[i] * x[i];
      w2 += x[3 + i] * x[3 + i];
      d2 += d * d;
      prev[i] = x[i];
    }
    f.push_back(std::sqrt(a2));
    f.push_back(std::sqrt(w2));
    f.push_back(std::sqrt(d2) * rate_hz);
    f.push_back(std::atan2(std::sqrt(g[0] * g[0] + g[1] * g[1]), g[2]));
    out.push_back(f);
  }
  return out;
}

/// y = W x + b for a row-major block of the flat weights.
struct Flat {
  const std::vector<float>& w;
  std::size_t at = 0;
  std::vector<double> take(std::size_t n) {
    std::vector<double> v(w.begin() + static_cast<long>(at), w.begin() + static_cast<long>(at + n));
    at += n;
    return v;
  }
};

inline std::vector<double> matvec(const std::vector<double>& m, const std::vector<double>& x,
                                  std::size_t rows) {
  std::vector<double> y(rows, 0.0);
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < x.size(); ++c)
      y[r] += m[r * x.size() + c] * x[c];
  return y;
}

inline double sigmoid(double x) {
  return 1.0 / (1.0 + std::exp(-x));
}

/// A network's sizes, for the reference below.
struct NetShape {
  std::size_t in, h1, h2, d, window, conv = 0, kernel = 0;
};

inline NetShape shippedShape() {
  return {kFallInputs, kFallHidden1,      kFallHidden2,   kFallAttention,
          kFallWindow, kFallConvChannels, kFallConvKernel};
}

/// One network of SPEC §4 (with issue 21's optional causal convolution) written out in double,
/// whole sequence at a time, from the file's flat weight layout (tools/fall/modelfile.py),
/// starting at `f.at`: its log-odds z₁ − z₀ per step of normalised inputs. An independent check
/// of the Eigen streaming code.
inline std::vector<double> referenceLogOdds(Flat& f, const NetShape& n,
                                            const std::vector<std::vector<double>>& xn) {
  struct Lstm {
    std::vector<double> wih, whh, b;
    std::vector<double> h, c;
    std::size_t n;
    std::vector<double> step(const std::vector<double>& x) {
      std::vector<double> z = b;
      const auto a = matvec(wih, x, 4 * n);
      const auto r = matvec(whh, h, 4 * n);
      for (std::size_t i = 0; i < 4 * n; ++i)
        z[i] += a[i] + r[i];
      for (std::size_t i = 0; i < n; ++i) {
        const double ig = sigmoid(z[i]), fg = sigmoid(z[n + i]), gg = std::tanh(z[2 * n + i]),
                     og = sigmoid(z[3 * n + i]);
        c[i] = fg * c[i] + ig * gg;
        h[i] = og * std::tanh(c[i]);
      }
      return h;
    }
  };
  std::vector<double> cw, cb;
  if (n.conv) {
    cw = f.take(n.conv * n.in * n.kernel);  // [c][i][k], tap K − 1 the newest step
    cb = f.take(n.conv);
  }
  const std::size_t l1_in = n.conv ? n.conv : n.in;
  Lstm l1{f.take(4 * n.h1 * l1_in),  f.take(4 * n.h1 * n.h1),   f.take(4 * n.h1),
          std::vector<double>(n.h1), std::vector<double>(n.h1), n.h1};
  Lstm l2{f.take(4 * n.h2 * n.h1),   f.take(4 * n.h2 * n.h2),   f.take(4 * n.h2),
          std::vector<double>(n.h2), std::vector<double>(n.h2), n.h2};
  const std::size_t d = n.d;
  const auto wq = f.take(d * n.h2), wk = f.take(d * n.h2), wv = f.take(d * n.h2);
  const auto fcw = f.take(2 * d), fcb = f.take(2);
  std::vector<std::vector<double>> keys, values;
  std::vector<double> z;
  for (std::size_t t = 0; t < xn.size(); ++t) {
    std::vector<double> x = xn[t];
    if (n.conv) {
      std::vector<double> y(cb);
      for (std::size_t c = 0; c < n.conv; ++c) {
        for (std::size_t i = 0; i < n.in; ++i)
          for (std::size_t k = 0; k < n.kernel; ++k) {
            const long step = static_cast<long>(t) - static_cast<long>(n.kernel - 1 - k);
            if (step >= 0) y[c] += cw[(c * n.in + i) * n.kernel + k] * xn[step][i];
          }
        y[c] = std::max(0.0, y[c]);
      }
      x = y;
    }
    const auto h = l2.step(l1.step(x));
    keys.push_back(matvec(wk, h, d));
    values.push_back(matvec(wv, h, d));
    const auto q = matvec(wq, h, d);
    const std::size_t lo = keys.size() > n.window ? keys.size() - n.window : 0;
    std::vector<double> s;
    double top = -1e300;
    for (std::size_t k = lo; k < keys.size(); ++k) {
      double dot = 0.0;
      for (std::size_t i = 0; i < d; ++i)
        dot += q[i] * keys[k][i];
      s.push_back(dot / std::sqrt(static_cast<double>(d)));
      top = std::max(top, s.back());
    }
    double sum = 0.0;
    for (auto& v : s)
      sum += (v = std::exp(v - top));
    std::vector<double> ctx(d, 0.0);
    for (std::size_t k = lo; k < keys.size(); ++k)
      for (std::size_t i = 0; i < d; ++i)
        ctx[i] += s[k - lo] / sum * values[k][i];
    const auto zz = matvec(fcw, ctx, 2);
    z.push_back((zz[1] + fcb[1]) - (zz[0] + fcb[0]));
  }
  return z;
}

/// An ensemble of `members` networks of shape `n` (their blocks one after the other): P per
/// step, σ of the members' summed log-odds (fall_ensemble.hpp).
inline std::vector<double> referenceEnsemble(const std::vector<float>& weights, const NetShape& n,
                                             int members,
                                             const std::vector<std::vector<double>>& xn) {
  Flat f{weights};
  std::vector<double> z(xn.size(), 0.0);
  for (int m = 0; m < members; ++m) {
    const auto zm = referenceLogOdds(f, n, xn);
    for (std::size_t t = 0; t < z.size(); ++t)
      z[t] += zm[t];
  }
  std::vector<double> p;
  for (const double v : z)
    p.push_back(sigmoid(v));
  return p;
}

/// The shipped network (its sizes, its members) on raw ten-channel steps, normalised as the
/// predictor normalises them.
inline std::vector<double> referenceProbabilities(const FallModel& model,
                                                  const std::vector<std::vector<double>>& xs) {
  std::vector<std::vector<double>> xn;
  for (const auto& x : xs) {
    std::vector<double> v(kFallInputs);
    for (std::size_t i = 0; i < v.size(); ++i)
      v[i] = (x[i] - model.mean[i]) / model.std[i];
    xn.push_back(v);
  }
  return referenceEnsemble(model.weights, shippedShape(), kFallMembers, xn);
}

}  // namespace walker::predict::testing
