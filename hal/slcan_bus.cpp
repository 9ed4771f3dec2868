#include "walker/hal/slcan_bus.hpp"

#include <algorithm>

namespace walker::hal {

using protocol::SlcanKind;

SlcanBus::SlcanBus(ByteStream& stream, SlcanSettings settings)
    : stream_(stream), settings_(settings) {}

BusState SlcanBus::busState() const noexcept {
  if (!opened_ || stream_.state() != DeviceState::kOpen) return BusState::kDown;
  // Silence outranks the flags: a bus that delivers nothing is no use whatever F says.
  return silent_ ? BusState::kSilent : flags_state_;
}

std::string SlcanBus::open(Clock& clock) {
  const int code = protocol::slcanBitrateCode(settings_.bitrate);
  if (code < 0) return "SLCAN has no code for bitrate " + std::to_string(settings_.bitrate);
  if (stream_.state() != DeviceState::kOpen) return "SLCAN adapter is not open";
  std::array<char, protocol::kSlcanMaxLine> line{};
  const struct {
    SlcanKind kind;
    std::uint8_t value;
  } steps[] = {{SlcanKind::kClose, 0},
               {SlcanKind::kBitrate, static_cast<std::uint8_t>(code)},
               {SlcanKind::kOpen, 0}};
  for (const auto& step : steps) {
    const std::size_t n = protocol::encodeSlcan(step.kind, step.value, line);
    if (queue(std::span<const char>(line).first(n)) != IoStatus::kOk)
      return "SLCAN adapter does not accept commands";
    flush();
    if (!settings_.expect_replies) continue;
    // Wait for this command's reply: CR, or BEL. Frames of an already open channel may be
    // interleaved; they are not replies.
    const std::int64_t deadline = clock.nowNs() + settings_.open_timeout_ns;
    bool answered = false;
    while (!answered) {
      reads_left_ = kMaxReadsPerCall;
      while (nextMessage()) {
        const auto& m = parser_.message();
        if (m.kind != SlcanKind::kOk && m.kind != SlcanKind::kError) continue;
        answered = true;
        if (m.kind == SlcanKind::kError && step.kind == SlcanKind::kClose) ++replies_.close_refused;
        if (m.kind == SlcanKind::kError && step.kind != SlcanKind::kClose)
          return std::string("SLCAN adapter refused the ") +
                 (step.kind == SlcanKind::kOpen ? "open (O)" : "bitrate (S)") + " command";
        break;
      }
      if (answered) break;
      if (stream_.state() != DeviceState::kOpen) return "SLCAN adapter went away during open";
      if (clock.nowNs() >= deadline)
        return std::string("no reply from the SLCAN adapter to ") + toString(step.kind) +
               " within " + std::to_string(settings_.open_timeout_ns / 1000000) + " ms";
      clock.sleepUntil(clock.nowNs() + 1'000'000);
    }
  }
  opened_ = true;
  close_reply_pending_ = !settings_.expect_replies;
  flags_state_ = BusState::kActive;
  next_status_ns_ = last_frame_ns_ = -1;
  frames_at_service_ = stats_.rx_frames;
  silent_ = false;
  return {};
}

void SlcanBus::close() noexcept {
  std::array<char, protocol::kSlcanMaxLine> line{};
  const std::size_t n = protocol::encodeSlcan(SlcanKind::kClose, 0, line);
  queue(std::span<const char>(line).first(n));
  flush();
  opened_ = false;
}

IoStatus SlcanBus::requestStatus() noexcept {
  std::array<char, protocol::kSlcanMaxLine> line{};
  const std::size_t n = protocol::encodeSlcan(SlcanKind::kStatusRequest, 0, line);
  const IoStatus s = queue(std::span<const char>(line).first(n));
  if (s == IoStatus::kOk) ++replies_.status_requests;
  flush();
  return s;
}

IoStatus SlcanBus::queue(std::span<const char> line) noexcept {
  if (stream_.state() != DeviceState::kOpen) return IoStatus::kClosed;
  if (tx_len_ + line.size() > tx_.size()) return IoStatus::kWouldBlock;
  std::transform(line.begin(), line.end(), tx_.begin() + static_cast<std::ptrdiff_t>(tx_len_),
                 [](char c) { return static_cast<std::uint8_t>(c); });
  tx_len_ += line.size();
  return IoStatus::kOk;
}

void SlcanBus::flush() noexcept {
  while (tx_len_ > 0) {
    const IoResult r = stream_.write(std::span<const std::uint8_t>(tx_).first(tx_len_));
    if (!r.ok() || r.bytes == 0) {
      if (r.status == IoStatus::kClosed || r.status == IoStatus::kError) tx_len_ = 0;
      return;
    }
    const std::size_t n = std::min(r.bytes, tx_len_);
    std::copy(tx_.begin() + static_cast<std::ptrdiff_t>(n),
              tx_.begin() + static_cast<std::ptrdiff_t>(tx_len_), tx_.begin());
    tx_len_ -= n;
  }
}

void SlcanBus::service(std::int64_t now_ns) noexcept {
  const bool was_open = stream_.state() == DeviceState::kOpen;
  stream_.service(now_ns);
  if (!was_open && stream_.state() == DeviceState::kOpen) {
    // The adapter came back (replugged): it starts closed. Send the handshake again without
    // waiting; its replies are counted like any other.
    parser_.restart();
    rx_begin_ = rx_end_ = 0;
    tx_len_ = 0;
    std::array<char, protocol::kSlcanMaxLine> line{};
    const int code = protocol::slcanBitrateCode(settings_.bitrate);
    queue(std::span<const char>(line).first(
        protocol::encodeSlcan(SlcanKind::kBitrate, static_cast<std::uint8_t>(code), line)));
    queue(std::span<const char>(line).first(protocol::encodeSlcan(SlcanKind::kOpen, 0, line)));
    last_frame_ns_ = now_ns;  // the silence timeout starts again with the new channel
  }
  if (opened_ && stream_.state() == DeviceState::kOpen) watch(now_ns);
  flush();
}

void SlcanBus::watch(std::int64_t now_ns) noexcept {
  if (last_frame_ns_ < 0 || stats_.rx_frames != frames_at_service_) {
    last_frame_ns_ = now_ns;
    frames_at_service_ = stats_.rx_frames;
    silent_ = false;
  } else if (settings_.silence_timeout_ns > 0 &&
             now_ns - last_frame_ns_ > settings_.silence_timeout_ns && !silent_) {
    silent_ = true;
    ++stats_.silent_events;
  }
  if (settings_.status_period_ns > 0 && (next_status_ns_ < 0 || now_ns >= next_status_ns_)) {
    std::array<char, protocol::kSlcanMaxLine> line{};
    const std::size_t n = protocol::encodeSlcan(SlcanKind::kStatusRequest, 0, line);
    if (queue(std::span<const char>(line).first(n)) == IoStatus::kOk) ++replies_.status_requests;
    next_status_ns_ = now_ns + settings_.status_period_ns;
  }
}

IoStatus SlcanBus::send(const protocol::CanFrame& frame) noexcept {
  std::array<char, protocol::kSlcanMaxLine> line{};
  const std::size_t n = protocol::encodeSlcanFrame(frame, line);
  if (n == 0) {
    ++stats_.tx_dropped;
    return IoStatus::kError;
  }
  const IoStatus s = queue(std::span<const char>(line).first(n));
  if (s != IoStatus::kOk) {
    ++stats_.tx_dropped;
    return s;
  }
  ++stats_.tx_frames;
  flush();
  return IoStatus::kOk;
}

bool SlcanBus::nextMessage() noexcept {
  for (;;) {
    if (rx_begin_ == rx_end_) {
      if (reads_left_ <= 0) return false;
      --reads_left_;
      const IoResult r = stream_.read(rx_);
      if (!r.ok()) return false;
      rx_begin_ = 0;
      rx_end_ = r.bytes;
    }
    const std::uint64_t malformed_before = parser_.counters().malformed;
    const auto res =
        parser_.feed(std::span<const std::uint8_t>(rx_).subspan(rx_begin_, rx_end_ - rx_begin_));
    rx_begin_ += res.consumed;
    stats_.malformed += parser_.counters().malformed - malformed_before;
    if (res.message_ready) return true;
  }
}

IoStatus SlcanBus::receive(protocol::CanFrame& frame) noexcept {
  if (stream_.state() != DeviceState::kOpen) return IoStatus::kClosed;
  reads_left_ = kMaxReadsPerCall;
  while (nextMessage()) {
    const auto& m = parser_.message();
    if (m.kind == SlcanKind::kFrame) {
      frame = m.frame;
      ++stats_.rx_frames;
      return IoStatus::kOk;
    }
    onReply(m);
  }
  return IoStatus::kWouldBlock;
}

void SlcanBus::onReply(const protocol::SlcanMessage& m) noexcept {
  if (close_reply_pending_ &&
      (m.kind == SlcanKind::kOk || m.kind == SlcanKind::kError || m.kind == SlcanKind::kTxAck)) {
    close_reply_pending_ = false;  // whatever answers first is C's answer, or none came
    if (m.kind == SlcanKind::kError) {
      ++replies_.close_refused;
      return;
    }
  }
  switch (m.kind) {
    case SlcanKind::kOk:
      ++replies_.ok;
      break;
    case SlcanKind::kError:
      ++stats_.error_frames;
      bel_since_status_ = true;
      break;
    case SlcanKind::kTxAck:
      ++replies_.tx_acks;
      break;
    case SlcanKind::kStatusReply: {
      ++replies_.status_replies;
      replies_.last_status_flags = m.value;
      if ((m.value & protocol::kSlcanErrorPassive) != 0)
        flags_state_ = BusState::kPassive;
      else if ((m.value & protocol::kSlcanErrorWarning) != 0)
        flags_state_ = BusState::kWarning;
      else
        flags_state_ = BusState::kActive;
      if ((m.value & (protocol::kSlcanRxFifoFull | protocol::kSlcanDataOverrun)) != 0)
        ++stats_.rx_overflows;
      // The flag says "a bus error since the last F": already counted when a BEL said so.
      if ((m.value & protocol::kSlcanBusError) != 0 && !bel_since_status_) ++stats_.error_frames;
      bel_since_status_ = false;
      break;
    }
    case SlcanKind::kMalformed:
      break;  // counted by nextMessage()
    default:
      ++replies_.other;
      break;
  }
}

}  // namespace walker::hal
