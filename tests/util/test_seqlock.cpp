// util::SeqLock: the real-time reader never sees a half-written value, with a real writer
// thread storing as fast as it can — and the reads really overlapped the stores: the contended
// reads are counted, free-running and with the overlap forced by pausing one side halfway.
// `make tsan` runs it under ThreadSanitizer.
#include "walker/util/seqlock.hpp"

#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <string>
#include <thread>

#include "alloc_counter.hpp"
#include "walker/predict/psr_velocity_predictor.hpp"

namespace walker::util {
namespace {

/// 17 words that a torn read would mix: every field carries the same counter.
struct Payload {
  std::array<std::uint64_t, 16> words{};
  double check = 0.0;
};

Payload payloadOf(std::uint64_t i) {
  Payload p;
  p.words.fill(i);
  p.check = static_cast<double>(i);
  return p;
}

TEST(SeqLock, LoadsWhatWasStoredAndCountsVersions) {
  SeqLock<Payload> lock(payloadOf(1));
  EXPECT_EQ(lock.version(), 1u);
  lock.store(payloadOf(42));
  Payload out;
  std::uint64_t version = 0;
  ASSERT_TRUE(lock.tryLoad(out, &version));
  EXPECT_EQ(out.words[15], 42u);
  EXPECT_EQ(out.check, 42.0);
  EXPECT_EQ(version, 2u);
}

/// Busy work that the optimiser cannot drop.
std::uint64_t spin(std::uint64_t x, int rounds) {
  for (int i = 0; i < rounds; ++i)
    x = x * 6364136223846793005ULL + 1442695040888963407ULL;
  return x;
}

/// Spins (yielding, so that one core is enough) until `flag` holds `value`.
void awaitStage(const std::atomic<int>& flag, int value) {
  while (flag.load(std::memory_order_acquire) != value)
    std::this_thread::yield();
}

TEST(SeqLock, AReaderThreadNeverSeesATornValueAndItsReadsReallyOverlappedStores) {
  // Free-running: the writer stores as fast as it can until the reader has seen kTarget reads
  // of each contended kind — a store in progress, and a store that began during its copy —
  // or kMaxStores have been made. Two cores overlap them at once; on one core the contended
  // reads come from the writer or the reader being preempted inside its window, which every
  // few time slices is the case, so the cap is far above what either needs.
  constexpr std::uint64_t kTarget = 100;
  constexpr std::uint64_t kMaxStores = std::uint64_t{1} << 24;
  SeqLock<Payload> lock(payloadOf(0));
  std::atomic<bool> enough{false};
  std::atomic<bool> done{false};
  std::uint64_t stores = 0;
  std::uint64_t writer_sink = 0;
  std::thread writer([&] {
    while (stores < kMaxStores && !enough.load(std::memory_order_relaxed)) {
      lock.store(payloadOf(++stores));
      // A varying pause between stores: back to back, the sequence is odd nearly all the time
      // and a read almost never starts between two stores; this way stores also begin at every
      // point of a read's copy.
      writer_sink += spin(stores, static_cast<int>(stores % 64));
    }
    done = true;
  });
  std::uint64_t loads = 0, in_progress = 0, overwritten = 0, torn = 0, backwards = 0, last = 0;
  while (!done.load() || loads == 0) {
    Payload p;
    const SeqLockRead r = lock.read(p);
    if (r != SeqLockRead::kComplete) {
      (r == SeqLockRead::kStoreInProgress ? in_progress : overwritten) += 1;
      if (in_progress >= kTarget && overwritten >= kTarget) enough = true;
      continue;
    }
    ++loads;
    for (const std::uint64_t w : p.words)
      torn += w != p.words[0] ? 1 : 0;
    torn += p.check != static_cast<double>(p.words[0]) ? 1 : 0;
    backwards += p.words[0] < last ? 1 : 0;
    last = p.words[0];
  }
  writer.join();
  RecordProperty("stores", std::to_string(stores));
  RecordProperty("loads", std::to_string(loads));
  RecordProperty("refused_store_in_progress", std::to_string(in_progress));
  RecordProperty("refused_overwritten_during_the_copy", std::to_string(overwritten));
  std::printf(
      "contention: %llu stores, %llu complete reads, %llu refused (store in progress), "
      "%llu refused (overwritten during the copy)\n",
      static_cast<unsigned long long>(stores), static_cast<unsigned long long>(loads),
      static_cast<unsigned long long>(in_progress), static_cast<unsigned long long>(overwritten));
  EXPECT_GT(loads, 0u);
  EXPECT_EQ(torn, 0u);
  EXPECT_EQ(backwards, 0u);
  // The threads overlapped: reads met stores in both ways.
  EXPECT_GT(in_progress, 0u);
  EXPECT_GT(overwritten, 0u);
  EXPECT_NE(writer_sink, 0u);
  Payload final_value;
  ASSERT_TRUE(lock.tryLoad(final_value));
  EXPECT_EQ(final_value.words[0], stores);
}

/// Stops a store with its sequence odd, or a load halfway through its copy, and hands over to
/// the other thread there (stage: what each side has done), so that the overlap is certain.
struct PausingProbe {
  enum Pause { kNone, kStores, kLoads };
  enum Stage { kIdle, kStoreOpen, kReaderTried, kLoadOpen, kWriterStored };
  static inline std::atomic<int> pause{kNone};
  static inline std::atomic<int> stage{kIdle};
  static void storeOpen() noexcept {
    if (pause.load(std::memory_order_acquire) != kStores) return;
    stage.store(kStoreOpen, std::memory_order_release);
    awaitStage(stage, kReaderTried);
  }
  static void loadHalfway() noexcept {
    if (pause.load(std::memory_order_acquire) != kLoads) return;
    stage.store(kLoadOpen, std::memory_order_release);
    awaitStage(stage, kWriterStored);
  }
};

TEST(SeqLock, AReadDuringAStoreOrOverlappedByOneIsRefusedEveryTime) {
  constexpr int kRounds = 200;
  using Probe = PausingProbe;
  SeqLock<Payload, Probe> lock(payloadOf(0));
  std::uint64_t next = 0;
  int in_progress = 0, overwritten = 0, complete = 0;
  Payload out = payloadOf(999999);

  // A store held open with its sequence odd: the reader's attempt must see it.
  Probe::pause = Probe::kStores;
  for (int i = 0; i < kRounds; ++i) {
    Probe::stage = Probe::kIdle;
    std::thread writer([&] { lock.store(payloadOf(++next)); });
    awaitStage(Probe::stage, Probe::kStoreOpen);
    in_progress += lock.read(out) == SeqLockRead::kStoreInProgress ? 1 : 0;
    Probe::stage.store(Probe::kReaderTried, std::memory_order_release);
    writer.join();
    complete += lock.read(out) == SeqLockRead::kComplete && out.words[0] == next ? 1 : 0;
  }

  // A whole store between the two halves of a copy: the copy is torn (old words, then new
  // ones) and must be dropped, `out` untouched.
  Probe::pause = Probe::kLoads;
  for (int i = 0; i < kRounds; ++i) {
    Probe::stage = Probe::kIdle;
    const std::uint64_t before = out.words[0];
    std::thread writer([&] {
      awaitStage(Probe::stage, Probe::kLoadOpen);
      lock.store(payloadOf(++next));
      Probe::stage.store(Probe::kWriterStored, std::memory_order_release);
    });
    overwritten += lock.read(out) == SeqLockRead::kOverwritten && out.words[0] == before ? 1 : 0;
    writer.join();
  }
  Probe::pause = Probe::kNone;
  ASSERT_EQ(lock.read(out), SeqLockRead::kComplete);
  std::printf(
      "forced overlap: %d of %d reads during a held-open store refused, %d of %d "
      "copies overwritten halfway refused\n",
      in_progress, kRounds, overwritten, kRounds);
  EXPECT_EQ(in_progress, kRounds);
  EXPECT_EQ(complete, kRounds);
  EXPECT_EQ(overwritten, kRounds);
  EXPECT_EQ(out.words[0], next);
  EXPECT_EQ(lock.version(), next + 1);  // the constructor's store counts as the first
}

TEST(SeqLock, ReadingPsrParametersAllocatesNothing) {
  SeqLock<predict::PsrParameters> lock;
  predict::PsrParameters p;
  p.axes[1] = {25, 4};
  p.valid[1] = true;
  lock.store(p);
  predict::PsrParameters out;
  bool ok = false;
  std::uint64_t count = 0;
  {
    test::AllocationCounter c;
    ok = lock.tryLoad(out);
    count = c.count();
  }
  EXPECT_TRUE(ok);
  EXPECT_EQ(count, 0u);
  EXPECT_EQ(out.axes[1], (predict::PsrEmbedding{25, 4}));
}

}  // namespace
}  // namespace walker::util
