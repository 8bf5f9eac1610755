// Fork–join chunks (engine/core/parallel.h): every chunk runs once, on the caller for chunk 0,
// and the first failing chunk's error is the one reported.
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

}  // namespace
}  // namespace subflow
