#pragma once
// The metadata records of a recording (docs/telemetry.md, "Metadata records"): who wrote it and
// where, the whole effective configuration, the fall model's identity, the IMU's mounting — what
// a reader needs, years later, to know what the numbers mean and to retrain on them.
#include <map>
#include <string>

#include "walker/app/mcap_writer.hpp"

namespace walker::app {

struct WalkerConfig;
struct RecordedCase;

struct RecordingSource {
  std::string source;                      // "devices" or "sim"
  std::string config_path;                 // the file the configuration was read from
  const RecordedCase* playback = nullptr;  // [sim.playback]'s trial, when one is played
};

/// Every key of `c` as TOML, section by section (the configuration the recording ran with).
std::string effectiveConfigText(const WalkerConfig& c);

/// The records walkerd, config, fall_model, imu_mounting (and sim_playback when played).
std::map<std::string, McapMetadata> recordingMetadata(const WalkerConfig& c,
                                                      const RecordingSource& source);

/// The time now in UTC, formatted by strftime(3) (`format` e.g. "%Y%m%dT%H%M%SZ").
std::string utcNow(const char* format);

/// The project's version (the recordings' "walkerd" metadata).
std::string softwareVersion();

/// recording.walker_id, or the host's name when it is "".
std::string walkerId(const WalkerConfig& c);

}  // namespace walker::app
