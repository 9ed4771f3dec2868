// The Prometheus textfile (docs/metrics.md): what one write costs walkerd's housekeeping thread,
// every daemon.metrics.interval_s — rendering the snapshot, and rendering plus replacing the
// file (temporary file, rename) in a folder of the system's temporary directory (/dev/shm, a
// tmpfs as /run is on a walker, when there is one).
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <filesystem>
#include <string>

#include "metrics.hpp"
#include "walker/app/replace_file.hpp"

namespace {

using namespace walker;

daemon::StatusSnapshot snapshot() {
  daemon::StatusSnapshot s;
  s.cycles = 123456;
  s.mode = 1;
  s.imu_age_s = 0.0025;
  s.drive_age_s = 0.004;
  s.udp_roles[0].received = s.udp_roles[0].accepted = 30864;
  s.udp_roles[1].received = s.udp_roles[1].accepted = 30864;
  s.lateness = {123456, 12288, 50176, 120832, 250000, 2000000000};
  s.compute = {123456, 46080, 79872, 155736, 155736, 6000000000};
  return s;
}

daemon::MetricsContext context() {
  daemon::MetricsContext c;
  c.version = "0.1.0";
  c.input_timeout_s = {0.1, 0.2, 0.1, 0.1};
  return c;
}

void BM_MetricsRender(benchmark::State& state) {
  const daemon::StatusSnapshot s = snapshot();
  const daemon::MetricsContext c = context();
  std::size_t bytes = 0;
  for (auto _ : state) {
    const std::string text = daemon::renderMetrics(s, c);
    bytes = text.size();
    benchmark::DoNotOptimize(text.data());
  }
  state.counters["bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_MetricsRender);

void BM_MetricsRenderAndReplaceFile(benchmark::State& state) {
  namespace fs = std::filesystem;
  const fs::path base = fs::exists("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
  const fs::path dir = base / ("walker-bench-metrics-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string file = (dir / "walkerd.prom").string();
  const daemon::StatusSnapshot s = snapshot();
  const daemon::MetricsContext c = context();
  for (auto _ : state) {
    const auto e = app::replaceFile(file, daemon::renderMetrics(s, c), {0644, false});
    if (e) {
      state.SkipWithError(e->message().c_str());
      break;
    }
  }
  fs::remove_all(dir);
}
BENCHMARK(BM_MetricsRenderAndReplaceFile);

}  // namespace
