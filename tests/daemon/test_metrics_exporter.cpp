// The Prometheus textfile's writer (src/walkerd/metrics_exporter.hpp) on real folders: written
// once the loop published a snapshot and then every interval, readable by another user whatever
// the umask, nothing left beside it; a folder that is missing, not a folder or not writable is
// said once, every failed write counted, and the file comes back when the folder does; the
// last file says walkerd stopped; a reload's timeouts reach the file.
#include "metrics_exporter.hpp"

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "temp_folder.hpp"

namespace walker::daemon {
namespace {

namespace fs = std::filesystem;
constexpr std::int64_t kSecond = 1'000'000'000;

std::string read(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

struct Rig {
  explicit Rig(const fs::path& dir, double interval_s = 5.0) {
    MetricsExporterOptions o;
    o.dir = dir.string();
    o.interval_s = interval_s;
    o.version = "test";
    o.input_timeout_s = {0.1, 0.2, 0.1, 0.1};
    exporter = std::make_unique<MetricsExporter>(
        ch, o, [this](const std::string& m) { warnings.push_back(m); },
        [this](const std::string& m) { infos.push_back(m); });
  }
  /// What the loop does every few cycles.
  void publish(control::Mode mode, std::uint64_t cycles) {
    StatusSnapshot s;
    s.mode = static_cast<std::uint8_t>(mode);
    s.cycles = cycles;
    ch.status.store(s);
  }
  Channels ch;
  std::vector<std::string> warnings, infos;
  std::unique_ptr<MetricsExporter> exporter;
};

bool has(const std::string& text, const std::string& line) {
  return text.find("\n" + line + "\n") != std::string::npos;
}

TEST(MetricsExporter, WritesOnceTheLoopPublishedThenEveryIntervalReadableByOthers) {
  test::TempFolder tmp("metrics");
  Rig r(tmp.path());
  const fs::path file = tmp.path() / "walkerd.prom";
  EXPECT_EQ(r.exporter->file(), file.string());
  r.exporter->poll(0);  // nothing published yet: nothing written, nothing failed
  EXPECT_FALSE(fs::exists(file));
  EXPECT_EQ(r.ch.metrics_failures.load(), 0U);

  const mode_t umask_before = ::umask(077);  // the unit's UMask
  r.publish(control::Mode::kTrack, 100);
  r.exporter->poll(1);
  ::umask(umask_before);
  ASSERT_TRUE(fs::exists(file));
  struct stat st {};
  ASSERT_EQ(::stat(file.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0644U);  // node_exporter runs as user prometheus
  std::string text = read(file);
  EXPECT_TRUE(has(text, "walkerd_mode{mode=\"track\"} 1")) << text;
  EXPECT_TRUE(has(text, "walkerd_loop_cycles_total 100"));
  EXPECT_TRUE(has(text, "walkerd_running 1"));
  EXPECT_EQ(r.ch.metrics_written.load(), 1U);
  // Only the file: the temporary one was renamed over it.
  EXPECT_EQ(std::distance(fs::directory_iterator(tmp.path()), fs::directory_iterator{}), 1);

  r.publish(control::Mode::kSafeStop, 200);
  r.exporter->poll(1 + 5 * kSecond - 1);  // within the interval: the old file stays
  EXPECT_TRUE(has(read(file), "walkerd_loop_cycles_total 100"));
  r.exporter->poll(1 + 5 * kSecond);
  text = read(file);
  EXPECT_TRUE(has(text, "walkerd_mode{mode=\"safe_stop\"} 1"));
  EXPECT_TRUE(has(text, "walkerd_loop_cycles_total 200"));
  EXPECT_EQ(r.ch.metrics_written.load(), 2U);
  EXPECT_TRUE(r.warnings.empty());
}

TEST(MetricsExporter, AMissingFolderIsSaidOnceCountedEveryTimeAndTheFileComesBackWithIt) {
  test::TempFolder tmp("metrics");
  const fs::path dir = tmp.path() / "textfile";  // not there (yet)
  Rig r(dir, 1.0);
  r.publish(control::Mode::kIdle, 10);
  for (int i = 0; i < 5; ++i)
    r.exporter->poll(i * kSecond);
  EXPECT_EQ(r.ch.metrics_failures.load(), 5U);
  EXPECT_TRUE(r.ch.metrics_failing.load());
  EXPECT_EQ(r.ch.metrics_written.load(), 0U);
  ASSERT_EQ(r.warnings.size(), 1U);
  EXPECT_NE(r.warnings[0].find((dir / "walkerd.prom.tmp").string() + ": create: No such file"),
            std::string::npos)
      << r.warnings[0];
  EXPECT_NE(r.warnings[0].find("daemon.metrics.textfile_dir"), std::string::npos);
  EXPECT_TRUE(r.infos.empty());

  fs::create_directory(dir);
  r.exporter->poll(5 * kSecond);
  const std::string text = read(dir / "walkerd.prom");
  EXPECT_TRUE(has(text, "walkerd_metrics_write_failures_total 5")) << text;
  EXPECT_FALSE(r.ch.metrics_failing.load());
  ASSERT_EQ(r.infos.size(), 1U);
  EXPECT_NE(r.infos[0].find("written again after 5 failed writes"), std::string::npos);
  // Failing again later is said again, once.
  fs::remove_all(dir);
  r.exporter->poll(6 * kSecond);
  r.exporter->poll(7 * kSecond);
  EXPECT_EQ(r.warnings.size(), 2U);
  EXPECT_EQ(r.ch.metrics_failures.load(), 7U);
}

TEST(MetricsExporter, AFolderThatIsAFileIsAFailureNamingIt) {
  test::TempFolder tmp("metrics");
  tmp.write("not_a_folder", "x");
  Rig r(tmp.path() / "not_a_folder");
  r.publish(control::Mode::kIdle, 10);
  r.exporter->poll(0);
  ASSERT_EQ(r.warnings.size(), 1U);
  EXPECT_NE(r.warnings[0].find("create: Not a directory"), std::string::npos) << r.warnings[0];
  EXPECT_EQ(r.ch.metrics_failures.load(), 1U);
}

// A folder walkerd's user may not write: root writes anywhere, so the writer runs in a child
// that has become an unprivileged user first (nobody), as walkerd runs as user walkerd.
TEST(MetricsExporter, AFolderItMayNotWriteIsAFailureNamingIt) {
  test::TempFolder tmp("metrics");
  const fs::path dir = tmp.path() / "readonly";
  fs::create_directory(dir);
  ::chmod(dir.c_str(), 0555);
  ::chmod(tmp.path().c_str(), 0755);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    if (::geteuid() == 0 && (::setgid(65534) != 0 || ::setuid(65534) != 0)) ::_exit(3);
    Rig r(dir);
    r.publish(control::Mode::kIdle, 10);
    r.exporter->poll(0);
    const bool said = r.warnings.size() == 1 &&
                      r.warnings[0].find("create: Permission denied") != std::string::npos;
    ::_exit(said && r.ch.metrics_failures.load() == 1 ? 0 : 1);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ::chmod(dir.c_str(), 0755);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "3: could not become nobody; 1: no single EACCES warning";
  EXPECT_FALSE(fs::exists(dir / "walkerd.prom"));
}

TEST(MetricsExporter, TheLastFileHasTheLoopsLastSnapshotAndSaysNotRunning) {
  test::TempFolder tmp("metrics");
  Rig r(tmp.path());
  r.exporter->finish();  // the loop never published: nothing to say
  EXPECT_FALSE(fs::exists(tmp.path() / "walkerd.prom"));
  r.publish(control::Mode::kTrack, 100);
  r.exporter->poll(0);
  r.publish(control::Mode::kIdle, 150);
  r.exporter->finish();
  const std::string text = read(tmp.path() / "walkerd.prom");
  EXPECT_TRUE(has(text, "walkerd_running 0"));
  EXPECT_TRUE(has(text, "walkerd_mode{mode=\"idle\"} 1"));
  EXPECT_TRUE(has(text, "walkerd_loop_cycles_total 150"));
}

TEST(MetricsExporter, AReloadsTimeoutsReachTheFile) {
  test::TempFolder tmp("metrics");
  Rig r(tmp.path(), 1.0);
  r.publish(control::Mode::kIdle, 10);
  r.exporter->poll(0);
  EXPECT_TRUE(
      has(read(tmp.path() / "walkerd.prom"), "walkerd_input_timeout_seconds{input=\"imu\"} 0.1"));
  control::SupervisorParams p;
  p.imu_timeout_s = 0.3;
  p.drive_timeout_s = 0.25;
  r.ch.supervisor.store(p);  // what reloadConfig does on SIGHUP
  r.exporter->poll(kSecond);
  const std::string text = read(tmp.path() / "walkerd.prom");
  EXPECT_TRUE(has(text, "walkerd_input_timeout_seconds{input=\"imu\"} 0.3")) << text;
  EXPECT_TRUE(has(text, "walkerd_input_timeout_seconds{input=\"drives\"} 0.25"));
}

}  // namespace
}  // namespace walker::daemon
