// The wire codecs and the device half of one control cycle: what decoding a cycle's worth of
// device traffic costs on the real-time path (SPEC §2 steps 1–3 and 7).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "walker/hal/drive_link.hpp"
#include "walker/hal/hmac_sha256.hpp"
#include "walker/hal/sim_hal.hpp"
#include "walker/hal/slcan_bus.hpp"
#include "walker/hal/udp_speed_source.hpp"
#include "walker/hal/witmotion_imu.hpp"
#include "walker/protocol/slcan.hpp"
#include "walker/protocol/speed_datagram.hpp"
#include "walker/protocol/wheel_frames.hpp"
#include "walker/protocol/witmotion.hpp"

namespace {

using namespace walker;

/// One 10 ms cycle of a 400 Hz IMU: 4 cycles of time + acceleration + rate + angle packets.
void BM_WitMotionDecodeCycle(benchmark::State& state) {
  std::vector<std::uint8_t> bytes;
  std::array<std::uint8_t, protocol::kWitCycleMaxSize> c{};
  for (int i = 0; i < 4; ++i) {
    const std::size_t n = protocol::encodeWitMotionCycle(msg::ImuSample{}, i * 2, c);
    bytes.insert(bytes.end(), c.begin(), c.begin() + static_cast<long>(n));
  }
  protocol::WitMotionDecoder d;
  for (auto _ : state) {
    std::span<const std::uint8_t> rest(bytes);
    while (!rest.empty()) {
      const auto r = d.feed(rest, 0);
      rest = rest.subspan(r.consumed);
      benchmark::DoNotOptimize(r.sample_ready);
    }
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes.size()));
}
BENCHMARK(BM_WitMotionDecodeCycle);

void BM_DatagramDecode(benchmark::State& state) {
  const bool signed_ = state.range(0) != 0;
  const hal::HmacSha256 key(std::vector<std::uint8_t>(32, 1));
  protocol::SpeedDatagram d;
  d.type = protocol::DatagramType::kRobotPose;
  std::array<std::uint8_t, protocol::kDatagramMaxSize> b{};
  const std::size_t n = protocol::encodeDatagram(d, signed_ ? &key : nullptr, b);
  for (auto _ : state) {
    protocol::SpeedDatagram out;
    benchmark::DoNotOptimize(
        protocol::decodeDatagram(std::span(b).first(n), signed_ ? &key : nullptr, out));
  }
  state.SetLabel(signed_ ? "CRC-32 + HMAC-SHA256" : "CRC-32");
}
BENCHMARK(BM_DatagramDecode)->Arg(0)->Arg(1);

void BM_SlcanParseFrameLine(benchmark::State& state) {
  protocol::CanFrame f;
  protocol::encode(protocol::WheelCommandFrame{Vec4(1, -2, 3, -4)}, f);
  std::array<char, protocol::kSlcanMaxLine> line{};
  const std::size_t n = protocol::encodeSlcanFrame(f, line);
  protocol::SlcanParser p;
  for (auto _ : state) {
    const auto r = p.feed(std::span(reinterpret_cast<const std::uint8_t*>(line.data()), n));
    benchmark::DoNotOptimize(r.message_ready);
  }
}
BENCHMARK(BM_SlcanParseFrameLine);

void BM_WheelCommandEncode(benchmark::State& state) {
  Vec4 force(12.3, -4.5, 60.0, -0.01);
  for (auto _ : state) {
    protocol::CanFrame f;
    benchmark::DoNotOptimize(protocol::encode(protocol::WheelCommandFrame{force}, f));
    force[0] += 1e-6;
  }
}
BENCHMARK(BM_WheelCommandEncode);

/// The device half of one 100 Hz cycle through the in-process simulated HAL: drain 4 IMU
/// samples, 2 datagrams and the drives' frames, write command + heartbeat. The simulated
/// walker's own 10 ms of physics is outside the timed region (manual timing), and every
/// iteration's time is kept so the median and p99 of single cycles can be reported.
void BM_HalCycleThroughSimulatedDevices(benchmark::State& state) {
  hal::SimHal sim(sim::SimParams{}, sim::DeviceSimParams{});
  hal::WitMotionImu imu(sim.imu(), sim.clock());
  hal::UdpSpeedSource udp(sim.udp(), sim.clock(), {});
  hal::SlcanBus bus(sim.can(), {});
  if (!bus.open(sim.clock()).empty()) state.SkipWithError("SLCAN open failed");
  hal::DriveLink drives(bus, sim.clock());
  std::array<msg::ImuSample, 64> out{};
  msg::PatientSpeedSample sp;
  msg::RobotPoseSample pose;
  std::vector<double> ns;
  ns.reserve(1 << 20);
  for (auto _ : state) {
    sim.clock().sleepUntil(sim.clock().nowNs() + 10'000'000);
    const auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(imu.read(out));
    benchmark::DoNotOptimize(udp.read(sp, pose));
    benchmark::DoNotOptimize(drives.drain());
    benchmark::DoNotOptimize(drives.write(Vec4(1, 2, 3, 4), 1, true));
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    state.SetIterationTime(dt);
    if (ns.size() < ns.capacity()) ns.push_back(dt * 1e9);
  }
  if (!ns.empty()) {
    std::sort(ns.begin(), ns.end());
    state.counters["median_ns"] = ns[ns.size() / 2];
    state.counters["p99_ns"] = ns[std::min(ns.size() - 1, ns.size() * 99 / 100)];
  }
}
BENCHMARK(BM_HalCycleThroughSimulatedDevices)->UseManualTime();

}  // namespace
