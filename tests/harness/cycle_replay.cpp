#include "cycle_replay.hpp"

#include <algorithm>
#include <tuple>

namespace walker::replay {

bool ReplayDivergence::none() const noexcept {
  return unrecorded_calls == 0 && uncalled == 0 && short_buffers == 0 && other_writes == 0 &&
         other_sleeps == 0 && sleeps_past_end == 0;
}

std::string ReplayDivergence::describe() const {
  std::string s;
  auto add = [&s](std::uint64_t n, const char* what) {
    if (n == 0) return;
    s += (s.empty() ? "" : ", ") + std::to_string(n) + " " + what;
  };
  add(unrecorded_calls, "calls not in the recording");
  add(uncalled, "recorded calls not made");
  add(short_buffers, "reads into a smaller buffer than recorded");
  add(other_writes, "writes of other bytes than recorded");
  add(other_sleeps, "sleeps to another deadline than recorded");
  add(sleeps_past_end, "sleeps past the recording's end");
  return s;
}

ReplayHal::ReplayHal(const Recording& r, WriteCheck writes) : r_(r), writes_(writes) {
  if (!r_.epochs.empty()) enter(0);
}

void ReplayHal::enter(std::size_t epoch) noexcept {
  epoch_ = epoch;
  now_ns_ = r_.epochs[epoch].now_ns;
  for (std::size_t w = 0; w < kWireCount; ++w)
    std::tie(pos_[w], end_[w]) = r_.callsIn(static_cast<Wire>(w), epoch);
}

void ReplayHal::countUncalled() noexcept {
  for (std::size_t w = 0; w < kWireCount; ++w) {
    divergence_.uncalled += end_[w] - pos_[w];
    pos_[w] = end_[w];
  }
}

void ReplayHal::advance(std::int64_t asked_ns) noexcept {
  countUncalled();
  if (epoch_ + 1 >= r_.epochs.size()) {
    ++divergence_.sleeps_past_end;  // stays in the last epoch, with nothing left to deliver
    return;
  }
  enter(epoch_ + 1);
  if (r_.epochs[epoch_].asked_ns != asked_ns) ++divergence_.other_sleeps;
}

const ReplayDivergence& ReplayHal::finish() noexcept {
  countUncalled();
  return divergence_;
}

const WireCall* ReplayHal::next(Wire w) noexcept {
  const auto i = static_cast<std::size_t>(w);
  if (pos_[i] == end_[i]) {
    ++divergence_.unrecorded_calls;
    return nullptr;
  }
  return &r_.calls[i][pos_[i]++];
}

hal::IoResult ReplayHal::deliver(const WireCall& c, std::span<std::uint8_t> into) noexcept {
  if (!c.result.ok()) return c.result;
  std::span<const std::uint8_t> bytes = r_.bytesOf(c);
  if (bytes.size() > into.size()) {
    ++divergence_.short_buffers;
    bytes = bytes.first(into.size());
  }
  std::copy(bytes.begin(), bytes.end(), into.begin());
  return hal::IoResult::done(bytes.size());
}

hal::IoResult ReplayHal::Stream::read(std::span<std::uint8_t> into) noexcept {
  const WireCall* c = hal_.next(reads_);
  return c != nullptr ? hal_.deliver(*c, into) : hal::IoResult::wouldBlock();
}

hal::IoResult ReplayHal::Stream::write(std::span<const std::uint8_t> bytes) noexcept {
  const WireCall* c = hal_.next(writes_);
  if (c == nullptr) return hal::IoResult::done(bytes.size());
  if (hal_.writes_ == WriteCheck::kCompare && !std::ranges::equal(bytes, hal_.r_.bytesOf(*c)))
    ++hal_.divergence_.other_writes;
  return c->result;
}

hal::IoResult ReplayHal::Datagrams::receive(std::span<std::uint8_t> into,
                                            hal::ReceivedDatagram& meta) noexcept {
  const WireCall* c = hal_.next(Wire::kUdpReceive);
  if (c == nullptr) return hal::IoResult::wouldBlock();
  meta = c->meta;
  return hal_.deliver(*c, into);
}

Replay::Replay(const Recording& r, WriteCheck writes)
    : r_(r), hal_(r, writes), rig_(r.config, r.config_path, hal_.wires()) {}

}  // namespace walker::replay
