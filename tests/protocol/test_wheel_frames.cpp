// Wheel-bus frames: hand-computed bytes, and every signal checked against config/walker.dbc
// read by a small DBC reader here (an independent reader, canmatrix, is run by tests/cli).
#include "walker/protocol/wheel_frames.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "walker/util/rng.hpp"

namespace walker::protocol {
namespace {

struct DbcSignal {
  int start = 0;
  int length = 0;
  bool little_endian = true;
  bool is_signed = false;
  double factor = 1.0;
  double offset = 0.0;
  double min = 0.0;  // the DBC's [min|max]
  double max = 0.0;
};
struct DbcMessage {
  std::uint32_t id = 0;
  int dlc = 0;
  std::map<std::string, DbcSignal> signals;
};

/// BO_ and SG_ lines of a DBC file (sscanf, not <regex>: GCC 12's <regex> trips its own
/// -Wmaybe-uninitialized in the sanitizer build).
std::map<std::string, DbcMessage> readDbc() {
  std::ifstream in(std::string(WALKER_SOURCE_DIR) + "/config/walker.dbc");
  EXPECT_TRUE(in.good());
  std::map<std::string, DbcMessage> out;
  std::string line;
  std::string current;
  while (std::getline(in, line)) {
    char name[64] = {};
    unsigned id = 0;
    int dlc = 0;
    int start = 0;
    int length = 0;
    char order = 0;
    char sign = 0;
    double factor = 0;
    double offset = 0;
    double min = 0;
    double max = 0;
    if (std::sscanf(line.c_str(), "BO_ %u %63[^:]: %d", &id, name, &dlc) == 3) {
      current = name;
      out[current] = {id, dlc, {}};
    } else if (std::sscanf(line.c_str(), " SG_ %63s : %d|%d@%c%c (%lf,%lf) [%lf|%lf]", name, &start,
                           &length, &order, &sign, &factor, &offset, &min, &max) == 9) {
      out[current].signals[name] = {start,  length, order == '1', sign == '-',
                                    factor, offset, min,          max};
    }
  }
  return out;
}

/// The physical value of a little-endian signal, by the DBC's definition.
double physical(const CanFrame& f, const DbcSignal& s) {
  EXPECT_TRUE(s.little_endian);
  std::uint64_t raw = 0;
  for (int i = 0; i < 8; ++i)
    raw |= static_cast<std::uint64_t>(f.data[static_cast<std::size_t>(i)]) << (8 * i);
  std::uint64_t v = (raw >> s.start) & ((1ULL << s.length) - 1);
  double value = static_cast<double>(v);
  if (s.is_signed && (v >> (s.length - 1)) != 0) value -= static_cast<double>(1ULL << s.length);
  return value * s.factor + s.offset;
}

class WheelFramesVsDbc : public ::testing::Test {
 protected:
  std::map<std::string, DbcMessage> dbc = readDbc();
  const DbcMessage& msg(const std::string& name) {
    EXPECT_EQ(dbc.count(name), 1u) << name << " missing from walker.dbc";
    return dbc[name];
  }
};

TEST_F(WheelFramesVsDbc, TheDbcHasExactlyTheFiveMessagesWithTheirIdsAndLengths) {
  EXPECT_EQ(dbc.size(), 5u);
  EXPECT_EQ(msg("DriveFault").id, kDriveFaultId);
  EXPECT_EQ(msg("WheelCommand").id, kWheelCommandId);
  EXPECT_EQ(msg("Heartbeat").id, kHeartbeatId);
  EXPECT_EQ(msg("DriveFeedback").id, kDriveFeedbackId);
  EXPECT_EQ(msg("DriveStatus").id, kDriveStatusId);
  CanFrame f;
  encode(WheelCommandFrame{}, f);
  EXPECT_EQ(f.dlc, msg("WheelCommand").dlc);
  encode(HeartbeatFrame{}, f);
  EXPECT_EQ(f.dlc, msg("Heartbeat").dlc);
  encode(DriveFeedbackFrame{}, f);
  EXPECT_EQ(f.dlc, msg("DriveFeedback").dlc);
  encode(DriveStatusFrame{}, f);
  EXPECT_EQ(f.dlc, msg("DriveStatus").dlc);
  encode(DriveFaultFrame{1, 0}, f);
  EXPECT_EQ(f.dlc, msg("DriveFault").dlc);
}

TEST_F(WheelFramesVsDbc, WheelCommandSignalsDecodeToTheEncodedForces) {
  util::Rng rng(1);
  const DbcMessage& m = msg("WheelCommand");
  for (int i = 0; i < 500; ++i) {
    const Vec4 force(rng.uniform(-300, 300), rng.uniform(-300, 300), rng.uniform(-60, 60),
                     rng.uniform(-1, 1));
    CanFrame f;
    ASSERT_EQ(encode(WheelCommandFrame{force}, f), FrameError::kOk);
    for (int k = 0; k < 4; ++k)
      ASSERT_NEAR(physical(f, m.signals.at("Force" + std::to_string(k + 1))), force[k], 0.005);
    WheelCommandFrame back;
    ASSERT_EQ(decode(f, back), FrameError::kOk);
    for (int k = 0; k < 4; ++k)
      ASSERT_NEAR(back.force_n[k], physical(f, m.signals.at("Force" + std::to_string(k + 1))),
                  1e-12);
  }
}

TEST_F(WheelFramesVsDbc, FeedbackStatusHeartbeatAndFaultSignalsMatch) {
  CanFrame f;
  const Vec4 speed(0.25, -0.5, 1.234, -32.0);
  encode(DriveFeedbackFrame{speed}, f);
  for (int k = 0; k < 4; ++k)
    EXPECT_NEAR(physical(f, msg("DriveFeedback").signals.at("WheelSpeed" + std::to_string(k + 1))),
                speed[k], 0.0005);

  encode(HeartbeatFrame{201, 2, true}, f);
  const auto& hb = msg("Heartbeat").signals;
  EXPECT_EQ(physical(f, hb.at("Counter")), 201);
  EXPECT_EQ(physical(f, hb.at("Mode")), 2);
  EXPECT_EQ(physical(f, hb.at("Enable")), 1);

  encode(DriveStatusFrame{7, DriveState::kFault, kFaultEncoder | kFaultCommandTimeout, 0x5}, f);
  const auto& st = msg("DriveStatus").signals;
  EXPECT_EQ(physical(f, st.at("Counter")), 7);
  EXPECT_EQ(physical(f, st.at("State")), 2);
  EXPECT_EQ(physical(f, st.at("Overcurrent")), 0);
  EXPECT_EQ(physical(f, st.at("EncoderFault")), 1);
  EXPECT_EQ(physical(f, st.at("CommandTimeout")), 1);
  EXPECT_EQ(physical(f, st.at("FaultWheels")), 5);

  encode(DriveFaultFrame{3, kFaultOvertemperature}, f);
  const auto& df = msg("DriveFault").signals;
  EXPECT_EQ(physical(f, df.at("FaultWheel")), 3);
  EXPECT_EQ(physical(f, df.at("Overtemperature")), 1);
  EXPECT_EQ(physical(f, df.at("Undervoltage")), 0);
}

TEST(WheelFrames, HandComputedCommandBytes) {
  // 10 N = 1000 = 0x03E8, −10 N = −1000 = 0xFC18, 0, 327.67 N = 0x7FFF; little-endian.
  CanFrame f;
  ASSERT_EQ(encode(WheelCommandFrame{Vec4(10, -10, 0, 327.67)}, f), FrameError::kOk);
  EXPECT_EQ(f.id, 0x100u);
  EXPECT_FALSE(f.extended);
  const std::array<std::uint8_t, 8> expected = {0xE8, 0x03, 0x18, 0xFC, 0, 0, 0xFF, 0x7F};
  EXPECT_EQ(f.data, expected);
}

TEST(WheelFrames, ForcesSaturateSymmetricallyAtPlusMinus32767AndNonFiniteIsRefused) {
  // docs/protocols.md: ±327.67 N. −32768 counts would make the negative limit the larger one.
  CanFrame f;
  bool saturated = false;
  ASSERT_EQ(encode(WheelCommandFrame{Vec4(1000, -1000, 1, -327.68)}, f, &saturated),
            FrameError::kOk);
  EXPECT_TRUE(saturated);
  WheelCommandFrame back;
  decode(f, back);
  EXPECT_NEAR(back.force_n[0], 327.67, 1e-9);
  EXPECT_NEAR(back.force_n[1], -327.67, 1e-9);
  EXPECT_NEAR(back.force_n[3], -327.67, 1e-9);
  encode(WheelCommandFrame{Vec4(0, 0, 0, -327.67)}, f, &saturated);
  EXPECT_TRUE(saturated);  // at the limit is saturated: the drive cannot be asked for more
  encode(WheelCommandFrame{Vec4(0, 0, 0, -327.66)}, f, &saturated);
  EXPECT_FALSE(saturated);
  // Another maker's encoder may send −32768 (the DBC's −327.68): decoded, not refused.
  f.data[0] = 0x00;
  f.data[1] = 0x80;
  ASSERT_EQ(decode(f, back), FrameError::kOk);
  EXPECT_NEAR(back.force_n[0], -327.68, 1e-9);
  encode(WheelCommandFrame{Vec4(1, 2, 3, 4)}, f, &saturated);
  EXPECT_FALSE(saturated);
  EXPECT_EQ(encode(WheelCommandFrame{Vec4(0, NAN, 0, 0)}, f), FrameError::kNonFinite);
  EXPECT_EQ(encode(DriveFeedbackFrame{Vec4(0, 0, INFINITY, 0)}, f), FrameError::kNonFinite);
}

TEST(WheelFrames, DecodingRefusesWrongIdsLengthsAndValues) {
  CanFrame f;
  encode(DriveStatusFrame{1, DriveState::kEnabled, 0, 0}, f);
  DriveStatusFrame st;
  EXPECT_EQ(decode(f, st), FrameError::kOk);
  WheelCommandFrame wc;
  EXPECT_EQ(decode(f, wc), FrameError::kWrongId);
  CanFrame g = f;
  g.dlc = 3;
  EXPECT_EQ(decode(g, st), FrameError::kWrongLength);
  g = f;
  g.data[1] = 3;  // no such state
  EXPECT_EQ(decode(g, st), FrameError::kBadValue);
  g = f;
  g.extended = true;
  EXPECT_EQ(decode(g, st), FrameError::kWrongId);
  g = f;
  g.remote = true;
  EXPECT_EQ(decode(g, st), FrameError::kWrongId);
  encode(DriveFaultFrame{4, 1}, f);
  f.data[0] = 0;  // wheel 0 does not exist
  DriveFaultFrame df;
  EXPECT_EQ(decode(f, df), FrameError::kBadValue);
  EXPECT_EQ(encode(DriveFaultFrame{5, 1}, f), FrameError::kBadValue);
  encode(HeartbeatFrame{1, 1, true}, f);
  f.data[2] = 0x03;  // a reserved bit
  HeartbeatFrame hb;
  EXPECT_EQ(decode(f, hb), FrameError::kBadValue);
}

/// Decodes a frame whose one 8-bit field at `byte` is `value`, the others valid.
template <typename Message>
FrameError decodeWithByte(const CanFrame& valid, std::size_t byte, int value) {
  CanFrame f = valid;
  f.data[byte] = static_cast<std::uint8_t>(value);
  Message m;
  return decode(f, m);
}

// protocols.md: a value outside the DBC's range is refused. Every value of each enumerated
// field, against the range config/walker.dbc gives it (found by a drive written from the DBC:
// Heartbeat Mode 9 was accepted).
TEST_F(WheelFramesVsDbc, EveryEnumeratedFieldOutsideItsDbcRangeIsRefused) {
  struct Field {
    const char* message;
    const char* signal;
    std::size_t byte;
    FrameError (*decode)(const CanFrame&, std::size_t, int);
    CanFrame valid;
  };
  CanFrame heartbeat;
  CanFrame status;
  CanFrame fault;
  encode(HeartbeatFrame{7, 1, true}, heartbeat);
  encode(DriveStatusFrame{1, DriveState::kEnabled, 0, 0}, status);
  encode(DriveFaultFrame{2, kFaultEncoder}, fault);
  const Field fields[] = {
      {"Heartbeat", "Mode", 1, decodeWithByte<HeartbeatFrame>, heartbeat},
      {"DriveStatus", "State", 1, decodeWithByte<DriveStatusFrame>, status},
      {"DriveStatus", "FaultWheels", 3, decodeWithByte<DriveStatusFrame>, status},
      {"DriveFault", "FaultWheel", 0, decodeWithByte<DriveFaultFrame>, fault},
  };
  for (const Field& field : fields) {
    const DbcSignal& s = msg(field.message).signals.at(field.signal);
    for (int v = 0; v <= 255; ++v) {
      const bool in_range = v >= s.min && v <= s.max;
      EXPECT_EQ(field.decode(field.valid, field.byte, v) == FrameError::kOk, in_range)
          << field.message << "." << field.signal << " = " << v << ", DBC [" << s.min << "|"
          << s.max << "]";
    }
  }
  CanFrame f;
  EXPECT_EQ(encode(HeartbeatFrame{0, 9, true}, f), FrameError::kBadValue);
}

// The forces walkerd sends stay inside the DBC's range, whatever it is asked for.
TEST_F(WheelFramesVsDbc, EncodedForcesStayInsideTheDbcRange) {
  const DbcSignal& s = msg("WheelCommand").signals.at("Force1");
  for (const double force : {-1e9, -327.68, -327.675, -0.004, 0.0, 327.67, 327.675, 1e9}) {
    CanFrame f;
    ASSERT_EQ(encode(WheelCommandFrame{Vec4::Constant(force)}, f), FrameError::kOk);
    const double sent = physical(f, s);
    EXPECT_GE(sent, s.min) << force;
    EXPECT_LE(sent, s.max) << force;
    EXPECT_LE(std::abs(sent), 327.67 + 1e-9) << force;
  }
}

}  // namespace
}  // namespace walker::protocol
