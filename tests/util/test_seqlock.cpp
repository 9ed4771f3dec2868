// util::SeqLock: the real-time reader never sees a half-written value, with a real writer
// thread storing as fast as it can.
#include "walker/util/seqlock.hpp"

#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cstdint>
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

TEST(SeqLock, AReaderThreadNeverSeesATornValue) {
  SeqLock<Payload> lock(payloadOf(0));
  std::atomic<bool> done{false};
  constexpr std::uint64_t kStores = 200000;
  std::thread writer([&] {
    for (std::uint64_t i = 1; i <= kStores; ++i)
      lock.store(payloadOf(i));
    done = true;
  });
  std::uint64_t loads = 0, refused = 0, torn = 0, backwards = 0, last = 0;
  while (!done.load() || loads == 0) {
    Payload p;
    if (!lock.tryLoad(p)) {
      ++refused;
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
  RecordProperty("loads", std::to_string(loads));
  RecordProperty("refused_during_a_store", std::to_string(refused));
  EXPECT_GT(loads, 0u);
  EXPECT_EQ(torn, 0u);
  EXPECT_EQ(backwards, 0u);
  Payload final_value;
  ASSERT_TRUE(lock.tryLoad(final_value));
  EXPECT_EQ(final_value.words[0], kStores);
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
