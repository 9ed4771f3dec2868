#include "call_times.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace walker::bench {

double Samples::percentile(double p) const {
  if (us.empty()) return std::nan("");
  std::vector<double> s = us;
  std::sort(s.begin(), s.end());
  const auto rank = static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(s.size())));
  return s[std::clamp<std::size_t>(rank, 1, s.size()) - 1];
}

double Samples::mean() const {
  return us.empty() ? std::nan("")
                    : std::accumulate(us.begin(), us.end(), 0.0) / static_cast<double>(us.size());
}

void report(benchmark::State& state, const std::string& prefix, const Samples& s) {
  state.counters[prefix + "p50_us"] = s.percentile(50);
  state.counters[prefix + "p99_us"] = s.percentile(99);
  state.counters[prefix + "max_us"] = s.percentile(100);
}

}  // namespace walker::bench
