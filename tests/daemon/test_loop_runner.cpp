// walkerd's real-time side around the loop (src/walkerd/loop_runner.hpp): commands in, the
// cycle's answer, events, records and status out through Channels — allocation-free, and what
// the other threads read is what the loop did.
#include "loop_runner.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <thread>

#include "alloc_counter.hpp"
#include "rt_probe.hpp"
#include "walker/app/scenario.hpp"
#include "walker/app/sim_session.hpp"

namespace walker::daemon {
namespace {

const std::string kConfig = std::string(WALKER_SOURCE_DIR) + "/config/walkerd.toml";

struct Rig {
  Rig() : session(app::loadConfig(kConfig), kConfig, idle()) {}
  static app::SimSessionOptions idle() {
    app::SimSessionOptions o;
    o.start = control::Mode::kIdle;  // the operator (this test) starts it
    return o;
  }
  /// One cycle as the daemon's loop thread runs it.
  void cycle() {
    const control::OperatorCommand c = runner.before(session.loop());
    session.step(c);
    runner.after(session.output(), session.loop(), true);
  }
  Channels ch;
  app::SimSession session;
  LoopRunner runner{ch, session.cycle(), 100.0, 0, 5.0};
};

TEST(LoopRunner, CommandsAreAnsweredByTheLoopWithTheSupervisorsVerdict) {
  auto r = std::make_unique<Rig>();
  for (int i = 0; i < 5; ++i)
    r->cycle();
  ASSERT_TRUE(r->ch.commands.tryPush({7, control::OperatorCommand::kTrack}));
  r->cycle();
  CommandReply reply;
  ASSERT_TRUE(r->ch.reply.tryLoad(reply));
  EXPECT_EQ(reply.seq, 7u);
  EXPECT_EQ(reply.result, control::CommandResult::kNotArmed);
  ASSERT_TRUE(r->ch.commands.tryPush({8, control::OperatorCommand::kArm}));
  r->cycle();
  ASSERT_TRUE(r->ch.commands.tryPush({9, control::OperatorCommand::kTrack}));
  r->cycle();
  ASSERT_TRUE(r->ch.reply.tryLoad(reply));
  EXPECT_EQ(reply.seq, 9u);
  EXPECT_EQ(reply.result, control::CommandResult::kAccepted);
  EXPECT_EQ(reply.mode, control::Mode::kTrack);
  // The refusal and the transition are events; every cycle a record.
  app::SessionEvent e;
  ASSERT_TRUE(r->ch.events.tryPop(e));
  EXPECT_EQ(e.kind, app::SessionEvent::Kind::kRefused);
  ASSERT_TRUE(r->ch.events.tryPop(e));
  EXPECT_EQ(e.kind, app::SessionEvent::Kind::kTransition);
  EXPECT_EQ(e.transition.to, control::Mode::kTrack);
  EXPECT_EQ(r->ch.records.sizeApprox(), 8u);
  EXPECT_TRUE(r->ch.healthy_once.load());
  EXPECT_EQ(r->ch.cycles.load(), 8u);
}

TEST(LoopRunner, TheStopFlagBringsTheWalkerToRestAndEndsTheLoop) {
  auto r = std::make_unique<Rig>();
  r->ch.commands.tryPush({1, control::OperatorCommand::kArm});
  r->cycle();
  r->cycle();  // the inputs come up
  r->ch.commands.tryPush({2, control::OperatorCommand::kTrack});
  for (int i = 0; i < 300; ++i)
    r->cycle();
  ASSERT_EQ(r->session.output().decision.mode, control::Mode::kTrack);
  r->ch.stop.store(true);  // SIGTERM
  int cycles = 0;
  while (!r->runner.done() && cycles < 1000) {
    r->cycle();
    ++cycles;
  }
  EXPECT_TRUE(r->runner.done());
  EXPECT_EQ(r->session.output().decision.phase, control::StopPhase::kReleased);
  EXPECT_EQ(r->session.output().force_n.norm(), 0.0);
  EXPECT_LT(cycles, 200);  // 0.25 m/s at 0.5 m/s², then the forces to zero at 600 N/s
}

TEST(LoopRunner, AnInjectionIsAppliedBeforeTheCycleItArrivesInAndAccepted) {
  auto r = std::make_unique<Rig>();
  r->ch.commands.tryPush({1, control::OperatorCommand::kArm});
  r->cycle();
  r->cycle();
  r->ch.commands.tryPush({2, control::OperatorCommand::kTrack});
  for (int i = 0; i < 100; ++i)
    r->cycle();
  ASSERT_EQ(r->session.output().decision.mode, control::Mode::kTrack);
  ASSERT_TRUE(r->ch.commands.tryPush(
      {3, control::OperatorCommand::kNone, {Injection::Kind::kQpFailure, 2}}));
  r->cycle();
  CommandReply reply;
  ASSERT_TRUE(r->ch.reply.tryLoad(reply));
  EXPECT_EQ(reply.seq, 3u);
  EXPECT_EQ(reply.result, control::CommandResult::kAccepted);
  EXPECT_EQ(reply.t_s, r->session.output().record.t_s);     // the cycle that took it ...
  EXPECT_EQ(r->session.output().record.control_status, 2);  // ... failed its solve
  r->cycle();
  EXPECT_EQ(r->session.output().record.control_status, 2);
  r->cycle();
  EXPECT_EQ(r->session.output().record.control_status, 0);
  EXPECT_EQ(r->session.cycle().mpc().injectedFailures(), 2u);
  EXPECT_EQ(r->session.output().decision.mode, control::Mode::kTrack);  // 2 < the streak of 3
}

TEST(LoopRunner, TheDaemonsRealTimeSideAllocatesNothing) {
  // before(), the cycle, after(): everything the loop thread does, with commands, snapshots,
  // events and records flowing; the other threads' queues drained as they would be.
  auto r = std::make_unique<Rig>();
  for (int i = 0; i < 100; ++i)
    r->cycle();
  std::uint64_t allocations = 0;
  telemetry::TelemetryRecord record;
  app::SessionEvent event;
  const control::OperatorCommand script[] = {control::OperatorCommand::kArm,
                                             control::OperatorCommand::kTrack,
                                             control::OperatorCommand::kStop};
  for (int k = 0; k < 20000; ++k) {
    if (k % 2000 < 3) r->ch.commands.tryPush({static_cast<std::uint64_t>(k), script[k % 2000]});
    const control::OperatorCommand c = [&] {
      test::AllocationCounter count;
      const control::OperatorCommand cmd = r->runner.before(r->session.loop());
      allocations += count.count();
      return cmd;
    }();
    r->session.step(c);  // the simulator's side (its truth observer, its files) is not counted
    {
      test::AllocationCounter count;
      r->runner.after(r->session.output(), r->session.loop(), true);
      allocations += count.count();
    }
    while (r->ch.records.tryPop(record)) {
    }
    while (r->ch.events.tryPop(event)) {
    }
  }
  EXPECT_EQ(allocations, 0u);
  StatusSnapshot s;
  ASSERT_TRUE(r->ch.status.tryLoad(s));
  EXPECT_EQ(s.cycles, 20100u);
  EXPECT_GT(s.transitions[static_cast<std::size_t>(control::Cause::kOperatorTrack)], 0u);
}

TEST(LoopRunner, TheDaemonsLoopThreadMakesNoSystemCallAndTakesNoLock) {
  // What walkerd's loop thread runs — before(), the loop's cycle, after() — under a seccomp trap
  // (tests/support/rt_probe.hpp). The queues are drained on the same thread (lock-free pops).
  auto r = std::make_unique<Rig>();
  for (int i = 0; i < 100; ++i)
    r->cycle();
  std::string trap_error;
  test::RtProbeCounts counts;
  std::thread loop_thread([&] {
    trap_error = test::trapSystemCalls();
    if (!trap_error.empty()) return;
    telemetry::TelemetryRecord record;
    app::SessionEvent event;
    const control::OperatorCommand script[] = {control::OperatorCommand::kArm,
                                               control::OperatorCommand::kTrack,
                                               control::OperatorCommand::kStop};
    test::beginRtProbe();
    for (int k = 0; k < 10000; ++k) {
      if (k % 2000 < 3) r->ch.commands.tryPush({static_cast<std::uint64_t>(k), script[k % 2000]});
      const control::OperatorCommand c = r->runner.before(r->session.loop());
      const cycle::CycleOutput& out = r->session.loop().runCycle(c, r->runner.psrUpdate());
      r->runner.after(out, r->session.loop(), true);
      while (r->ch.records.tryPop(record)) {
      }
      while (r->ch.events.tryPop(event)) {
      }
    }
    counts = test::endRtProbe();
  });
  loop_thread.join();
  if (!trap_error.empty()) GTEST_SKIP() << trap_error;
  EXPECT_EQ(counts.syscalls, 0u) << "first system call numbers: " << counts.first[0] << " "
                                 << counts.first[1];
  EXPECT_EQ(counts.locks, 0u);
  StatusSnapshot s;
  ASSERT_TRUE(r->ch.status.tryLoad(s));
  EXPECT_GT(s.transitions[static_cast<std::size_t>(control::Cause::kOperatorTrack)], 0u);
}

}  // namespace
}  // namespace walker::daemon
