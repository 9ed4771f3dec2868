// MCAP recordings (mcap_writer.hpp, mcap_reader.hpp, mcap_telemetry.hpp, recording_folder.hpp):
// the round trip of walkerd's channels, every truncation point, every byte of a chunk damaged,
// files that are not MCAP, a message that does not fit its schema, a full disk, and the
// recordings folder's rotation and quota. The independent reader (@mcap/core) checks the same
// files in tests/cli (cli.mcap_*).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <thread>

#include "temp_folder.hpp"
#include "walker/app/csv_telemetry.hpp"
#include "walker/app/mcap_reader.hpp"
#include "walker/app/mcap_telemetry.hpp"
#include "walker/app/recording_folder.hpp"
#include "walker/app/sim_session.hpp"

namespace walker::app {
namespace {

namespace fs = std::filesystem;

telemetry::TelemetryRecord recordAt(int k) {
  telemetry::TelemetryRecord r;
  r.t_s = 0.01 * k;
  r.mode = 1;
  r.measured_pose = Vec3(0.001 * k, -0.5, 0.1);
  r.fall_probability = 0.001 * (k % 100);
  r.risk_tier = k >= 150 ? 1 : 0;
  r.imu_age_s = k == 0 ? std::numeric_limits<double>::infinity() : 0.0025;
  r.force_command = Vec4(1.0 / 3.0, -2.5e-7, 0.0, 42.0);
  return r;
}

msg::ImuSample sampleAt(int i) {
  msg::ImuSample s;
  s.t_ns = 2'500'000LL * i;
  s.accel_mps2 = Vec3(0.1 * i, -0.2, 9.81);
  s.gyro_rps = Vec3(0.01, 0.02 * i, -0.03);
  s.angle_rad = Vec3(0.0, 0.1, 1e-9 * i);
  return s;
}

/// 3 s of walkerd's channels: 300 records, 1200 IMU samples, an event, a mark, a command.
std::string writeRecording(const fs::path& dir, McapWriterOptions mcap = {}) {
  const std::string path = (dir / "run.mcap").string();
  TelemetryFileOptions o;
  o.metadata["walkerd"] = {{"version", "test"}, {"patient_id", "P01"}};
  McapTelemetryWriter w(path, o, mcap);
  SessionEvent e;
  e.t_s = 1.0;
  e.transition.from = control::Mode::kIdle;
  e.transition.to = control::Mode::kTrack;
  for (int k = 0; k < 300; ++k) {
    std::vector<msg::ImuSample> samples;
    for (int i = 4 * k; i < 4 * k + 4; ++i)
      samples.push_back(sampleAt(i));
    w.writeImu(samples);
    if (k == 100) w.writeEvent(e);
    if (k == 200) w.note(RecordingNote::kMark, 2.0, R"({"t_s":2,"at_s":1.5,"label":"fall"})");
    w.write(recordAt(k));
  }
  w.close();
  EXPECT_EQ(w.recordsWritten(), 300U);
  EXPECT_EQ(w.imuSamples(), 1200U);
  return path;
}

std::vector<std::uint8_t> bytesOf(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void writeBytes(const std::string& path, const std::vector<std::uint8_t>& b, std::size_t n) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(n));
}

TEST(Mcap, RoundTripGivesEveryChannelBack) {
  test::TempFolder dir("mcap");
  const Recording rec = readRecording(writeRecording(dir.path()));
  EXPECT_TRUE(rec.file.complete);
  EXPECT_FALSE(rec.file.problem.has_value());
  EXPECT_TRUE(rec.schema_errors.empty()) << rec.schema_errors.front();
  ASSERT_EQ(rec.cycles, 300U);
  EXPECT_EQ(rec.cycle_fields, telemetryFieldNames());
  // Values bit for bit, the CSV's text for them; +inf comes back as NaN (null in JSON).
  std::vector<double> values;
  for (int k = 0; k < 300; ++k) {
    telemetryValues(recordAt(k), values);
    for (std::size_t f = 0; f < values.size(); ++f) {
      const double got = rec.cycle_values[static_cast<std::size_t>(k) * values.size() + f];
      if (std::isfinite(values[f])) {
        EXPECT_EQ(got, values[f]) << rec.cycle_fields[f] << " of record " << k;
      } else {
        EXPECT_TRUE(std::isnan(got)) << rec.cycle_fields[f] << " of record " << k;
      }
    }
  }
  ASSERT_EQ(rec.imu.size(), 1200U);
  for (std::size_t i = 0; i < rec.imu.size(); ++i) {
    EXPECT_EQ(rec.imu_seq[i], i);
    EXPECT_EQ(rec.imu[i].t_ns, sampleAt(static_cast<int>(i)).t_ns);
    EXPECT_EQ(rec.imu[i].accel_mps2, sampleAt(static_cast<int>(i)).accel_mps2);
  }
  // The transition, and the risk tier's change at record 150 (taken from the records).
  ASSERT_EQ(rec.events.size(), 2U);
  EXPECT_EQ(rec.events[0].kind, "transition");
  EXPECT_EQ(rec.events[0].fields.at("to"), "TRACK");
  EXPECT_EQ(rec.events[1].kind, "risk_tier");
  EXPECT_EQ(rec.events[1].fields.at("tier"), "CAUTION");
  EXPECT_DOUBLE_EQ(rec.events[1].t_s, 1.5);
  ASSERT_EQ(rec.marks.size(), 1U);
  EXPECT_EQ(rec.marks[0].fields.at("label"), "fall");
  EXPECT_DOUBLE_EQ(rec.marks[0].at_s, 1.5);
  EXPECT_EQ(rec.meta("walkerd", "patient_id"), "P01");
  EXPECT_EQ(rec.file.chunks, 3U);                          // a chunk per second of log time
  EXPECT_GT(rec.file.uncompressed_bytes, rec.file.bytes);  // zstd did compress
}

TEST(Mcap, UncompressedChunksReadAlike) {
  test::TempFolder dir("mcap");
  McapWriterOptions none;
  none.compression = "";
  const Recording rec = readRecording(writeRecording(dir.path(), none));
  EXPECT_TRUE(rec.file.complete);
  EXPECT_EQ(rec.cycles, 300U);
  EXPECT_EQ(rec.imu.size(), 1200U);
  McapWriterOptions lz5;
  lz5.compression = "lz5";
  EXPECT_THROW(McapWriter((dir.path() / "x.mcap").string(), lz5), std::invalid_argument);
}

TEST(Mcap, EveryTruncationKeepsTheCompleteChunksBeforeIt) {
  test::TempFolder dir("mcap");
  const std::string full = writeRecording(dir.path());
  const std::vector<std::uint8_t> bytes = bytesOf(full);
  const std::string cut = (dir.path() / "cut.mcap").string();
  std::size_t previous = 0;
  // Every 389th length (a chunk is ~40 kB: many cuts land in each), and the last 64 lengths.
  for (std::size_t n = 8; n < bytes.size(); n += (n + 64 >= bytes.size() ? 1 : 389)) {
    writeBytes(cut, bytes, n);
    const Recording rec = readRecording(cut);
    ASSERT_TRUE(rec.file.problem.has_value()) << n;
    EXPECT_EQ(rec.file.problem->kind, McapProblem::Kind::kTruncated) << n;
    EXPECT_LE(rec.file.problem->offset, n);
    EXPECT_FALSE(rec.file.complete);
    EXPECT_TRUE(rec.schema_errors.empty());
    EXPECT_EQ(rec.cycles % 100, 0U) << "a chunk is read whole or not at all: " << n;
    EXPECT_GE(rec.cycles, previous) << n;  // more file, never fewer records
    previous = rec.cycles;
  }
  EXPECT_EQ(previous, 300U);  // cut inside the summary: every message is there
}

// A power cut can leave a file's last blocks allocated but never written: zeros after the last
// chunk that reached the disk.
TEST(Mcap, ZerosAfterTheLastChunkAreATruncationNotDamage) {
  test::TempFolder dir("mcap");
  std::vector<std::uint8_t> bytes = bytesOf(writeRecording(dir.path()));
  std::size_t at = 8;  // the Data End: everything before it is the data section
  while (bytes[at] != 0x0F) {
    std::uint64_t len = 0;
    for (int i = 0; i < 8; ++i)
      len |= static_cast<std::uint64_t>(bytes[at + 1 + i]) << (8 * i);
    at += 9 + len;
  }
  bytes.resize(at);
  bytes.insert(bytes.end(), 8192, 0);
  const McapFile f = parseMcap(bytes, "power-cut.mcap");
  ASSERT_TRUE(f.problem.has_value());
  EXPECT_EQ(f.problem->kind, McapProblem::Kind::kTruncated);
  EXPECT_EQ(f.problem->offset, at);
  EXPECT_NE(f.problem->what.find("8192 zero bytes"), std::string::npos) << f.problem->what;
  EXPECT_EQ(f.chunks, 3U);
}

TEST(Mcap, EveryDamagedByteOfAChunkIsNamedWithItsOffset) {
  test::TempFolder dir("mcap");
  const std::vector<std::uint8_t> bytes = bytesOf(writeRecording(dir.path()));
  // The first chunk: find its record (opcode 0x06 after the header, schemas and channels).
  McapFile f = readMcap((dir.path() / "run.mcap").string());
  ASSERT_EQ(f.chunks, 3U);
  std::size_t at = 8;
  while (bytes[at] != 0x06) {
    std::uint64_t len = 0;
    for (int i = 0; i < 8; ++i)
      len |= static_cast<std::uint64_t>(bytes[at + 1 + i]) << (8 * i);
    at += 9 + len;
  }
  std::uint64_t len = 0;
  for (int i = 0; i < 8; ++i)
    len |= static_cast<std::uint64_t>(bytes[at + 1 + i]) << (8 * i);
  const std::string bad = (dir.path() / "bad.mcap").string();
  int named = 0;
  // Past the chunk's times (bytes 9..24 of it only place it in time, as the spec has it). A
  // flipped bit that zstd's entropy tables do not use decodes to the same records (their CRC
  // says so): then nothing was damaged, and the messages must be the original ones.
  for (std::size_t i = at + 9 + 16; i < at + 9 + len; i += 23) {
    std::vector<std::uint8_t> b = bytes;
    b[i] ^= 0x5A;
    writeBytes(bad, b, b.size());
    const McapFile got = readMcap(bad);
    if (!got.problem) {
      ASSERT_EQ(got.messages.size(), f.messages.size()) << "byte " << i;
      for (std::size_t m = 0; m < got.messages.size(); ++m)
        ASSERT_EQ(got.messages[m].data, f.messages[m].data) << "byte " << i;
      continue;
    }
    EXPECT_EQ(got.problem->offset, at) << "byte " << i << ": " << got.problem->what;
    EXPECT_TRUE(got.messages.size() < f.messages.size() / 3) << "byte " << i;  // before it only
    ++named;
  }
  EXPECT_GT(named, 400);
}

TEST(Mcap, NotMcapIsRefusedByName) {
  test::TempFolder dir("mcap");
  dir.write("empty.mcap", "");
  dir.write("text.mcap", "t_s,mode\n0,1\n");
  EXPECT_THROW(readMcap((dir.path() / "empty.mcap").string()), McapFormatError);
  try {
    readMcap((dir.path() / "text.mcap").string());
    FAIL();
  } catch (const McapFormatError& e) {
    EXPECT_NE(std::string(e.what()).find("no MCAP magic"), std::string::npos) << e.what();
  }
  EXPECT_THROW(readMcap((dir.path() / "missing.mcap").string()), McapFormatError);
}

TEST(Mcap, AMessageThatDoesNotFitItsSchemaNamesTheChannel) {
  test::TempFolder dir("mcap");
  const std::string path = (dir.path() / "odd.mcap").string();
  {
    McapWriter w(path, {});
    const auto schema = w.addSchema(
        "walker.CycleRecord", "jsonschema",
        R"({"type":"object","properties":{"t_s":{"type":["number","null"]},"mode":{"type":"number"}},"required":["t_s","mode"],"additionalProperties":false})");
    const auto c = w.addChannel(schema, "/walker/cycle", "json");
    w.message(c, 0, R"({"t_s":0,"mode":1})");
    w.message(c, 10'000'000, R"({"t_s":0.01,"mode":"TRACK"})");
    w.message(c, 20'000'000, R"({"t_s":0.02})");
    w.message(c, 30'000'000, R"({"t_s":0.03,"mode":1,"extra":2})");
    w.message(c, 40'000'000, R"(not json)");
    ASSERT_TRUE(w.close());
  }
  const Recording rec = readRecording(path);
  ASSERT_EQ(rec.schema_errors.size(), 4U);
  EXPECT_NE(rec.schema_errors[0].find("channel /walker/cycle: message 1"), std::string::npos)
      << rec.schema_errors[0];
  EXPECT_NE(rec.schema_errors[0].find("'mode' is a string"), std::string::npos);
  EXPECT_NE(rec.schema_errors[1].find("'mode' is missing"), std::string::npos);
  EXPECT_NE(rec.schema_errors[2].find("'extra' is not in the schema"), std::string::npos);
  EXPECT_NE(rec.schema_errors[3].find("not valid JSON"), std::string::npos);
  EXPECT_EQ(rec.cycles, 4U);  // the odd ones with NaN where the value is not a number
  EXPECT_TRUE(std::isnan(rec.value(1, "mode")));
}

// Found by fuzz_mcap (tests/fuzz/corpus/mcap/crash-end-without-footer): a Footer and the closing
// magic without a Data End before them was neither complete nor a problem.
TEST(Mcap, AFooterWithoutItsDataEndIsNamed) {
  std::vector<std::uint8_t> b(std::begin(mcap::kMagic), std::end(mcap::kMagic));
  const std::uint8_t header[] = {0x01, 8, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  b.insert(b.end(), std::begin(header), std::end(header));
  b.push_back(0x02);
  b.push_back(20);
  b.insert(b.end(), 7 + 20, 0);
  b.insert(b.end(), std::begin(mcap::kMagic), std::end(mcap::kMagic));
  const McapFile f = parseMcap(b, "no-end.mcap");
  EXPECT_FALSE(f.complete);
  ASSERT_TRUE(f.problem.has_value());
  EXPECT_EQ(f.problem->what, "a Footer without a Data End before it");
  EXPECT_EQ(f.problem->offset, 25U);
}

// Found by fuzz_mcap (crash-text-a-number): an event whose "text" was a number threw
// nlohmann's type_error out of readRecording.
TEST(Mcap, AFieldOfTheWrongTypeIsAMismatchNotAnException) {
  test::TempFolder dir("mcap");
  const std::string path = (dir.path() / "odd_event.mcap").string();
  {
    McapWriter w(path, {});
    const auto c =
        w.addChannel(w.addSchema("walker.Event", "jsonschema",
                                 R"({"type":"object","properties":{"text":{"type":5}}})"),
                     "/walker/events", "json");
    w.message(c, 0, R"({"t_s":0,"kind":"transition","text":5})");
    ASSERT_TRUE(w.close());
  }
  Recording rec;
  ASSERT_NO_THROW(rec = readRecording(path));
  ASSERT_EQ(rec.events.size(), 1U);
  EXPECT_EQ(rec.events[0].text, "");
}

TEST(Mcap, AFullDiskLosesCountedMessagesAndKeepsTheFileWhole) {
  McapWriterOptions o;
  std::string reported;
  o.on_error = [&](const std::string& m) { reported = m; };
  McapWriter w("/dev/full", o);
  const auto c = w.addChannel(w.addSchema("s", "jsonschema", "{}"), "/t", "json");
  for (int i = 0; i < 10; ++i)
    w.message(c, static_cast<std::uint64_t>(i) * 400'000'000, "{}");
  w.close();
  EXPECT_TRUE(w.failed());
  EXPECT_FALSE(reported.empty());
  EXPECT_EQ(w.messagesWritten(), 0U);
  EXPECT_EQ(w.messagesLost(), 10U);
  EXPECT_EQ(w.lost(c), 10U);
}

// The control socket's thread notes commands and marks while the writer's thread writes (make
// tsan runs this): every note lands, in order, none lost.
TEST(Mcap, NotesFromAnotherThreadWhileWritingAllLand) {
  test::TempFolder dir("mcap");
  const std::string path = (dir.path() / "notes.mcap").string();
  {
    McapTelemetryWriter w(path, {});
    std::atomic<bool> go{false};
    std::thread control([&] {
      while (!go.load())
        std::this_thread::yield();
      for (int i = 0; i < 500; ++i) {
        w.note(RecordingNote::kMark, 0.01 * i,
               R"({"t_s":)" + std::to_string(0.01 * i) + R"(,"at_s":0,"label":"no-fall"})");
        if (i % 50 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
    });
    go.store(true);
    for (int k = 0; k < 1000; ++k) {
      w.write(recordAt(k));
      if (k % 100 == 99) w.flush();
    }
    control.join();
    w.close();
  }
  const Recording rec = readRecording(path);
  EXPECT_TRUE(rec.schema_errors.empty());
  ASSERT_EQ(rec.marks.size(), 500U);
  for (std::size_t i = 0; i < rec.marks.size(); ++i)
    EXPECT_DOUBLE_EQ(rec.marks[i].t_s, 0.01 * static_cast<double>(i));
}

TEST(RecordingFolder, RotatesBySizeAndTimeAndKeepsTheQuota) {
  test::TempFolder dir("recordings");
  RecordingFolderOptions o;
  o.dir = (dir.path() / "rec").string();
  o.max_file_bytes = 1 << 30;
  o.max_file_s = 2.0;         // a file per 2 s of the loop clock
  o.quota_bytes = 3 * 30000;  // ~3 files of this test's size
  std::vector<std::string> warnings;
  o.on_warning = [&](const std::string& w) { warnings.push_back(w); };
  int begun = 0;
  o.metadata = [&] {
    ++begun;
    return std::map<std::string, McapMetadata>{{"walkerd", {{"file", std::to_string(begun)}}}};
  };
  {
    RecordingFolder f(o);
    for (int k = 0; k < 2000; ++k) {             // 20 s at 100 Hz: 10 files
      const msg::ImuSample s = sampleAt(4 * k);  // before its record, as the daemon drains
      f.writeImu({&s, 1});
      f.write(recordAt(k));
      if (k % 100 == 99) f.flush();
    }
    f.close();
    EXPECT_EQ(f.filesBegun(), 10U);
    EXPECT_GT(f.filesRemoved(), 0U);
    EXPECT_EQ(f.filesRemoved(), warnings.size());
    EXPECT_EQ(f.recordsWritten(), 2000U);
    EXPECT_EQ(f.recordsLost(), 0U);
  }
  {  // the first cycle's IMU sample, drained before any record, begins the first file
    RecordingFolderOptions first = o;
    first.dir = (dir.path() / "first").string();
    RecordingFolder f(first);
    const msg::ImuSample s = sampleAt(0);
    f.writeImu({&s, 1});
    f.write(recordAt(0));
    f.close();
    const auto e = *fs::directory_iterator(first.dir);
    EXPECT_EQ(readRecording(e.path().string()).imu.size(), 1U);
  }
  std::uint64_t total = 0;
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(o.dir)) {
    total += e.file_size();
    left.push_back(e.path().string());
  }
  std::sort(left.begin(), left.end());
  EXPECT_LE(total, o.quota_bytes);
  EXPECT_EQ(left.size() + (warnings.size()), 10U);
  ASSERT_FALSE(warnings.empty());
  EXPECT_NE(warnings[0].find("removed the oldest recording"), std::string::npos) << warnings[0];
  // The newest files stay, each a closed recording of its own with its own metadata.
  const Recording last = readRecording(left.back());
  EXPECT_TRUE(last.file.complete);
  EXPECT_EQ(last.cycles, 200U);
  EXPECT_EQ(last.meta("walkerd", "file"), "10");
  // A file begins with a record: the sample drained just before it closed the file before.
  EXPECT_EQ(last.imu.size(), 199U);
}

TEST(RecordingFolder, AFolderThatCannotBeMadeIsNamed) {
  RecordingFolderOptions o;
  o.dir = "/proc/walkerd-recordings";
  try {
    RecordingFolder f(o);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/proc/walkerd-recordings"), std::string::npos);
  }
}

}  // namespace
}  // namespace walker::app
