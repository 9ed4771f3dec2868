// The soak's report: the same figures as JSON (for tools) and as text (for the operator).
#include <cstdio>

#include <nlohmann/json.hpp>

#include "soak.hpp"

namespace walker::soak {

namespace {

double us(std::int64_t ns) {
  return static_cast<double>(ns) * 1e-3;
}

std::string line(const char* fmt, auto... args) {
  char buf[256];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

}  // namespace

std::string reportJson(const SoakResult& r, const SoakOptions& o) {
  using json = nlohmann::ordered_json;
  json rss = json::array();
  for (const auto& s : r.rss)
    rss.push_back({{"t_s", s.t_s}, {"rss_kib", s.rss_kib}, {"wall_s", s.wall_s}});
  json faults = json::object();
  for (std::size_t i = 0; i < hal::kInjectedFaultCount; ++i) {
    const FaultTally& f = r.faults[i];
    faults[hal::toString(static_cast<hal::InjectedFault>(i))] = {
        {"injected", f.injected},
        {"detected", f.detected},
        {"counter_moved", f.counter_delta},
        {"max_detection_s", f.max_detection_s}};
  }
  json modes = json::object();
  for (std::size_t i = 0; i < control::kModeCount; ++i)
    modes[control::toString(static_cast<control::Mode>(i))] = {
        {"entries", r.mode_entries[i]},
        {"hours", static_cast<double>(r.mode_cycles[i]) * r.period_s / 3600.0}};
  json transitions = json::object();
  for (std::size_t i = 1; i < control::kCauseCount; ++i)
    if (r.transitions[i] > 0)
      transitions[control::toString(static_cast<control::Cause>(i))] = r.transitions[i];
  const json doc = {{"ok", r.ok()},
                    {"seed", o.seed},
                    {"simulated_hours", r.simulated_s / 3600.0},
                    {"wall_s", r.wall_s},
                    {"cycles", r.cycles},
                    {"compute",
                     {{"clock", o.cpu_time ? "thread_cpu" : "monotonic"},
                      {"budget_us", r.period_s * 1e6},
                      {"overruns", r.overruns},
                      {"overruns_judged", o.max_overruns >= 0},
                      {"p50_us", us(r.p50_compute_ns)},
                      {"p99_us", us(r.p99_compute_ns)},
                      {"p999_us", us(r.p999_compute_ns)},
                      {"max_us", us(r.max_compute_ns)}}},
                    {"rss",
                     {{"start_kib", r.rss.front().rss_kib},
                      {"end_kib", r.rss.back().rss_kib},
                      {"growth_after_warmup_kib", r.rss_growth_kib},
                      {"limit_kib", o.max_rss_growth_kib},
                      {"samples", rss}}},
                    {"faults", faults},
                    {"modes", modes},
                    {"transitions", transitions},
                    {"sessions", r.sessions},
                    {"resets", r.resets},
                    {"refusals", r.refusals},
                    {"max_force_n", r.max_force_n},
                    {"max_force_step_n", r.max_force_step_n},
                    {"failures", r.failures}};
  return doc.dump(2) + "\n";
}

std::string reportText(const SoakResult& r, const SoakOptions& o) {
  std::string s = line(
      "soak: %s - %.3f simulated hours, %llu cycles in %.0f s wall (%.0fx real time)\n",
      r.ok() ? "PASS" : "FAIL", r.simulated_s / 3600.0, static_cast<unsigned long long>(r.cycles),
      r.wall_s, r.wall_s > 0 ? r.simulated_s / r.wall_s : 0.0);
  s += line(
      "  compute (%s): p50 %.1f / p99 %.1f / p99.9 %.1f / max %.1f us of a %.0f us budget; "
      "%llu overruns (%s)\n",
      o.cpu_time ? "thread CPU time" : "CLOCK_MONOTONIC", us(r.p50_compute_ns),
      us(r.p99_compute_ns), us(r.p999_compute_ns), us(r.max_compute_ns), r.period_s * 1e6,
      static_cast<unsigned long long>(r.overruns),
      o.max_overruns >= 0 ? "judged" : "reported, not judged: the machine's speed");
  s += line("  RSS: start %lld KiB, end %lld KiB, growth after the warm-up %lld KiB (limit %lld)\n",
            static_cast<long long>(r.rss.front().rss_kib),
            static_cast<long long>(r.rss.back().rss_kib), static_cast<long long>(r.rss_growth_kib),
            static_cast<long long>(o.max_rss_growth_kib));
  s += "  RSS samples (simulated h: KiB):";
  for (std::size_t i = 0; i < r.rss.size(); ++i)
    s += line("%s %.2f: %lld", i % 6 == 0 ? "\n   " : ",", r.rss[i].t_s / 3600.0,
              static_cast<long long>(r.rss[i].rss_kib));
  s += "\n  faults (injected / detected, counter moved, longest time to SAFE_STOP):\n";
  for (std::size_t i = 0; i < hal::kInjectedFaultCount; ++i) {
    const FaultTally& f = r.faults[i];
    s += line("    %-20s %5llu / %5llu  %7llu  %.3f s\n",
              hal::toString(static_cast<hal::InjectedFault>(i)),
              static_cast<unsigned long long>(f.injected),
              static_cast<unsigned long long>(f.detected),
              static_cast<unsigned long long>(f.counter_delta), f.max_detection_s);
  }
  s += "  modes (entries, simulated hours):";
  for (std::size_t i = 0; i < control::kModeCount; ++i)
    s += line(" %s %llu %.2f h;", control::toString(static_cast<control::Mode>(i)),
              static_cast<unsigned long long>(r.mode_entries[i]),
              static_cast<double>(r.mode_cycles[i]) * r.period_s / 3600.0);
  s += "\n  transitions by cause (walkerctl status):";
  for (std::size_t i = 1; i < control::kCauseCount; ++i)
    if (r.transitions[i] > 0)
      s += line(" %s %llu;", control::toString(static_cast<control::Cause>(i)),
                static_cast<unsigned long long>(r.transitions[i]));
  s += line(
      "\n  sessions %llu, resets %llu, refused commands %llu; max |force| %.2f N, max step "
      "%.2f N per cycle\n",
      static_cast<unsigned long long>(r.sessions), static_cast<unsigned long long>(r.resets),
      static_cast<unsigned long long>(r.refusals), r.max_force_n, r.max_force_step_n);
  for (const auto& f : r.failures)
    s += "  FAILED: " + f + "\n";
  return s;
}

}  // namespace walker::soak
