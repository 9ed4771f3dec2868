// The binary telemetry format (docs/telemetry.md): round trip to the CSV writer's exact bytes, a
// file written by hand from the documented layout, every possible truncation point, every
// single-byte corruption of a block, wrong signature, a version from the future, empty and
// damaged headers, a full disk (RLIMIT_FSIZE and a real tmpfs), and the format chooser.
#include "walker/app/binary_telemetry.hpp"

#include <sched.h>
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "walker/app/csv_telemetry.hpp"
#include "walker/protocol/bytes.hpp"
#include "walker/protocol/crc32.hpp"

namespace walker::app {
namespace {

using Bytes = std::vector<std::uint8_t>;

std::string tempPath(const std::string& name) {
  return ::testing::TempDir() + "/" + name;
}

Bytes readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), {});
}

void writeBytes(const std::string& path, const Bytes& b) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

std::string readText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

/// Records whose numbers exercise the formatting: awkward decimals, signed zero, NaN, ±inf,
/// subnormals, integers stored as doubles.
telemetry::TelemetryRecord recordOf(int i) {
  telemetry::TelemetryRecord r;
  r.t_s = 0.01 * i;
  r.mode = static_cast<std::uint8_t>(i % 5);
  r.measured_pose = Vec3(0.1 + 0.2 * i, -0.0, 1e300 * i);
  r.measured_velocity = Vec3(std::numeric_limits<double>::quiet_NaN(),
                             i % 2 == 0 ? std::numeric_limits<double>::infinity()
                                        : -std::numeric_limits<double>::infinity(),
                             std::numeric_limits<double>::denorm_min() * i);
  r.force_command = Vec4(i, -i, 1.0 / 3.0, 60.0);
  r.fall_probability = 1.0 / (1 + i);
  return r;
}

/// Writes `n` records in blocks of `block` to `path`; returns the CSV of the same records.
std::string writeBoth(const std::string& path, int n, std::size_t block) {
  const std::string csv_path = path + ".csv";
  {
    TelemetryFileOptions o;
    o.block_records = block;
    BinaryTelemetryWriter bin(path, o);
    CsvTelemetryWriter csv(csv_path);
    for (int i = 0; i < n; ++i) {
      bin.write(recordOf(i));
      csv.write(recordOf(i));
    }
    bin.close();
    csv.close();
    EXPECT_EQ(bin.recordsWritten(), static_cast<std::uint64_t>(n));
    EXPECT_EQ(bin.recordsLost(), 0u);
  }
  return readText(csv_path);
}

struct Converted {
  std::string csv;
  TelemetryReadReport report;
};

Converted convert(const std::string& path) {
  BinaryTelemetryReader reader(path);
  std::ostringstream out;
  Converted c;
  c.report = convertTelemetryToCsv(reader, out);
  c.csv = out.str();
  return c;
}

std::string formatError(const std::string& path) {
  try {
    BinaryTelemetryReader reader(path);
  } catch (const TelemetryFormatError& e) {
    return e.what();
  }
  return "<accepted>";
}

std::size_t headerBytes(const Bytes& file) {
  return protocol::getU32(file, 12);
}
std::size_t blockBytes(std::size_t records) {
  return 16 + 8 * records * telemetryFieldNames().size() + 4;
}

TEST(BinaryTelemetry, ConvertsToExactlyTheBytesTheCsvWriterWrites) {
  const std::string path = tempPath("roundtrip.wtl");
  const std::string csv = writeBoth(path, 40, 7);  // 5 full blocks and a short one of 5
  const Converted c = convert(path);
  EXPECT_EQ(c.csv, csv);
  EXPECT_TRUE(c.report.damage.empty());
  EXPECT_EQ(c.report.records, 40u);
  EXPECT_EQ(c.report.blocks, 6u);
  EXPECT_EQ(c.report.version, 1u);
  EXPECT_EQ(c.report.fields, telemetryFieldNames().size());
  const Bytes file = readBytes(path);
  EXPECT_EQ(file.size(), headerBytes(file) + 5 * blockBytes(7) + blockBytes(5));
}

TEST(BinaryTelemetry, AnEmptyRunIsAHeaderAndConvertsToTheHeaderLine) {
  const std::string path = tempPath("norecords.wtl");
  const std::string csv = writeBoth(path, 0, 10);
  const Converted c = convert(path);
  EXPECT_EQ(c.csv, csv);
  EXPECT_EQ(c.csv, telemetryCsvHeader() + "\n");
  EXPECT_EQ(c.report.records, 0u);
}

/// A file written from docs/telemetry.md alone, with a field list this build never had.
Bytes handWritten(const std::vector<std::string>& names,
                  const std::vector<std::vector<double>>& blocks, std::uint32_t version = 1) {
  Bytes h = {0x89, 'W', 'T', 'L', '\r', '\n', 0x1A, '\n'};
  const auto u32 = [](Bytes& b, std::uint32_t v) {
    b.resize(b.size() + 4);
    protocol::putU32(b, b.size() - 4, v);
  };
  u32(h, version);
  u32(h, 0);
  u32(h, static_cast<std::uint32_t>(names.size()));
  u32(h, 2);
  for (const auto& n : names) {
    h.resize(h.size() + 2);
    protocol::putU16(h, h.size() - 2, static_cast<std::uint16_t>(n.size()));
    h.insert(h.end(), n.begin(), n.end());
  }
  protocol::putU32(h, 12, static_cast<std::uint32_t>(h.size() + 4));
  u32(h, protocol::crc32(h));
  std::uint64_t first = 0;
  for (const auto& values : blocks) {
    Bytes b = {'W', 'T', 'L', 'B'};
    const auto records = values.size() / names.size();
    u32(b, static_cast<std::uint32_t>(records));
    b.resize(b.size() + 8);
    protocol::putU64(b, 8, first);
    for (const double v : values) {
      b.resize(b.size() + 8);
      protocol::putF64(b, b.size() - 8, v);
    }
    u32(b, protocol::crc32(b));
    h.insert(h.end(), b.begin(), b.end());
    first += records;
  }
  return h;
}

TEST(BinaryTelemetry, AFileWrittenFromTheDocumentationAloneIsReadWithItsOwnFields) {
  const std::string path = tempPath("by_hand.wtl");
  writeBytes(path, handWritten({"time", "speed", "alarm"},
                               {{0.0, 1.5, 0.0, 0.5, 1.25, 1.0}, {1.0, 0.75, 1.0}}));
  const Converted c = convert(path);
  EXPECT_EQ(c.csv, "time,speed,alarm\n0,1.5,0\n0.5,1.25,1\n1,0.75,1\n");
  EXPECT_TRUE(c.report.damage.empty());
  EXPECT_EQ(c.report.records, 3u);
}

TEST(BinaryTelemetry, EveryTruncationPointKeepsTheCompleteBlocksAndNeverMisreads) {
  const std::string path = tempPath("truncate_me.wtl");
  writeBoth(path, 6, 2);  // 3 blocks of 2
  const Bytes full = readBytes(path);
  const std::size_t header = headerBytes(full);
  const std::size_t block = blockBytes(2);
  ASSERT_EQ(full.size(), header + 3 * block);
  // The CSV of the first 0, 1, 2, 3 blocks: all a cut file may yield.
  std::vector<std::string> expected(1, telemetryCsvHeader() + "\n");
  for (int b = 0; b < 3; ++b)
    expected.push_back(expected.back() + telemetryCsvRow(recordOf(2 * b)) + "\n" +
                       telemetryCsvRow(recordOf(2 * b + 1)) + "\n");
  const std::string cut_path = tempPath("truncated.wtl");
  for (std::size_t size = header; size <= full.size(); ++size) {
    writeBytes(cut_path, Bytes(full.begin(), full.begin() + static_cast<long>(size)));
    const std::size_t complete = (size - header) / block;
    const Converted c = convert(cut_path);
    ASSERT_EQ(c.report.records, 2 * complete) << "cut at " << size;
    ASSERT_FALSE(c.report.corrupt()) << "cut at " << size << ": " << c.report.describe("f");
    ASSERT_EQ(c.report.truncated(), (size - header) % block != 0) << "cut at " << size;
    ASSERT_EQ(c.csv, expected[complete]) << "cut at " << size;  // exactly the first rows
  }
  writeBytes(cut_path, Bytes(full.begin(), full.end() - 100));
  const std::string text = convert(cut_path).report.describe("run.wtl");
  EXPECT_NE(text.find("run.wtl: 4 records"), std::string::npos) << text;
  EXPECT_NE(text.find("run.wtl: truncated: an unfinished last block ignored at byte " +
                      std::to_string(header + 2 * block)),
            std::string::npos)
      << text;
}

TEST(BinaryTelemetry, EverySingleByteCorruptionOfABlockCostsThatBlockAlone) {
  const std::string path = tempPath("corrupt_me.wtl");
  writeBoth(path, 8, 2);  // 4 blocks of 2
  const Bytes good = readBytes(path);
  const std::size_t header = headerBytes(good);
  const std::size_t block = blockBytes(2);
  std::string expected = telemetryCsvHeader() + "\n";
  for (int i = 0; i < 8; ++i)
    if (i < 2 || i >= 4) expected += telemetryCsvRow(recordOf(i)) + "\n";
  const std::string bad_path = tempPath("corrupted.wtl");
  for (std::size_t at = header + block; at < header + 2 * block; ++at) {  // the second block
    Bytes bad = good;
    bad[at] ^= 0x5A;
    writeBytes(bad_path, bad);
    const Converted c = convert(bad_path);
    ASSERT_EQ(c.csv, expected) << "byte " << at;
    ASSERT_EQ(c.report.damage.size(), 1u) << "byte " << at;
    const TelemetryDamage& d = c.report.damage[0];
    ASSERT_EQ(d.kind, TelemetryDamage::Kind::kCorrupt);
    ASSERT_EQ(d.offset, header + block);
    ASSERT_EQ(d.bytes, block);
    ASSERT_EQ(d.records_lost, std::optional<std::uint64_t>(2)) << "byte " << at;
  }
  Bytes bad = good;
  bad[header + block + 100] ^= 1;
  writeBytes(bad_path, bad);
  const std::string text = convert(bad_path).report.describe("run.wtl");
  EXPECT_NE(text.find("run.wtl: corrupt: skipped at byte " + std::to_string(header + block) + " (" +
                      std::to_string(block) + " bytes): CRC mismatch; 2 records lost"),
            std::string::npos)
      << text;
}

TEST(BinaryTelemetry, DamageInTheLastBlockIsCorruptionNotTruncation) {
  const std::string path = tempPath("last_block.wtl");
  writeBoth(path, 10, 5);
  Bytes bad = readBytes(path);
  bad[bad.size() - 10] ^= 0xFF;
  writeBytes(path, bad);
  const Converted c = convert(path);
  EXPECT_EQ(c.report.records, 5u);
  EXPECT_TRUE(c.report.corrupt());
  EXPECT_FALSE(c.report.truncated());
  EXPECT_FALSE(c.report.damage[0].records_lost.has_value());  // nothing intact after it
}

TEST(BinaryTelemetry, FilesThatAreNotTelemetryAreRefusedWithTheReason) {
  const std::string csv_path = tempPath("not_binary.csv");
  writeBoth(tempPath("as_csv.wtl"), 3, 10);
  std::filesystem::copy_file(tempPath("as_csv.wtl.csv"), csv_path,
                             std::filesystem::copy_options::overwrite_existing);
  EXPECT_EQ(formatError(csv_path),
            csv_path + ": not a walker telemetry file (no .wtl signature at its start)");

  const std::string empty = tempPath("empty.wtl");
  writeBytes(empty, {});
  EXPECT_EQ(formatError(empty), empty + ": empty file: not walker telemetry (no header)");

  const std::string future = tempPath("future.wtl");
  writeBytes(future, handWritten({"a"}, {{1.0}}, 7));
  EXPECT_EQ(formatError(future), future +
                                     ": format version 7 is newer than this reader "
                                     "understands (1): use the walkerctl of the walkerd "
                                     "that wrote it");

  const Bytes good = readBytes(tempPath("as_csv.wtl"));
  const std::string short_header = tempPath("short_header.wtl");
  writeBytes(short_header, Bytes(good.begin(), good.begin() + 20));
  EXPECT_EQ(formatError(short_header),
            short_header + ": truncated header: 20 bytes, a header needs more");
  writeBytes(short_header, Bytes(good.begin(), good.begin() + 100));
  EXPECT_NE(formatError(short_header).find("truncated header: 100 bytes, the header alone has"),
            std::string::npos);

  Bytes damaged = good;
  damaged[40] ^= 0x20;  // a letter of a field name
  const std::string bad_header = tempPath("bad_header.wtl");
  writeBytes(bad_header, damaged);
  EXPECT_EQ(formatError(bad_header),
            bad_header + ": damaged header: CRC mismatch (the field list cannot be trusted)");

  EXPECT_THROW(BinaryTelemetryReader("/nonexistent/run.wtl"), std::runtime_error);
}

TEST(BinaryTelemetry, AFlushedFileIsReadableWhileTheWriterStillRuns) {
  const std::string path = tempPath("live.wtl");
  TelemetryFileOptions o;
  o.block_records = 100;
  BinaryTelemetryWriter w(path, o);
  for (int i = 0; i < 7; ++i)
    w.write(recordOf(i));
  EXPECT_EQ(convert(path).report.records, 0u);  // the header is there from the start
  w.flush();                                    // a short block of 7
  EXPECT_EQ(convert(path).report.records, 7u);
  w.write(recordOf(7));
  w.flush();
  const Converted c = convert(path);
  EXPECT_EQ(c.report.records, 8u);
  EXPECT_TRUE(c.report.damage.empty());
  w.close();
}

/// Runs `body` in a forked child and returns what it wrote to its pipe.
std::string inChild(const std::function<std::string()>& body) {
  int fds[2];
  if (pipe(fds) != 0) return "pipe failed";
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    const std::string out = body();
    const ssize_t n = write(fds[1], out.data(), out.size());
    _exit(n == static_cast<ssize_t>(out.size()) ? 0 : 1);
  }
  close(fds[1]);
  std::string text;
  char buf[4096];
  ssize_t n = 0;
  while ((n = read(fds[0], buf, sizeof buf)) > 0)
    text.append(buf, static_cast<std::size_t>(n));
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  return text;
}

/// Writes `n` records through `writer`, then closes it; reports what the writer said.
std::string floodAndClose(TelemetryFileWriter& writer, const int& reports, int n = 100) {
  for (int i = 0; i < n; ++i)
    writer.write(recordOf(i));
  std::string closed = "close did not throw";
  try {
    writer.close();
  } catch (const std::runtime_error& e) {
    closed = e.what();
  }
  return "reports=" + std::to_string(reports) +
         "\nwritten=" + std::to_string(writer.recordsWritten()) +
         "\nlost=" + std::to_string(writer.recordsLost()) + "\nerror=" + writer.error() +
         "\nclose=" + closed + "\n";
}

TEST(BinaryTelemetry, AFileSizeLimitStopsTheWriterOnceAndKeepsWhatItWroteReadable) {
  const std::string path = tempPath("fsize.wtl");
  const std::string result = inChild([&] {
    std::signal(SIGXFSZ, SIG_IGN);  // as walkerd does: EFBIG instead of death
    const std::size_t limit = 8192 + 2 * blockBytes(10) + blockBytes(10) / 2;
    const rlimit fsize{limit, limit};
    setrlimit(RLIMIT_FSIZE, &fsize);
    int reports = 0;
    TelemetryFileOptions o;
    o.block_records = 10;
    o.on_error = [&reports](const std::string&) { ++reports; };
    BinaryTelemetryWriter w(path, o);
    return floodAndClose(w, reports);
  });
  const Bytes file = readBytes(path);
  ASSERT_GE(file.size(), 28u);
  const std::size_t h = headerBytes(file);
  ASSERT_LE(h, 8192u);
  // Blocks that fit below the limit: written whole; the torn one cut off again.
  const std::size_t limit = 8192 + 2 * blockBytes(10) + blockBytes(10) / 2;
  const std::size_t blocks = (limit - h) / blockBytes(10);
  EXPECT_EQ(file.size(), h + blocks * blockBytes(10));
  EXPECT_NE(result.find("reports=1\n"), std::string::npos) << result;
  EXPECT_NE(result.find("written=" + std::to_string(10 * blocks) + "\n"), std::string::npos)
      << result;
  EXPECT_NE(result.find("lost=" + std::to_string(100 - 10 * blocks) + "\n"), std::string::npos)
      << result;
  EXPECT_NE(result.find("File too large; writing stopped, what is in the file stays readable"),
            std::string::npos)
      << result;
  EXPECT_NE(result.find("close=" + path + ": " + std::to_string(100 - 10 * blocks) +
                        " telemetry records could not be written"),
            std::string::npos)
      << result;
  const Converted c = convert(path);
  EXPECT_TRUE(c.report.damage.empty()) << c.report.describe(path);
  EXPECT_EQ(c.report.records, 10 * blocks);
}

TEST(BinaryTelemetry, TheCsvWriterEndsOnACompleteRowWhenTheFileSizeLimitHits) {
  const std::string path = tempPath("fsize.csv");
  const std::string result = inChild([&] {
    std::signal(SIGXFSZ, SIG_IGN);
    const rlimit fsize{200000, 200000};  // a few of the writer's 64 KiB chunks of rows
    setrlimit(RLIMIT_FSIZE, &fsize);
    int reports = 0;
    TelemetryFileOptions o;
    o.on_error = [&reports](const std::string&) { ++reports; };
    CsvTelemetryWriter w(path, o);
    return floodAndClose(w, reports, 2000);
  });
  const auto number = [&](const std::string& key) {
    const auto at = result.find(key + "=");
    return at == std::string::npos ? -1L : std::atol(result.c_str() + at + key.size() + 1);
  };
  const std::string text = readText(path);
  ASSERT_FALSE(text.empty());
  EXPECT_LE(text.size(), 200000u);
  EXPECT_EQ(text.back(), '\n');  // never half a row
  const long rows = static_cast<long>(std::count(text.begin(), text.end(), '\n')) - 1;
  EXPECT_GT(rows, 0);
  EXPECT_EQ(rows, number("written")) << result;
  EXPECT_EQ(number("written") + number("lost"), 2000) << result;
  EXPECT_EQ(number("reports"), 1) << result;
  std::string expected = telemetryCsvHeader() + "\n";
  for (long i = 0; i < rows; ++i)
    expected += telemetryCsvRow(recordOf(static_cast<int>(i))) + "\n";
  EXPECT_EQ(text, expected);
}

TEST(BinaryTelemetry, ARealFullTmpfsStopsTheWriterOnceAndKeepsWhatItWroteReadable) {
  const std::string result = inChild([] {
    const std::string dir = tempPath("tiny_tmpfs");
    std::filesystem::create_directories(dir);
    if (unshare(CLONE_NEWNS) != 0 ||
        mount(nullptr, "/", nullptr, MS_REC | MS_PRIVATE, nullptr) != 0 ||
        mount("tmpfs", dir.c_str(), "tmpfs", 0, "size=64k") != 0)
      return std::string("skip=cannot mount a private tmpfs here: ") + std::strerror(errno) + "\n";
    const std::string path = dir + "/run.wtl";
    int reports = 0;
    TelemetryFileOptions o;
    o.block_records = 10;
    o.on_error = [&reports](const std::string&) { ++reports; };
    std::string out;
    {
      BinaryTelemetryWriter w(path, o);
      for (int i = 0; i < 1000; ++i)
        w.write(recordOf(i));
      w.flush();
      out = "reports=" + std::to_string(reports) +
            "\nwritten=" + std::to_string(w.recordsWritten()) +
            "\nlost=" + std::to_string(w.recordsLost()) + "\nerror=" + w.error() + "\n";
      try {
        w.close();
      } catch (const std::runtime_error&) {
      }
    }
    const Converted c = convert(path);
    return out + "read=" + std::to_string(c.report.records) +
           "\nclean=" + std::to_string(c.report.damage.empty()) + "\n";
  });
  if (result.rfind("skip=", 0) == 0) GTEST_SKIP() << result;
  EXPECT_NE(result.find("reports=1\n"), std::string::npos) << result;
  EXPECT_NE(result.find("No space left on device"), std::string::npos) << result;
  EXPECT_NE(result.find("clean=1\n"), std::string::npos) << result;
  const auto number = [&](const std::string& key) {
    const auto at = result.find(key + "=");
    return at == std::string::npos ? -1L : std::atol(result.c_str() + at + key.size() + 1);
  };
  EXPECT_GT(number("written"), 0);
  EXPECT_EQ(number("written") + number("lost"), 1000);
  EXPECT_EQ(number("read"), number("written"));
}

TEST(BinaryTelemetry, TheFileNamePicksTheFormat) {
  for (const std::string name : {"a.csv", "b.CSV"}) {
    auto w = openTelemetryFile(tempPath(name));
    w->write(recordOf(1));
    w->close();
    EXPECT_EQ(readText(tempPath(name)).rfind("t_s,mode,", 0), 0u) << name;
  }
  for (const std::string name : {"c.wtl", "d", "e.csv.wtl"}) {
    auto w = openTelemetryFile(tempPath(name));
    w->write(recordOf(1));
    w->close();
    const Bytes b = readBytes(tempPath(name));
    ASSERT_GE(b.size(), 8u);
    EXPECT_EQ(std::memcmp(b.data(), wtl::kSignature, 8), 0) << name;
  }
  TelemetryFileOptions zero;
  zero.block_records = 0;
  EXPECT_THROW(openTelemetryFile(tempPath("z.wtl"), zero), std::invalid_argument);
  EXPECT_THROW(openTelemetryFile("/nonexistent/dir/run.wtl"), std::runtime_error);
}

}  // namespace
}  // namespace walker::app
