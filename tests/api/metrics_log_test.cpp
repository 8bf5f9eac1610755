#include "api/metrics_log.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <thread>
#include "tests/sanitizers.h"

namespace subflow {
namespace {

namespace fs = std::filesystem;

/// A row whose every field says which row it is.
StepMetrics row(int step) {
  StepMetrics m;
  m.step = step;
  m.time = step * 0.5;
  m.time_step = 0.5;
  m.area = 1 + step;
  m.willmore_energy = 2 + step;
  m.max_abs_mean_curvature = 3 + step;
  if (step % 3 == 0) m.volume = 4 + step;
  m.max_displacement = 5 + step;
  m.solver_iterations = step % 17;
  m.solver_residual = 1e-12 * step;
  m.seconds_assemble = 6 + step;
  m.seconds_solve = 7 + step;
  m.seconds_regularize = 8 + step;
  m.seconds_step = 9 + step;
  m.quadrature_level = 1 + step % 4;
  return m;
}

void expect_row(const StepMetrics& m, int step) {
  const StepMetrics want = row(step);
  ASSERT_EQ(m.step, step);
  EXPECT_EQ(m.time, want.time);
  EXPECT_EQ(m.time_step, want.time_step);
  EXPECT_EQ(m.area, want.area);
  EXPECT_EQ(m.willmore_energy, want.willmore_energy);
  EXPECT_EQ(m.max_abs_mean_curvature, want.max_abs_mean_curvature);
  EXPECT_EQ(m.volume, want.volume);
  EXPECT_EQ(m.max_displacement, want.max_displacement);
  EXPECT_EQ(m.solver_iterations, want.solver_iterations);
  EXPECT_EQ(m.solver_residual, want.solver_residual);
  EXPECT_EQ(m.seconds_assemble, want.seconds_assemble);
  EXPECT_EQ(m.seconds_solve, want.seconds_solve);
  EXPECT_EQ(m.seconds_regularize, want.seconds_regularize);
  EXPECT_EQ(m.seconds_step, want.seconds_step);
  EXPECT_EQ(m.quadrature_level, want.quadrature_level);
}

/// Resident set size of this process (/proc/self/statm), in bytes.
std::size_t rss_bytes() {
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  long pages = 0, resident = 0;
  if (f) {
    if (std::fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
    std::fclose(f);
  }
  return static_cast<std::size_t>(resident) * static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
}

std::size_t files_in(const fs::path& dir) {
  std::size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}

TEST(MetricsRecord, RoundTripsEveryFieldIn112Bytes) {
  EXPECT_EQ(sizeof(MetricsRecord), 112u);
  for (int step : {0, 1, 2, 3}) expect_row(MetricsRecord::from(row(step)).to_metrics(), step);
  EXPECT_FALSE(MetricsRecord::from(row(1)).to_metrics().volume);
  EXPECT_EQ(MetricsRecord::from(row(3)).to_metrics().volume, 7.0);
}

TEST(MetricsLog, SmallHistoryStaysInMemoryWithoutAFile) {
  auto dir = std::make_shared<SpillDirectory>();
  {
    MetricsLog log(4u << 20, dir);
    for (int i = 0; i < 100; ++i) log.append(row(i));
    EXPECT_EQ(log.size(), 100u);
    EXPECT_EQ(log.spilled_bytes(), 0u);
    EXPECT_LE(log.memory_bytes(), 128 * sizeof(MetricsRecord));  // grown by doubling, not by the budget
    const auto rows = log.read(10, 5);
    ASSERT_EQ(rows.size(), 5u);
    for (int i = 0; i < 5; ++i) expect_row(rows[i], 10 + i);
    EXPECT_EQ(log.read(98, 10).size(), 2u);  // clipped to what was appended
    EXPECT_TRUE(log.read(100, 10).empty());
  }
  EXPECT_EQ(dir->path(), "");  // no spill, no directory made
}

// Issue 14, reproducer 3: a 16-vertex job with max_steps 2^31-1 and tolerance 1e-300 ran ~29k
// steps/s at ~670 bytes a step (history rows and their SSE texts), ~11.7 GB by the time limit.
// Now a job's rows beyond the memory budget go to its spill file and all stay readable.
TEST(MetricsLog, TwoHundredThousandRowsHoldAtMostTheBudgetInMemoryAndReadBackWhole) {
  const std::size_t budget = 4u << 20;
  const int n = 200'000;
  auto dir = std::make_shared<SpillDirectory>();
  std::string file_dir;
  {
    const std::size_t rss_before = rss_bytes();
    MetricsLog log(budget, dir);
    std::size_t peak = 0;
    for (int i = 0; i < n; ++i) {
      log.append(row(i));
      if (i % 1000 == 0) peak = std::max(peak, log.memory_bytes());
    }
    peak = std::max(peak, log.memory_bytes());
    EXPECT_LE(peak, budget);
    // The process grew by about the budget, not by the 22.4 MB the rows take (the spill file's
    // pages are the kernel's page cache, not this process's memory).
    const std::size_t rss_growth = rss_bytes() - std::min(rss_bytes(), rss_before);
    if (!testing_support::kAddressSanitizer) {
      EXPECT_LT(rss_growth, budget + (4u << 20));
    }
    EXPECT_EQ(log.size(), static_cast<std::size_t>(n));
    const std::size_t in_memory = log.size() - log.spilled_bytes() / sizeof(MetricsRecord);
    EXPECT_LE(in_memory, log.memory_rows_limit());
    EXPECT_EQ(log.spilled_bytes() % sizeof(MetricsRecord), 0u);
    file_dir = dir->path();
    ASSERT_FALSE(file_dir.empty());
    EXPECT_EQ(files_in(file_dir), 1u);
    std::uintmax_t file_bytes = 0;
    for (const auto& e : fs::directory_iterator(file_dir)) file_bytes = e.file_size();
    EXPECT_EQ(file_bytes, log.spilled_bytes());
    int next = 0;
    log.for_each(0, log.size(), [&](const StepMetrics& m) {
      if (m.step != next || next % 9973 == 0) expect_row(m, next);
      ++next;
    });
    EXPECT_EQ(next, n);
    const auto across = log.read(log.spilled_bytes() / sizeof(MetricsRecord) - 3, 6);  // file, then memory
    ASSERT_EQ(across.size(), 6u);
    for (int i = 1; i < 6; ++i) EXPECT_EQ(across[i].step, across[0].step + i);
    std::printf("[ metrics ] %d rows: %zu bytes in memory (budget %zu, RSS grew %zu), %zu bytes on disk, %zu bytes a row\n", n,
                log.memory_bytes(), budget, rss_growth, log.spilled_bytes(), sizeof(MetricsRecord));
  }
  EXPECT_EQ(files_in(file_dir), 0u);  // the log removes its file
  dir.reset();
  EXPECT_FALSE(fs::exists(file_dir));  // the private directory goes with its owner
}

TEST(MetricsLog, ReleasingMemoryMovesALongHistoryToItsFileAndKeepsAShortOneInMemory) {
  auto dir = std::make_shared<SpillDirectory>();
  MetricsLog short_log(10 * sizeof(MetricsRecord), dir);
  for (int i = 0; i < 7; ++i) short_log.append(row(i));
  short_log.release_memory();
  EXPECT_EQ(short_log.spilled_bytes(), 0u);  // no file for a few rows
  EXPECT_GT(short_log.memory_bytes(), 0u);
  MetricsLog log(10 * sizeof(MetricsRecord), dir);
  for (int i = 0; i < 33; ++i) log.append(row(i));
  log.release_memory();
  EXPECT_EQ(log.memory_bytes(), 0u);
  EXPECT_EQ(log.spilled_bytes(), 33 * sizeof(MetricsRecord));
  for (int i = 33; i < 61; ++i) log.append(row(i));  // appending goes on from an odd boundary
  const auto rows = log.read(0, 100);
  ASSERT_EQ(rows.size(), 61u);
  for (int i = 0; i < 61; ++i) expect_row(rows[i], i);
}

TEST(MetricsLog, GivenDirectoryIsMadeAndKept) {
  const fs::path dir = fs::path(SUBFLOW_BINARY_DIR) / "metrics_log_test_spill";
  fs::remove_all(dir);
  {
    auto spill = std::make_shared<SpillDirectory>(dir.string());
    MetricsLog log(10 * sizeof(MetricsRecord), spill);
    for (int i = 0; i < 50; ++i) log.append(row(i));
    EXPECT_EQ(files_in(dir), 1u);
    EXPECT_EQ(fs::status(*fs::directory_iterator(dir)).permissions() & fs::perms::all,
              fs::perms::owner_read | fs::perms::owner_write);
  }
  EXPECT_TRUE(fs::exists(dir));
  EXPECT_EQ(files_in(dir), 0u);
  fs::remove_all(dir);
}

TEST(MetricsLog, ASpillThatFailsThrowsAndKeepsTheRowsItHas) {
  auto spill = std::make_shared<SpillDirectory>("/proc/subflow-cannot-make-this");
  MetricsLog log(4 * sizeof(MetricsRecord), spill);
  for (int i = 0; i < 4; ++i) log.append(row(i));
  EXPECT_THROW(log.append(row(4)), std::system_error);
  EXPECT_EQ(log.size(), 4u);
  EXPECT_LE(log.memory_bytes(), 4 * sizeof(MetricsRecord));
  const auto rows = log.read(0, 10);
  ASSERT_EQ(rows.size(), 4u);
  expect_row(rows[3], 3);
}

TEST(MetricsLog, ReadersSeeEveryRowInOrderWhileTheWriterSpills) {
  auto dir = std::make_shared<SpillDirectory>();
  MetricsLog log(64 * sizeof(MetricsRecord), dir);
  const int n = 50'000;
  std::atomic<bool> done{false};
  std::thread writer([&] {
    for (int i = 0; i < n; ++i) log.append(row(i));
    done = true;
  });
  std::size_t reads = 0;
  while (!done || reads == 0) {
    const std::size_t size = log.size();
    const std::size_t first = size > 300 ? size - 300 : 0;  // the boundary of file and memory moves
    int next = static_cast<int>(first);
    bool ordered = true;
    log.for_each(first, 300, [&](const StepMetrics& m) { ordered = ordered && m.step == next++; });
    ASSERT_TRUE(ordered) << "from " << first;
    ++reads;
  }
  writer.join();
  EXPECT_EQ(log.read(0, n).size(), static_cast<std::size_t>(n));
}

}  // namespace
}  // namespace subflow
