// Fork–join chunks (engine/core/parallel.h): every chunk runs once, the first failing chunk's
// error is the one reported, and cost-balanced bounds cover the items in order.
#include "engine/core/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace subflow {
namespace {

TEST(RunChunks, RunsEveryChunkOnceAndTheFirstOnTheCaller) {
  for (int chunks : {0, 1, 2, 5}) {
    std::vector<std::atomic<int>> runs(static_cast<std::size_t>(chunks));
    std::thread::id first;
    run_chunks(chunks, [&](int c) {
      ++runs[static_cast<std::size_t>(c)];
      if (c == 0) first = std::this_thread::get_id();
    });
    for (const auto& r : runs) EXPECT_EQ(r.load(), 1) << chunks;
    if (chunks > 0) {
      EXPECT_EQ(first, std::this_thread::get_id());
    }
  }
}

TEST(RunChunks, RethrowsTheLowestFailingChunkAfterAllHaveRun) {
  std::atomic<int> finished = 0;
  try {
    run_chunks(4, [&](int c) {
      ++finished;
      if (c >= 1) throw std::runtime_error("chunk " + std::to_string(c));
    });
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "chunk 1");
  }
  EXPECT_EQ(finished.load(), 4);
}

TEST(BalancedBounds, SplitsContiguousRangesOfAboutEqualCost) {
  const std::vector<double> cost{1, 1, 1, 1, 4};
  EXPECT_EQ(balanced_bounds(cost, 2), (std::vector<int>{0, 4, 5}));
  EXPECT_EQ(balanced_bounds(cost, 1), (std::vector<int>{0, 5}));
  const std::vector<double> even(10, 2.0);
  EXPECT_EQ(balanced_bounds(even, 3), (std::vector<int>{0, 3, 7, 10}));
  // More parts than items: empty ranges, still ordered and complete.
  const std::vector<int> b = balanced_bounds(std::vector<double>{5, 5}, 4);
  ASSERT_EQ(b.size(), 5u);
  EXPECT_EQ(b.front(), 0);
  EXPECT_EQ(b.back(), 2);
  for (std::size_t i = 1; i < b.size(); ++i) EXPECT_LE(b[i - 1], b[i]);
  EXPECT_EQ(balanced_bounds(std::vector<double>{}, 3), (std::vector<int>{0, 0, 0, 0}));
}

}  // namespace
}  // namespace subflow
