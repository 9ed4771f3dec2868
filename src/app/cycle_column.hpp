#pragma once
// One field of a recording's /walker/cycle records, by name. Recording::value() finds the name on
// every call; the session report reads some twenty fields of every cycle — 180 000 cycles in a
// 30-minute session — so the name is found once here and each cycle is an index.
// Internal to walker_app.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string_view>

#include "walker/app/mcap_reader.hpp"

namespace walker::app::report {

/// The commanded wheel forces' fields, wheel 1 to 4.
inline constexpr const char* kWheelForceFields[] = {"f1_cmd", "f2_cmd", "f3_cmd", "f4_cmd"};

class CycleColumn {
 public:
  CycleColumn(const Recording& rec, std::string_view name) : rec_(&rec) {
    const auto it = std::find(rec.cycle_fields.begin(), rec.cycle_fields.end(), name);
    if (it != rec.cycle_fields.end())
      index_ = static_cast<std::size_t>(it - rec.cycle_fields.begin());
  }

  /// The recording has this field.
  bool present() const noexcept { return index_ != kAbsent; }

  /// Cycle i's value; NaN when the field is absent (as Recording::value()).
  double operator[](std::size_t i) const noexcept {
    if (!present()) return std::nan("");
    return rec_->cycle_values[i * rec_->cycle_fields.size() + index_];
  }

 private:
  static constexpr std::size_t kAbsent = static_cast<std::size_t>(-1);
  const Recording* rec_;
  std::size_t index_ = kAbsent;
};

}  // namespace walker::app::report
