// RecordingFolder: rotation and quota of the recordings folder (recording_folder.hpp).
#include "walker/app/recording_folder.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "walker/app/recording_metadata.hpp"
#include "walker/app/sim_session.hpp"

namespace walker::app {

namespace fs = std::filesystem;

namespace {

constexpr const char* kPrefix = "walkerd-";
constexpr const char* kSuffix = ".mcap";

bool isRecording(const fs::path& p) {
  const std::string n = p.filename().string();
  return n.rfind(kPrefix, 0) == 0 && n.size() > 13 && n.ends_with(kSuffix);
}

}  // namespace

RecordingFolder::RecordingFolder(RecordingFolderOptions options)
    : options_(std::move(options)),
      file_limit_(std::min(options_.max_file_bytes, options_.quota_bytes / 2)) {
  if (options_.quota_bytes == 0 || options_.max_file_bytes == 0 || !(options_.max_file_s > 0.0))
    throw std::invalid_argument("recording folder: the quota, file size and file time must be > 0");
  std::error_code ec;
  fs::create_directories(options_.dir, ec);
  if (ec)
    throw std::runtime_error(options_.dir +
                             ": cannot create the recordings folder: " + ec.message());
  const fs::path probe = fs::path(options_.dir) / ".walkerd-write-test";
  if (FILE* f = std::fopen(probe.c_str(), "w"); f != nullptr) {
    std::fclose(f);
    fs::remove(probe, ec);
  } else {
    throw std::runtime_error(options_.dir +
                             ": the recordings folder is not writable: " + std::strerror(errno));
  }
}

RecordingFolder::~RecordingFolder() {
  try {
    close();
  } catch (...) {  // the loss was reported when it happened
  }
}

void RecordingFolder::warn(const std::string& message) const {
  if (options_.on_warning) {
    options_.on_warning(message);
  } else {
    spdlog::warn("{}", message);
  }
}

std::string RecordingFolder::currentFile() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return current_name_;
}

void RecordingFolder::begin(double t_s) {
  std::string name;
  do {  // two files begun in one second (a short max_file_s) still sort in order
    name =
        (fs::path(options_.dir) / (kPrefix + utcNow("%Y%m%dT%H%M%SZ") + "-" +
                                   std::to_string(sequence_++ % 10000 + 10000).substr(1) + kSuffix))
            .string();
  } while (fs::exists(name));
  TelemetryFileOptions o;
  o.on_error = options_.on_error;
  if (options_.metadata) o.metadata = options_.metadata();
  McapWriterOptions m;
  m.zstd_level = options_.zstd_level;
  try {
    current_ = std::make_unique<McapTelemetryWriter>(name, std::move(o), m);
  } catch (const std::exception& e) {
    if (error_.empty()) {
      error_ = e.what();
      warn(std::string("recording: ") + e.what());
    }
    return;
  }
  ++files_;
  begun_t_s_ = t_s;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    current_name_ = name;
  }
  enforceQuota();
}

void RecordingFolder::finishCurrent() {
  if (!current_) return;
  try {
    current_->close();
  } catch (const std::exception& e) {
    if (error_.empty()) error_ = e.what();
  }
  closed_written_ += current_->recordsWritten();
  closed_lost_ += current_->recordsLost();
  current_.reset();
}

void RecordingFolder::enforceQuota() {
  std::error_code ec;
  std::vector<std::pair<std::string, std::uint64_t>> files;  // name order = age order
  std::uint64_t total = 0;
  for (const auto& entry : fs::directory_iterator(options_.dir, ec)) {
    if (!entry.is_regular_file(ec) || !isRecording(entry.path())) continue;
    const std::uint64_t size = entry.file_size(ec);
    if (ec) continue;
    files.emplace_back(entry.path().string(), size);
    total += size;
  }
  std::sort(files.begin(), files.end());
  const std::string current = currentFile();
  for (const auto& [name, size] : files) {
    if (total <= options_.quota_bytes) break;
    if (name == current) continue;
    if (!fs::remove(name, ec)) continue;
    total -= size;
    ++removed_;
    removed_bytes_ += size;
    warn("recording quota: removed the oldest recording " + name + " (" + std::to_string(size) +
         " bytes) to keep " + options_.dir + " under " +
         std::to_string(options_.quota_bytes >> 20) + " MiB (" + std::to_string(removed_) +
         " removed so far)");
  }
}

void RecordingFolder::drainNotes() {
  std::vector<RecordingNoteEntry> notes = notes_.take();
  if (current_)
    for (const RecordingNoteEntry& n : notes)
      current_->note(n.kind, n.t_s, n.json);
}

void RecordingFolder::write(const telemetry::TelemetryRecord& record) {
  if (closed_) return;
  if (current_ &&
      (current_->bytes() >= file_limit_ || record.t_s - begun_t_s_ >= options_.max_file_s)) {
    finishCurrent();
  }
  if (!current_) begin(record.t_s);
  drainNotes();
  if (current_) current_->write(record);
}

// The daemon drains a cycle's IMU samples and events before its record: the first file begins
// with whichever comes first, so nothing of the first cycle is left out.
void RecordingFolder::writeImu(std::span<const msg::ImuSample> samples) {
  if (closed_ || samples.empty()) return;
  if (!current_) begin(static_cast<double>(samples.front().t_ns) * 1e-9);
  if (current_) current_->writeImu(samples);
}

void RecordingFolder::writeEvent(const SessionEvent& event) {
  if (closed_) return;
  if (!current_) begin(event.t_s);
  if (current_) current_->writeEvent(event);
}

void RecordingFolder::note(RecordingNote kind, double t_s, const std::string& json) {
  notes_.push(kind, t_s, json, path());
}

void RecordingFolder::flush() {
  drainNotes();
  if (!current_) return;
  current_->flush();
  // The file being written grows too: the folder's quota holds between rotations as well.
  enforceQuota();
}

void RecordingFolder::close() {
  if (closed_) return;
  closed_ = true;
  drainNotes();
  finishCurrent();
  if (closed_lost_ > 0)
    throw std::runtime_error(options_.dir + ": " + std::to_string(closed_lost_) +
                             " telemetry records could not be written (" + error_ + ")");
}

std::uint64_t RecordingFolder::recordsWritten() const {
  return closed_written_ + (current_ ? current_->recordsWritten() : 0);
}

std::uint64_t RecordingFolder::recordsLost() const {
  return closed_lost_ + (current_ ? current_->recordsLost() : 0);
}

}  // namespace walker::app
