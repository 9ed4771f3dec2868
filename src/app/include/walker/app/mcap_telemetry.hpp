#pragma once
// walkerd's recording as MCAP (docs/telemetry.md, "MCAP recordings"): the channels /walker/cycle,
// /walker/imu, /walker/events, /walker/commands, /walker/reloads, /walker/marks, each JSON with
// a JSON Schema, and the metadata records given in TelemetryFileOptions::metadata. The writing
// thread calls write() / writeImu() / writeEvent() / flush(); note() may come from any thread.
// Risk-tier changes are taken from the records themselves (their risk_tier, risk_sources and
// fall_probability), so the loop has nothing more to send for them.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "walker/app/mcap_writer.hpp"
#include "walker/app/recording_notes.hpp"
#include "walker/app/telemetry_file.hpp"

namespace walker::app {

/// The channels' topics (tests, the reader, the report and the trainer use the same names).
namespace topic {
inline constexpr const char* kCycle = "/walker/cycle";
inline constexpr const char* kImu = "/walker/imu";
inline constexpr const char* kEvents = "/walker/events";
inline constexpr const char* kCommands = "/walker/commands";
inline constexpr const char* kReloads = "/walker/reloads";
inline constexpr const char* kMarks = "/walker/marks";
}  // namespace topic

/// JSON text of a double as the CSV writes it (shortest round trip); null when not finite.
void appendJsonNumber(std::string& out, double v);
/// A JSON string literal (quotes and escapes).
void appendJsonString(std::string& out, std::string_view s);
/// The FallSource bits as a JSON array of names: ["FALL_PREDICTED","displacement"].
std::string fallSourcesJson(unsigned bits);

class McapTelemetryWriter final : public TelemetryFileWriter {
 public:
  /// Throws std::runtime_error naming the path when it cannot be created.
  McapTelemetryWriter(const std::string& path, TelemetryFileOptions options,
                      McapWriterOptions mcap = {});
  ~McapTelemetryWriter() override;
  McapTelemetryWriter(const McapTelemetryWriter&) = delete;
  McapTelemetryWriter& operator=(const McapTelemetryWriter&) = delete;

  void write(const telemetry::TelemetryRecord& record) override;
  void writeImu(std::span<const msg::ImuSample> samples) override;
  void writeEvent(const SessionEvent& event) override;
  void note(RecordingNote kind, double t_s, const std::string& json) override;
  void flush() override;
  void close() override;
  std::uint64_t recordsWritten() const override { return mcap_->written(cycle_); }
  std::uint64_t recordsLost() const override { return mcap_->lost(cycle_); }
  const std::string& error() const override { return mcap_->error(); }
  const std::string& path() const override { return mcap_->path(); }

  /// Every message, IMU samples and events included (the records are a part).
  std::uint64_t messagesWritten() const noexcept { return mcap_->messagesWritten(); }
  std::uint64_t messagesLost() const noexcept { return mcap_->messagesLost(); }
  std::uint64_t bytes() const noexcept { return mcap_->bytes(); }
  std::uint64_t uncompressedBytes() const noexcept { return mcap_->uncompressedBytes(); }
  std::uint64_t imuSamples() const noexcept { return imu_seq_; }

 private:
  void send(std::uint16_t channel, double t_s, const std::string& json) noexcept;
  void drainNotes() noexcept;

  std::unique_ptr<McapWriter> mcap_;
  std::uint16_t cycle_ = 0, imu_ = 0, events_ = 0, commands_ = 0, reloads_ = 0, marks_ = 0;
  std::vector<std::string> names_;
  std::vector<double> values_;
  std::string json_;
  std::uint64_t imu_seq_ = 0;
  int tier_ = 0;
  bool closed_ = false;
  RecordingNotes notes_;  // the control thread's; never the loop's
};

}  // namespace walker::app
