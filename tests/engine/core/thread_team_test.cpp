// A caller and a kept helper thread (engine/core/thread_team.h): each step runs both halves
// once, the second always on the same other thread, errors come back in chunk order, and the
// team survives many short steps and sleeping between them.
#include "engine/core/thread_team.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

namespace subflow {
namespace {

TEST(ThreadTeam, RunsBothHalvesOnceTheSecondOnItsOwnKeptThread) {
  ThreadTeam team;
  std::thread::id helper;
  std::vector<int> sum(2, 0);
  for (int step = 0; step < 20000; ++step) {  // far more steps than a thread start would allow in time
    std::thread::id here, there;
    team.run([&](int half) {
      sum[static_cast<std::size_t>(half)] += step;
      (half == 0 ? here : there) = std::this_thread::get_id();
    });
    ASSERT_EQ(here, std::this_thread::get_id());
    ASSERT_NE(there, here);
    if (step == 0) helper = there;
    ASSERT_EQ(there, helper) << step;
  }
  const int expected = 20000 * 19999 / 2;
  EXPECT_EQ(sum[0], expected);
  EXPECT_EQ(sum[1], expected);
}

TEST(ThreadTeam, RethrowsTheCallersErrorFirstAndKeepsWorkingAfterwards) {
  ThreadTeam team;
  try {
    team.run([](int half) { throw std::runtime_error(half == 0 ? "first" : "second"); });
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "first");
  }
  try {
    team.run([](int half) {
      if (half == 1) throw std::runtime_error("second");
    });
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "second");
  }
  std::atomic<int> runs = 0;
  team.run([&](int) { ++runs; });
  EXPECT_EQ(runs.load(), 2);
}

TEST(ThreadTeam, WakesFromSleepAndStopsWhileAsleep) {
  std::atomic<int> runs = 0;
  {
    ThreadTeam team;
    team.run([&](int) { ++runs; });
    std::this_thread::sleep_for(std::chrono::milliseconds(50));  // the helper is past spinning, asleep
    team.run([&](int) { ++runs; });
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }  // destroyed asleep: must wake and join
  EXPECT_EQ(runs.load(), 4);
}

}  // namespace
}  // namespace subflow
