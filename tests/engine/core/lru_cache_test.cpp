// LruCache: hit/miss accounting, byte-limited LRU eviction, oversize entries, lifetime of
// handed-out entries, exceptions, single-flight builds and parallel builds of different keys.
#include "engine/core/lru_cache.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <latch>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace subflow {
namespace {

using namespace std::chrono_literals;

struct Blob {
  int id = 0;
  std::size_t size = 0;
  std::size_t bytes() const { return size; }
};

using Cache = LruCache<int, Blob>;

// A build function that counts its calls.
struct Builder {
  std::atomic<int> calls{0};
  std::function<Blob()> make(int id, std::size_t size) {
    return [this, id, size] {
      ++calls;
      return Blob{id, size};
    };
  }
};

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

TEST(LruCache, CountsHitsAndMissesAndDoesNotRebuild) {
  Cache cache(1000);
  Builder b;
  const auto slow = [&] {
    ++b.calls;
    std::this_thread::sleep_for(2ms);
    return Blob{1, 10};
  };

  const Cache::Lookup first = cache.get_or_build(1, slow);
  EXPECT_FALSE(first.hit);
  EXPECT_GE(first.build_seconds, 0.002);
  ASSERT_TRUE(first.value);
  EXPECT_EQ(first.value->id, 1);

  const Cache::Lookup second = cache.get_or_build(1, slow);
  EXPECT_TRUE(second.hit);
  EXPECT_EQ(second.build_seconds, 0.0);
  EXPECT_EQ(second.value.get(), first.value.get());
  EXPECT_EQ(b.calls, 1);

  const Cache::Lookup other = cache.get_or_build(2, b.make(2, 20));
  EXPECT_FALSE(other.hit);
  EXPECT_EQ(other.value->id, 2);
  EXPECT_EQ(b.calls, 2);

  const Cache::Stats s = cache.stats();
  EXPECT_EQ(s.hits, 1u);
  EXPECT_EQ(s.misses, 2u);
  EXPECT_EQ(s.evictions, 0u);
  EXPECT_EQ(s.entries, 2u);
  EXPECT_EQ(s.bytes, 30u);
  EXPECT_GE(s.build_seconds, first.build_seconds);
  EXPECT_EQ(cache.byte_limit(), 1000u);
}

TEST(LruCache, EvictsLeastRecentlyUsedWithinByteLimit) {
  Cache cache(300);
  Builder b;
  cache.get_or_build(1, b.make(1, 100));
  cache.get_or_build(2, b.make(2, 100));
  cache.get_or_build(3, b.make(3, 100));
  EXPECT_EQ(cache.stats().bytes, 300u);  // at the limit: nothing evicted
  EXPECT_EQ(cache.stats().evictions, 0u);

  EXPECT_TRUE(cache.get_or_build(1, b.make(1, 100)).hit);  // touch 1: now 2 is the oldest
  cache.get_or_build(4, b.make(4, 100));                   // evicts 2
  Cache::Stats s = cache.stats();
  EXPECT_EQ(s.evictions, 1u);
  EXPECT_EQ(s.entries, 3u);
  EXPECT_LE(s.bytes, 300u);

  // Order of recency now (oldest first): 3, 1, 4.
  const int calls = b.calls;
  EXPECT_TRUE(cache.get_or_build(3, b.make(3, 100)).hit);  // 1, 4, 3
  EXPECT_TRUE(cache.get_or_build(1, b.make(1, 100)).hit);  // 4, 3, 1
  EXPECT_TRUE(cache.get_or_build(4, b.make(4, 100)).hit);  // 3, 1, 4
  EXPECT_EQ(b.calls, calls);
  EXPECT_FALSE(cache.get_or_build(2, b.make(2, 100)).hit);  // rebuilt; evicts 3
  EXPECT_EQ(b.calls, calls + 1);
  EXPECT_FALSE(cache.get_or_build(3, b.make(3, 100)).hit);  // 3 was evicted; evicts 1
  EXPECT_TRUE(cache.get_or_build(4, b.make(4, 100)).hit);
  EXPECT_TRUE(cache.get_or_build(2, b.make(2, 100)).hit);

  // A large entry evicts as many old ones as needed, oldest first.
  cache.get_or_build(5, b.make(5, 250));  // recency before: 3, 4, 2 -> keeps 5 only
  s = cache.stats();
  EXPECT_EQ(s.entries, 1u);
  EXPECT_EQ(s.bytes, 250u);
  EXPECT_EQ(s.evictions, 3u + 3u);  // 2, 3, 1 earlier; 3, 4, 2 now
  EXPECT_TRUE(cache.get_or_build(5, b.make(5, 250)).hit);
}

TEST(LruCache, OversizeEntryIsReturnedButNotKept) {
  Cache cache(100);
  Builder b;
  cache.get_or_build(1, b.make(1, 60));
  const Cache::Lookup big = cache.get_or_build(2, b.make(2, 101));
  ASSERT_TRUE(big.value);
  EXPECT_EQ(big.value->id, 2);
  EXPECT_FALSE(big.hit);
  Cache::Stats s = cache.stats();
  EXPECT_EQ(s.entries, 1u);  // the small entry was not flushed for it
  EXPECT_EQ(s.bytes, 60u);
  EXPECT_EQ(s.evictions, 0u);
  EXPECT_TRUE(cache.get_or_build(1, b.make(1, 60)).hit);
  EXPECT_FALSE(cache.get_or_build(2, b.make(2, 101)).hit);  // built again
  EXPECT_EQ(b.calls, 3);
}

TEST(LruCache, EntriesSurviveEvictionWhileHeld) {
  Cache cache(100);
  Builder b;
  std::shared_ptr<const Blob> held = cache.get_or_build(1, b.make(1, 60)).value;
  std::weak_ptr<const Blob> watch_held = held;
  std::weak_ptr<const Blob> watch_dropped = cache.get_or_build(2, b.make(2, 60)).value;  // evicts 1
  EXPECT_EQ(cache.stats().evictions, 1u);
  ASSERT_FALSE(watch_held.expired());
  EXPECT_EQ(held->id, 1);
  EXPECT_EQ(held->size, 60u);
  held.reset();
  EXPECT_TRUE(watch_held.expired());  // released with its last holder

  cache.get_or_build(3, b.make(3, 60));  // evicts 2, which nobody holds
  EXPECT_TRUE(watch_dropped.expired());
}

TEST(LruCache, ClearDropsEntriesButKeepsCounters) {
  Cache cache(1000);
  Builder b;
  auto held = cache.get_or_build(1, b.make(1, 10)).value;
  cache.get_or_build(2, b.make(2, 10));
  cache.clear();
  Cache::Stats s = cache.stats();
  EXPECT_EQ(s.entries, 0u);
  EXPECT_EQ(s.bytes, 0u);
  EXPECT_EQ(s.misses, 2u);
  EXPECT_EQ(held->id, 1);
  EXPECT_FALSE(cache.get_or_build(1, b.make(1, 10)).hit);
  EXPECT_EQ(b.calls, 3);
}

TEST(LruCache, BuildExceptionPropagatesAndIsNotCached) {
  Cache cache(1000);
  int calls = 0;
  const auto failing = [&]() -> Blob {
    ++calls;
    throw std::runtime_error("no basis");
  };
  EXPECT_THROW(cache.get_or_build(7, failing), std::runtime_error);
  EXPECT_THROW(cache.get_or_build(7, failing), std::runtime_error);  // not cached: tried again
  EXPECT_EQ(calls, 2);
  EXPECT_EQ(cache.stats().entries, 0u);
  EXPECT_EQ(cache.stats().bytes, 0u);

  const Cache::Lookup ok = cache.get_or_build(7, [] { return Blob{7, 5}; });
  EXPECT_FALSE(ok.hit);
  EXPECT_EQ(ok.value->id, 7);
  EXPECT_TRUE(cache.get_or_build(7, failing).hit);
  EXPECT_EQ(calls, 2);
}

TEST(LruCache, SingleFlightSameKeyBuildsOnce) {
  constexpr int kThreads = 8;
  Cache cache(1000);
  std::atomic<int> calls{0};
  const auto slow = [&] {
    ++calls;
    std::this_thread::sleep_for(50ms);
    return Blob{42, 10};
  };
  std::vector<Cache::Lookup> results(kThreads);
  std::latch start(kThreads);
  std::vector<std::thread> threads;
  for (int i = 0; i < kThreads; ++i)
    threads.emplace_back([&, i] {
      start.arrive_and_wait();
      results[i] = cache.get_or_build(42, slow);
    });
  for (auto& t : threads) t.join();

  EXPECT_EQ(calls, 1);
  int builders = 0;
  for (const auto& r : results) {
    ASSERT_TRUE(r.value);
    EXPECT_EQ(r.value.get(), results[0].value.get());
    if (!r.hit) {
      ++builders;
      EXPECT_GE(r.build_seconds, 0.05);
    } else {
      EXPECT_EQ(r.build_seconds, 0.0);
    }
  }
  EXPECT_EQ(builders, 1);
  const Cache::Stats s = cache.stats();
  EXPECT_EQ(s.misses, 1u);
  EXPECT_EQ(s.hits, static_cast<std::uint64_t>(kThreads - 1));
  EXPECT_EQ(s.entries, 1u);
}

TEST(LruCache, SingleFlightExceptionReachesEveryWaiter) {
  constexpr int kThreads = 6;
  Cache cache(1000);
  std::atomic<int> calls{0}, arrived{0}, failures{0};
  // The build waits until every thread is about to ask, then long enough for all of them to
  // be waiting on it, then fails.
  const auto failing = [&]() -> Blob {
    ++calls;
    while (arrived < kThreads) std::this_thread::yield();
    std::this_thread::sleep_for(100ms);
    throw std::runtime_error("bad topology");
  };
  std::vector<std::string> messages(kThreads);
  // Every waiter receives the same exception object (as with std::shared_future). Its last
  // holder frees it through libstdc++'s reference count, which ThreadSanitizer cannot see
  // (libstdc++ is not instrumented); leaving the catch blocks together gives it an ordering it
  // can see, so that a TSan run stays clean.
  std::latch done(kThreads);
  std::vector<std::thread> threads;
  for (int i = 0; i < kThreads; ++i)
    threads.emplace_back([&, i] {
      ++arrived;
      try {
        cache.get_or_build(3, failing);
        done.arrive_and_wait();
      } catch (const std::runtime_error& e) {
        ++failures;
        messages[i] = e.what();
        done.arrive_and_wait();
      }
    });
  for (auto& t : threads) t.join();
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(failures, kThreads);
  for (const auto& m : messages) EXPECT_EQ(m, "bad topology");
  EXPECT_EQ(cache.stats().entries, 0u);
  EXPECT_FALSE(cache.get_or_build(3, [] { return Blob{3, 1}; }).hit);  // nothing was cached
}

/// A builder whose own job is cancelled (InterruptedError) leaves no entry, and a thread
/// waiting for that build is not handed the other job's cancellation: it builds the entry itself.
TEST(LruCache, InterruptedBuildLeavesNothingAndItsWaiterBuildsItself) {
  Cache cache(1000);
  std::atomic<bool> waiting{false};
  std::atomic<int> calls{0};
  std::thread builder([&] {
    EXPECT_THROW(cache.get_or_build(7,
                                    [&]() -> Blob {
                                      ++calls;
                                      while (!waiting) std::this_thread::yield();
                                      std::this_thread::sleep_for(50ms);  // the waiter is waiting by now
                                      throw InterruptedError(InterruptCause::Cancelled);
                                    }),
                 InterruptedError);
  });
  while (calls == 0) std::this_thread::yield();
  waiting = true;
  const Cache::Lookup lookup = cache.get_or_build(7, [&] {
    ++calls;
    return Blob{7, 10};
  });
  builder.join();
  ASSERT_TRUE(lookup.value);
  EXPECT_EQ(lookup.value->id, 7);
  EXPECT_EQ(calls, 2);
  EXPECT_EQ(cache.stats().entries, 1u);
  EXPECT_TRUE(cache.get_or_build(7, [] { return Blob{7, 10}; }).hit);
}

TEST(LruCache, DifferentKeysBuildInParallel) {
  constexpr int kThreads = 4;
  constexpr auto kBuild = 100ms;
  Cache cache(1000);
  std::atomic<int> running{0}, max_running{0};
  std::latch start(kThreads);
  std::vector<std::thread> threads;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < kThreads; ++i)
    threads.emplace_back([&, i] {
      start.arrive_and_wait();
      const auto r = cache.get_or_build(i, [&, i] {
        const int now = ++running;
        int seen = max_running;
        while (now > seen && !max_running.compare_exchange_weak(seen, now)) {
        }
        std::this_thread::sleep_for(kBuild);  // sleeps: no CPU, so even a loaded machine overlaps
        --running;
        return Blob{i, 10};
      });
      EXPECT_FALSE(r.hit);
      EXPECT_EQ(r.value->id, i);
    });
  for (auto& t : threads) t.join();
  const double elapsed = seconds_since(t0);
  const double serial = kThreads * std::chrono::duration<double>(kBuild).count();
  EXPECT_GE(max_running, 2);  // builds overlapped: the lock is not held while building
  EXPECT_LT(elapsed, 0.8 * serial) << "elapsed " << elapsed << " s, serial " << serial << " s";
  EXPECT_EQ(cache.stats().misses, static_cast<std::uint64_t>(kThreads));
  EXPECT_EQ(cache.stats().entries, static_cast<std::size_t>(kThreads));
}

}  // namespace
}  // namespace subflow
