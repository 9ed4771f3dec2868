#pragma once
// The drives' side of the wire, as CSV: one line per tick in which WheelCommands arrived — the
// CLOCK_MONOTONIC time, how many arrived, the last one's four forces and the Heartbeat's Enable
// bit. What the drives were told, independent of walkerd's own telemetry (the system test judges
// the stop ramp from it).
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <string>

#include "walker/hal/io_result.hpp"
#include "walker/sim/device_simulator.hpp"

namespace walker::walkersim {

class DriveRecord {
 public:
  /// Returns "" or the error naming the file.
  std::string open(const std::string& path) {
    if (path.empty()) return {};
    file_ = std::fopen(path.c_str(), "we");
    if (file_ == nullptr) return hal::describeErrno("--record " + path, errno);
    std::fputs("t_ns,commands,f1_n,f2_n,f3_n,f4_n,enable\n", file_);
    return {};
  }
  ~DriveRecord() {
    if (file_ != nullptr) std::fclose(file_);
  }
  DriveRecord() = default;
  DriveRecord(const DriveRecord&) = delete;
  DriveRecord& operator=(const DriveRecord&) = delete;

  void add(std::int64_t t_ns, const sim::DeviceSimulator& d) {
    const std::uint64_t commands = d.stats().commands;
    if (file_ == nullptr || commands == commands_) return;
    const auto& f = d.commandedForces();
    std::fprintf(file_, "%lld,%llu,%.2f,%.2f,%.2f,%.2f,%d\n", static_cast<long long>(t_ns),
                 static_cast<unsigned long long>(commands - commands_), f[0], f[1], f[2], f[3],
                 d.heartbeatEnable() ? 1 : 0);
    std::fflush(file_);  // a reader follows it while walkersim runs
    commands_ = commands;
  }

 private:
  std::FILE* file_ = nullptr;
  std::uint64_t commands_ = 0;
};

}  // namespace walker::walkersim
