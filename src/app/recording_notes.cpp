#include "walker/app/recording_notes.hpp"

#include <spdlog/spdlog.h>

namespace walker::app {

void RecordingNotes::push(RecordingNote kind, double t_s, const std::string& json,
                          const std::string& owner) noexcept {
  try {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (notes_.size() < kCapacity) {
      notes_.push_back({kind, t_s, json});
    } else if (dropped_++ == 0) {
      spdlog::warn("{}: more than {} commands and marks waiting; the rest are not recorded", owner,
                   kCapacity);
    }
  } catch (...) {  // out of memory: the note is lost, the caller goes on
  }
}

std::vector<RecordingNoteEntry> RecordingNotes::take() noexcept {
  std::vector<RecordingNoteEntry> out;
  const std::lock_guard<std::mutex> lock(mutex_);
  out.swap(notes_);
  return out;
}

}  // namespace walker::app
