#include "walker/predict/psr_predictor.hpp"

#include <cmath>
#include <sstream>

namespace walker::predict {

std::string PsrOptions::validate() const {
  if (auto e = fit.validate(); !e.empty()) return e;
  std::ostringstream s;
  if (history_samples < 16) {
    s << "history_samples must be >= 16, got " << history_samples;
  } else if (min_history_samples < 1 || min_history_samples > history_samples) {
    s << "min_history_samples must be in [1, history_samples], got " << min_history_samples;
  } else if (!(blend_alpha >= 0.0 && blend_alpha < 1.0)) {
    s << "blend_alpha must be in [0, 1), got " << blend_alpha;
  }
  return s.str();
}

}  // namespace walker::predict
