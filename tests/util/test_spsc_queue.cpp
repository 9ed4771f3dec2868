// util::SpscQueue: FIFO order, the full and empty edges, index wrap-around, no allocation, and a
// real producer and consumer thread handing over 2^20 items with nothing lost, duplicated or
// reordered — while both threads demonstrably ran at the same time (the consumer found the
// queue empty and then non-empty again, the producer found it full and then free again, many
// times) — and, with the overlap forced by pausing one side halfway, that a pop during a push
// finds nothing and a push during a pop of a full queue is refused. `make tsan` runs it under
// ThreadSanitizer (docs/daemon.md).
#include "walker/util/spsc_queue.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <string>
#include <thread>

#include "alloc_counter.hpp"

namespace walker::util {
namespace {

/// Two words a torn or stale copy would disagree on.
struct Item {
  std::uint64_t sequence = 0;
  std::uint64_t check = 0;
};

constexpr std::uint64_t checkOf(std::uint64_t sequence) {
  return sequence * 0x9E3779B97F4A7C15ULL ^ 0xA5A5A5A5A5A5A5A5ULL;
}

Item itemOf(std::uint64_t sequence) {
  return {sequence, checkOf(sequence)};
}

TEST(SpscQueue, CapacityIsTheTemplateArgumentAndSidesAreOnSeparateCacheLines) {
  static_assert(SpscQueue<Item, 8>::capacity() == 8);
  static_assert(alignof(SpscQueue<Item, 8>) >= 64);
  // Producer line, consumer line, then the slots: at least three cache lines.
  static_assert(sizeof(SpscQueue<Item, 8>) >= 2 * 64 + 8 * sizeof(Item));
  SpscQueue<Item, 8> q;
  EXPECT_EQ(q.sizeApprox(), 0u);
}

TEST(SpscQueue, PopsInTheOrderPushed) {
  SpscQueue<Item, 16> q;
  for (std::uint64_t i = 0; i < 10; ++i)
    ASSERT_TRUE(q.tryPush(itemOf(i)));
  EXPECT_EQ(q.sizeApprox(), 10u);
  for (std::uint64_t i = 0; i < 10; ++i) {
    Item out;
    ASSERT_TRUE(q.tryPop(out));
    EXPECT_EQ(out.sequence, i);
    EXPECT_EQ(out.check, checkOf(i));
  }
}

TEST(SpscQueue, AFullQueueRefusesAndKeepsWhatItHoldsAnEmptyOneLeavesOutUntouched) {
  SpscQueue<Item, 4> q;
  Item out{99, 99};
  EXPECT_FALSE(q.tryPop(out));
  EXPECT_EQ(out.sequence, 99u);  // untouched
  for (std::uint64_t i = 0; i < 4; ++i)
    ASSERT_TRUE(q.tryPush(itemOf(i)));
  EXPECT_EQ(q.sizeApprox(), 4u);
  EXPECT_FALSE(q.tryPush(itemOf(100)));  // never overwrites the unread oldest item
  EXPECT_FALSE(q.tryPush(itemOf(101)));
  EXPECT_EQ(q.refused(), 2u);
  EXPECT_EQ(q.pushed(), 4u);
  ASSERT_TRUE(q.tryPop(out));
  EXPECT_EQ(out.sequence, 0u);
  EXPECT_TRUE(q.tryPush(itemOf(4)));  // one slot freed, one push accepted
  EXPECT_FALSE(q.tryPush(itemOf(5)));
  for (std::uint64_t i = 1; i <= 4; ++i) {
    ASSERT_TRUE(q.tryPop(out));
    EXPECT_EQ(out.sequence, i);
  }
  EXPECT_FALSE(q.tryPop(out));
  EXPECT_EQ(q.popped(), 5u);
  EXPECT_EQ(q.refused(), 3u);
}

TEST(SpscQueue, WrapsAroundTheSlotsManyTimes) {
  SpscQueue<Item, 8> q;
  std::uint64_t next_push = 0;
  std::uint64_t next_pop = 0;
  // Uneven bursts so every fill level meets every slot position.
  for (int round = 0; round < 1000; ++round) {
    const int burst = 1 + round % 8;
    for (int i = 0; i < burst; ++i)
      if (q.tryPush(itemOf(next_push))) ++next_push;
    const int drain = 1 + (round * 3) % 8;
    for (int i = 0; i < drain; ++i) {
      Item out;
      if (!q.tryPop(out)) break;
      ASSERT_EQ(out.sequence, next_pop);
      ASSERT_EQ(out.check, checkOf(next_pop));
      ++next_pop;
    }
  }
  EXPECT_GT(next_pop, 100 * q.capacity());  // the indices went round the ring many times
  EXPECT_EQ(q.pushed(), next_push);
  EXPECT_EQ(q.popped(), next_pop);
  EXPECT_EQ(q.sizeApprox(), next_push - next_pop);
}

TEST(SpscQueue, PushAndPopAllocateNothing) {
  SpscQueue<Item, 64> q;
  std::uint64_t count = 0;
  std::uint64_t sum = 0;
  {
    test::AllocationCounter c;
    for (std::uint64_t i = 0; i < 1000; ++i) {
      q.tryPush(itemOf(i));
      Item out;
      if (q.tryPop(out)) sum += out.sequence;
    }
    count = c.count();
  }
  EXPECT_EQ(count, 0u);
  EXPECT_EQ(sum, 999u * 1000u / 2u);
}

/// Busy work that the optimiser cannot drop, to make one side slower than the other.
std::uint64_t spin(std::uint64_t x, int rounds) {
  for (int i = 0; i < rounds; ++i)
    x = x * 6364136223846793005ULL + 1442695040888963407ULL;
  return x;
}

TEST(SpscQueue, TwoThreadsHandOverEveryItemOnceAndInOrderWhileRunningConcurrently) {
  constexpr std::uint64_t kItems = std::uint64_t{1} << 20;
  // Phases of 4096 items alternate which side is slow, so the queue is driven both to full and
  // to empty whatever the scheduler does.
  constexpr std::uint64_t kPhase = 4096;
  constexpr int kSlowRounds = 64;
  SpscQueue<Item, 64> q;

  std::atomic<bool> producer_done{false};
  std::atomic<bool> consumer_done{false};
  std::uint64_t full_refusals = 0;       // producer found it full while the consumer ran
  std::uint64_t full_then_accepted = 0;  // ... and then the consumer freed a slot
  std::uint64_t producer_sink = 0;

  std::thread producer([&] {
    bool was_full = false;
    for (std::uint64_t i = 0; i < kItems; ++i) {
      if ((i / kPhase) % 2 == 1) producer_sink += spin(i, kSlowRounds);
      while (!q.tryPush(itemOf(i))) {
        if (!consumer_done.load(std::memory_order_relaxed)) ++full_refusals;
        was_full = true;
        std::this_thread::yield();
      }
      if (was_full) ++full_then_accepted;
      was_full = false;
    }
    producer_done.store(true, std::memory_order_release);
  });

  std::uint64_t expected = 0;
  std::uint64_t lost_or_reordered = 0;
  std::uint64_t torn = 0;
  std::uint64_t empty_while_producing = 0;  // consumer found it empty while the producer ran
  std::uint64_t empty_then_more = 0;        // ... and then the producer pushed more
  std::uint64_t consumer_sink = 0;
  bool was_empty = false;
  while (expected < kItems) {
    Item out;
    if (!q.tryPop(out)) {
      if (!producer_done.load(std::memory_order_acquire)) ++empty_while_producing;
      was_empty = true;
      std::this_thread::yield();
      continue;
    }
    if (was_empty) ++empty_then_more;
    was_empty = false;
    lost_or_reordered += out.sequence != expected ? 1 : 0;
    torn += out.check != checkOf(out.sequence) ? 1 : 0;
    expected = out.sequence + 1;  // resynchronise so one fault is counted once
    if ((out.sequence / kPhase) % 2 == 0) consumer_sink += spin(out.sequence, kSlowRounds);
  }
  consumer_done.store(true, std::memory_order_relaxed);
  producer.join();

  RecordProperty("consumer_empty_while_producing", std::to_string(empty_while_producing));
  RecordProperty("consumer_empty_then_more", std::to_string(empty_then_more));
  RecordProperty("producer_full_while_consuming", std::to_string(full_refusals));
  RecordProperty("producer_full_then_accepted", std::to_string(full_then_accepted));
  std::printf(
      "contention: consumer empty %llu times (%llu times more came), producer full %llu "
      "times (%llu times a slot was freed)\n",
      static_cast<unsigned long long>(empty_while_producing),
      static_cast<unsigned long long>(empty_then_more),
      static_cast<unsigned long long>(full_refusals),
      static_cast<unsigned long long>(full_then_accepted));

  EXPECT_EQ(lost_or_reordered, 0u);
  EXPECT_EQ(torn, 0u);
  EXPECT_EQ(q.pushed(), kItems);
  EXPECT_EQ(q.popped(), kItems);
  EXPECT_EQ(q.refused(), full_refusals);  // every refusal was the producer's, and counted
  // Concurrency really happened: each side saw the other make progress while it was waiting,
  // once per phase of its own slowness at least (128 phases each).
  EXPECT_GE(empty_then_more, 10u);
  EXPECT_GE(full_then_accepted, 10u);
  EXPECT_NE(producer_sink + consumer_sink, 0u);
}

/// Spins (yielding, so that one core is enough) until `flag` holds `value`.
void awaitStage(const std::atomic<int>& flag, int value) {
  while (flag.load(std::memory_order_acquire) != value)
    std::this_thread::yield();
}

/// Stops a push with its item in the slot but not yet handed over, or a pop with its item
/// copied out but the slot not yet freed, until the other thread has tried the queue.
struct PausingProbe {
  enum Pause { kNone, kPushes, kPops };
  enum Stage { kIdle, kOpen, kOtherTried };
  static inline std::atomic<int> pause{kNone};
  static inline std::atomic<int> stage{kIdle};
  static void hold(Pause which) noexcept {
    if (pause.load(std::memory_order_acquire) != which) return;
    stage.store(kOpen, std::memory_order_release);
    awaitStage(stage, kOtherTried);
  }
  static void pushSlotWritten() noexcept { hold(kPushes); }
  static void popSlotRead() noexcept { hold(kPops); }
};

TEST(SpscQueue, APopDuringAPushFindsNothingAndAPushDuringAPopOfAFullQueueIsRefused) {
  constexpr int kRounds = 200;
  using Probe = PausingProbe;
  SpscQueue<Item, 4, Probe> q;
  int pops_during_a_push = 0, pushes_during_a_pop = 0, handed_over = 0;

  // An empty queue, a push held between its slot and its index: the item is not the consumer's
  // yet (the index hands the slot over), so the pop that runs then finds the queue empty.
  Probe::pause = Probe::kPushes;
  for (std::uint64_t i = 0; i < kRounds; ++i) {
    Probe::stage = Probe::kIdle;
    std::thread producer([&] { q.tryPush(itemOf(i)); });
    awaitStage(Probe::stage, Probe::kOpen);
    Item out{};
    pops_during_a_push += q.tryPop(out) ? 0 : 1;
    Probe::stage.store(Probe::kOtherTried, std::memory_order_release);
    producer.join();
    handed_over += q.tryPop(out) && out.sequence == i && out.check == checkOf(i) ? 1 : 0;
  }

  // A full queue, a pop held between copying its item and freeing the slot: the slot is still
  // the consumer's, so the push that runs then is refused and overwrites nothing.
  Probe::pause = Probe::kNone;
  std::uint64_t next_push = 0, next_pop = 0, in_order = 0;
  while (q.tryPush(itemOf(next_push)))
    ++next_push;
  Probe::pause = Probe::kPops;
  for (int i = 0; i < kRounds; ++i) {
    Probe::stage = Probe::kIdle;
    Item out{};
    std::thread consumer([&] { in_order += q.tryPop(out) && out.sequence == next_pop ? 1 : 0; });
    awaitStage(Probe::stage, Probe::kOpen);
    pushes_during_a_pop += q.tryPush(itemOf(next_push)) ? 0 : 1;
    Probe::stage.store(Probe::kOtherTried, std::memory_order_release);
    consumer.join();
    ++next_pop;
    if (q.tryPush(itemOf(next_push))) ++next_push;  // the freed slot takes the next item
  }
  Probe::pause = Probe::kNone;
  std::printf(
      "forced overlap: %d of %d pops during a push found the queue empty, %d of %d "
      "pushes during a pop of a full queue refused\n",
      pops_during_a_push, kRounds, pushes_during_a_pop, kRounds);
  EXPECT_EQ(pops_during_a_push, kRounds);
  EXPECT_EQ(handed_over, kRounds);
  EXPECT_EQ(pushes_during_a_pop, kRounds);
  EXPECT_EQ(in_order, static_cast<std::uint64_t>(kRounds));
  EXPECT_EQ(q.refused(), static_cast<std::uint64_t>(kRounds + 1));  // + the fill's last try
  EXPECT_EQ(q.sizeApprox(), q.capacity());
  for (std::uint64_t k = next_pop; k < next_push; ++k) {  // nothing lost or overwritten
    Item out{};
    ASSERT_TRUE(q.tryPop(out));
    EXPECT_EQ(out.sequence, k);
    EXPECT_EQ(out.check, checkOf(k));
  }
}

}  // namespace
}  // namespace walker::util
