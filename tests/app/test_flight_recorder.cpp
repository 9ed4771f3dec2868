// The flight recorder (issue 22): the ring survives the process that wrote it, keeps the last
// records in order across the wrap-around, its disk copy holds what was persisted, a new start
// keeps the run before, a torn slot is recognised, and the loop's record() allocates nothing.
#include "walker/app/flight_recorder.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <fstream>

#include "alloc_counter.hpp"
#include "temp_folder.hpp"

namespace walker::app {
namespace {

telemetry::TelemetryRecord recordAt(int k) {
  telemetry::TelemetryRecord r;
  r.t_s = 0.01 * k;
  r.mode = static_cast<std::uint8_t>(k % 5);
  r.fall_probability = 1.0 / (k + 1);
  r.force_command = Vec4(k, -k, 0.5 * k, 1.0);
  return r;
}

std::size_t column(const FlightRecording& rec, const std::string& name) {
  for (std::size_t i = 0; i < rec.names.size(); ++i)
    if (rec.names[i] == name) return i;
  ADD_FAILURE() << name;
  return 0;
}

double valueOf(const FlightRecording& rec, std::size_t row, const std::string& name) {
  return rec.values[row * rec.names.size() + column(rec, name)];
}

TEST(FlightRecorder, KeepsTheLastRecordsInOrderAcrossTheWrapAround) {
  test::TempFolder dir("flight");
  const std::string path = dir.path().string() + "/flight.wfr";
  {
    FlightRecorder r(path, 100);
    for (int k = 0; k < 250; ++k)
      r.record(recordAt(k));
    EXPECT_EQ(r.recorded(), 250u);
  }
  ASSERT_TRUE(isFlightRecorderFile(path));
  const FlightRecording rec = readFlightRecorder(path);
  ASSERT_EQ(rec.records, 100u);
  EXPECT_EQ(rec.first_sequence, 151u);
  EXPECT_EQ(rec.last_sequence, 250u);
  EXPECT_EQ(rec.torn_slots, 0u);
  for (std::size_t i = 0; i < rec.records; ++i)
    EXPECT_DOUBLE_EQ(valueOf(rec, i, "t_s"), 0.01 * static_cast<double>(150 + i));
  EXPECT_DOUBLE_EQ(valueOf(rec, 99, "fall_probability"), 1.0 / 250.0);
}

TEST(FlightRecorder, WhatAKilledProcessWroteIsAllThere) {
  test::TempFolder dir("flight");
  const std::string path = dir.path().string() + "/flight.wfr";
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    FlightRecorder r(path, 1000);
    for (int k = 0; k < 537; ++k)
      r.record(recordAt(k));
    ::raise(SIGKILL);  // no destructor, no msync, no flush: as `kill -9`
    ::_exit(0);
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
  const FlightRecording rec = readFlightRecorder(path);
  EXPECT_EQ(rec.records, 537u);
  EXPECT_EQ(rec.empty_slots, 1000u - 537u);
  EXPECT_DOUBLE_EQ(valueOf(rec, 536, "t_s"), 5.36);
}

TEST(FlightRecorder, TheDiskCopyHoldsWhatWasPersistedAndANewStartKeepsThePreviousRun) {
  test::TempFolder dir("flight");
  const std::string ring = dir.path().string() + "/flight.wfr";
  const std::string copy = dir.path().string() + "/disk.wfr";
  {
    FlightRecorder r(ring, 100, copy);
    for (int k = 0; k < 40; ++k)
      r.record(recordAt(k));
    ASSERT_EQ(r.persist(), "");
    for (int k = 40; k < 60; ++k)  // after the last copy: what a power cut would lose
      r.record(recordAt(k));
    // What the disk holds is the copy as persist() left it: 40 records, not 60.
    const FlightRecording on_disk = readFlightRecorder(copy);
    EXPECT_EQ(on_disk.records, 40u);
    EXPECT_EQ(on_disk.last_sequence, 40u);
    EXPECT_EQ(readFlightRecorder(ring).records, 60u);
  }
  // The next start: the run before is kept as .previous, ring and copy, whole.
  FlightRecorder next(ring, 100, copy);
  EXPECT_EQ(readFlightRecorder(ring + ".previous").records, 60u);
  EXPECT_EQ(readFlightRecorder(copy + ".previous").records, 60u);  // the destructor persisted
  EXPECT_EQ(readFlightRecorder(ring).records, 0u);
}

TEST(FlightRecorder, EachCopyWritesOnlyTheNewSlotsAcrossTheWrapAround) {
  test::TempFolder dir("flight");
  const std::string copy = dir.path().string() + "/disk.wfr";
  FlightRecorder r(dir.path().string() + "/flight.wfr", 10, copy);
  ASSERT_EQ(r.persist(), "");  // the header and the empty ring
  for (int k = 0; k < 25; ++k)
    r.record(recordAt(k));
  ASSERT_EQ(r.persist(), "");  // more than the ring: all of it
  FlightRecording c = readFlightRecorder(copy);
  EXPECT_EQ(c.records, 10u);
  EXPECT_EQ(c.first_sequence, 16u);
  for (int k = 25; k < 33; ++k)  // 8 more: slots 5..9 and 0..2, two runs
    r.record(recordAt(k));
  ASSERT_EQ(r.persist(), "");
  c = readFlightRecorder(copy);
  EXPECT_EQ(c.records, 10u);
  EXPECT_EQ(c.first_sequence, 24u);
  EXPECT_EQ(c.last_sequence, 33u);
  EXPECT_DOUBLE_EQ(valueOf(c, 9, "t_s"), 0.32);
}

TEST(FlightRecorder, ATornSlotIsSkippedAndCountedNeverMisread) {
  test::TempFolder dir("flight");
  const std::string path = dir.path().string() + "/flight.wfr";
  {
    FlightRecorder r(path, 10);
    for (int k = 0; k < 10; ++k)
      r.record(recordAt(k));
  }
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(wfr::kHeaderBytes + 20));  // inside slot 0's values
    f.put('\x5a');
  }
  const FlightRecording rec = readFlightRecorder(path);
  EXPECT_EQ(rec.records, 9u);
  EXPECT_EQ(rec.torn_slots, 1u);
  EXPECT_EQ(rec.first_sequence, 2u);
}

TEST(FlightRecorder, RecordingAllocatesNothing) {
  test::TempFolder dir("flight");
  FlightRecorder r(dir.path().string() + "/flight.wfr", 64);
  const telemetry::TelemetryRecord rec = recordAt(3);
  test::AllocationCounter counter;
  for (int k = 0; k < 1000; ++k)
    r.record(rec);
  EXPECT_EQ(counter.count(), 0u);
}

TEST(FlightRecorder, AFileThatIsNoRecorderIsRefusedNamingIt) {
  test::TempFolder dir("flight");
  const std::string path = dir.path().string() + "/other.wfr";
  std::ofstream(path) << "t_s,mode\n0,1\n";
  EXPECT_FALSE(isFlightRecorderFile(path));
  try {
    readFlightRecorder(path);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": not a flight-recorder file"), std::string::npos);
  }
  EXPECT_THROW(FlightRecorder(dir.path().string() + "/no/such/folder/f.wfr", 10),
               std::runtime_error);
}

}  // namespace
}  // namespace walker::app
