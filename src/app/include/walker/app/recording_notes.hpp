#pragma once
// The commands, reloads and marks a recording is handed from the control socket's and the main
// thread while its writer thread writes (TelemetryFileWriter::note): a bounded queue under a
// mutex the loop never takes. A flood of requests cannot grow it: past kCapacity the notes are
// dropped and the first drop is logged, naming the recording.
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include "walker/app/telemetry_file.hpp"

namespace walker::app {

struct RecordingNoteEntry {
  RecordingNote kind;
  double t_s;
  std::string json;
};

class RecordingNotes {
 public:
  static constexpr std::size_t kCapacity = 1024;

  /// Any thread. `owner` names the recording in the warning of the first drop. Never throws.
  void push(RecordingNote kind, double t_s, const std::string& json,
            const std::string& owner) noexcept;
  /// The writer's thread: everything queued so far, oldest first.
  std::vector<RecordingNoteEntry> take() noexcept;

 private:
  std::mutex mutex_;
  std::vector<RecordingNoteEntry> notes_;
  std::uint64_t dropped_ = 0;  // under the mutex
};

}  // namespace walker::app
