// Telemetry CSV: header and rows from one field list, exact number round trip, write errors.
#include "walker/app/csv_telemetry.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string>

namespace walker::app {
namespace {

TEST(CsvTelemetry, HeaderAndRowHaveTheSameNumberOfColumns) {
  telemetry::TelemetryRecord r;
  r.t_s = 1.25;
  r.force_command = Vec4(1, 2, 3, 4);
  const std::string h = telemetryCsvHeader();
  const std::string row = telemetryCsvRow(r);
  EXPECT_EQ(std::count(h.begin(), h.end(), ','), std::count(row.begin(), row.end(), ','));
  EXPECT_EQ(h.rfind("t_s,mode,phase,armed,cause,control_status,ref_x", 0), 0u);
  EXPECT_NE(h.find("f1_cmd,f2_cmd,f3_cmd,f4_cmd"), std::string::npos);
}

TEST(CsvTelemetry, NumbersRoundTripExactly) {
  telemetry::TelemetryRecord r;
  r.measured_pose.x() = 0.1 + 0.2;  // not representable in few digits
  const std::string row = telemetryCsvRow(r);
  // meas_x is column 13 (t, mode, phase, armed, cause, status, 3 ref pose, 3 ref vel, meas_x).
  std::size_t pos = 0;
  for (int i = 0; i < 12; ++i)
    pos = row.find(',', pos) + 1;
  EXPECT_EQ(std::strtod(row.c_str() + pos, nullptr), 0.1 + 0.2);
}

TEST(CsvTelemetry, WriterWritesHeaderAndRowsAndReportsBadPaths) {
  const std::string path = ::testing::TempDir() + "/telemetry.csv";
  {
    CsvTelemetryWriter w(path);
    telemetry::TelemetryRecord r;
    w.publish(r);
    w.publish(r);
    w.close();
  }
  std::ifstream in(path);
  std::string line;
  int lines = 0;
  while (std::getline(in, line))
    ++lines;
  EXPECT_EQ(lines, 3);
  EXPECT_THROW(CsvTelemetryWriter("/nonexistent/dir/t.csv"), std::runtime_error);
}

TEST(CsvTelemetry, AFullDiskIsReportedOnClose) {
  CsvTelemetryWriter w("/dev/full");
  telemetry::TelemetryRecord r;
  for (int i = 0; i < 1000; ++i)
    w.publish(r);
  EXPECT_THROW(w.close(), std::runtime_error);
}

}  // namespace
}  // namespace walker::app
