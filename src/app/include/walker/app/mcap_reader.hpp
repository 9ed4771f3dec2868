#pragma once
// Reading an MCAP recording (docs/telemetry.md, "MCAP recordings"), front to back as a viewer
// that streams would: the magic, then record after record, every chunk's CRC checked and its
// messages taken in order. The summary at the end is not needed, so a file cut off by SIGKILL or
// a power cut is read up to its last complete chunk; the first thing that is not a complete,
// intact record stops the reading and is reported with its byte offset. Nothing is guessed.
//
// Two layers: readMcap() gives the file's schemas, channels, messages and metadata as they are
// (any MCAP file with uncompressed or zstd chunks); readRecording() decodes walkerd's channels
// into telemetry records, IMU samples, events and marks, each message checked against what its
// channel's schema promises (a mismatch names the channel and the message).
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "walker/msg/messages.hpp"

namespace walker::app {

/// Not an MCAP file at all (no magic at its start, empty, unreadable): nothing can be read.
class McapFormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct McapChannel {
  std::uint16_t id = 0;
  std::string topic;
  std::string message_encoding;
  std::string schema_name;
  std::string schema_encoding;
  std::string schema;  // the schema's bytes (JSON Schema text for walkerd's channels)
};

struct McapMessage {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time_ns = 0;
  std::uint64_t publish_time_ns = 0;
  std::string data;
};

/// Where the reading stopped, when it did not reach a valid end: the first byte not used.
struct McapProblem {
  enum class Kind {
    kTruncated,  // the file ends inside a record (the writer was killed, or is still writing)
    kCorrupt,    // a record that cannot be right: CRC mismatch, impossible length, bad opcode...
  };
  Kind kind = Kind::kTruncated;
  std::uint64_t offset = 0;
  std::string what;  // "chunk at byte 123456: CRC mismatch (uncompressed 0x... != 0x...)"
};

struct McapFile {
  std::map<std::uint16_t, McapChannel> channels;
  std::vector<McapMessage> messages;                                   // in file order
  std::map<std::string, std::map<std::string, std::string>> metadata;  // by record name
  std::uint64_t chunks = 0;              // complete, intact chunks read
  std::uint64_t bytes = 0;               // file size
  std::uint64_t uncompressed_bytes = 0;  // of the chunks' records
  bool complete = false;                 // a data end, summary and footer: the writer closed it
  std::optional<McapProblem> problem;
};

/// Throws McapFormatError naming the file when it is not an MCAP file (or cannot be opened).
McapFile readMcap(const std::string& path);
/// The same on a file's bytes; `source` names them in messages.
McapFile parseMcap(std::span<const std::uint8_t> bytes, const std::string& source);

/// A supervisor event, a command, a reload or a mark: its channel's JSON, parsed into the fields
/// the report and the trainer use; `fields` keeps every string-valued field by name.
struct RecordedEvent {
  double t_s = 0.0;
  std::string kind;  // the event's kind; "command", "reload", "mark" for the other channels
  std::string text;
  std::map<std::string, std::string> fields;  // from, to, cause, tier, label, result, ...
  double p_fall = 0.0;                        // risk_tier events; NaN when absent
  double at_s = 0.0;                          // marks: the moment marked
};

struct Recording {
  McapFile file;                          // the raw file (messages left in it)
  std::vector<std::string> cycle_fields;  // /walker/cycle's field names, in schema order
  std::vector<double> cycle_values;       // records × fields, row by row (null → NaN)
  std::size_t cycles = 0;
  std::vector<msg::ImuSample> imu;  // /walker/imu (t_ns from t_s), seq order as in the file
  std::vector<std::uint64_t> imu_seq;
  std::vector<RecordedEvent> events;    // /walker/events
  std::vector<RecordedEvent> commands;  // /walker/commands
  std::vector<RecordedEvent> reloads;   // /walker/reloads
  std::vector<RecordedEvent> marks;     // /walker/marks
  /// Messages that do not match their channel's schema: "channel /walker/cycle: message 17
  /// (log time 0.17 s): field 'mode' is a string, the schema says number". Reading goes on.
  std::vector<std::string> schema_errors;
  /// The value of field `name` of cycle `i` (NaN if the field is not in this recording).
  double value(std::size_t i, const std::string& name) const;
  /// The metadata value, or "" when absent.
  std::string meta(const std::string& record, const std::string& key) const;
};

/// readMcap(), then decodes walkerd's channels (unknown channels are left in file.messages).
Recording readRecording(const std::string& path);
/// decodeRecording(parseMcap(...)) is readRecording without the file.
Recording decodeRecording(McapFile file);

}  // namespace walker::app
