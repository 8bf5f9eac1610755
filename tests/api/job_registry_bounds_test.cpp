// Issue 14: the registry's ids, its memory of finished jobs and each job's metrics memory.
#include "api/job_registry.h"

#include <gtest/gtest.h>

#include <bit>
#include <filesystem>
#include <set>
#include <thread>

#include "api/job_runner.h"
#include "api/random_id.h"
#include "engine/io/read_file.h"

namespace subflow {
namespace {

namespace fs = std::filesystem;

Job small_job(const std::string& name = "quad") {
  return parse_job_text(R"({"name":")" + name + R"(","mesh":{"vertices":[[0,0,0],[1,0,0],[1,1,0],[0,1,0]],"faces":[[0,1,2,3]]}})");
}

StepMetrics row(int step) {
  StepMetrics m;
  m.step = step;
  m.time = step * 0.01;
  m.time_step = 0.01;
  m.area = 1.0 / (1 + step);
  m.willmore_energy = 12.5 + step;
  if (step % 2) m.volume = 0.25 * step;
  m.seconds_step = 1e-4;
  m.quadrature_level = 2;
  return m;
}

std::size_t files_in(const fs::path& dir) {
  std::size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}

/// A fresh directory under the build tree for spill files.
fs::path scratch_dir(const std::string& name) {
  const fs::path dir = fs::path(SUBFLOW_BINARY_DIR) / ("registry_test_" + name);
  fs::remove_all(dir);
  return dir;
}

// Issue 14, reproducer: ids came from mt19937_64 seeded with 32 bits; after 312 ids the next
// were predicted and a job was read and deleted by its predicted id.
TEST(JobIds, Are128BitsOfLowerCaseHexAndNeverRepeat) {
  std::set<std::string> seen;
  std::size_t ones = 0;
  for (int i = 0; i < 20000; ++i) {
    const std::string id = random_id();
    ASSERT_EQ(id.size(), 32u);
    for (char c : id) ASSERT_TRUE((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f')) << id;
    EXPECT_TRUE(seen.insert(id).second) << id;
    for (char c : id) ones += std::popcount(static_cast<unsigned>(c <= '9' ? c - '0' : c - 'a' + 10));
  }
  // Every bit is random: half of the 2.56 million are set, to within 0.5% (about 16 sigma).
  EXPECT_NEAR(static_cast<double>(ones) / (20000.0 * 128), 0.5, 0.005);
  JobRegistry registry;
  const auto id = registry.submit(small_job());
  ASSERT_TRUE(id);
  EXPECT_EQ(id->size(), 32u);
}

// Issue 14, reproducer: only 1000 finished jobs were kept, so 1300 tiny jobs evicted everyone's
// results long before their time-to-live. Now the budget is bytes, and they fit many times over.
TEST(JobRegistry, ThirteenHundredTinyJobsForgetNothing) {
  JobRegistry registry;
  BasisCache cache(64u << 20);
  std::vector<std::string> ids;
  for (int i = 0; i < 1300; ++i) {
    ids.push_back(*registry.submit(small_job()));
    run_job(registry, *registry.take_next(), cache, {});
  }
  registry.sweep();
  for (const std::string& id : ids) ASSERT_EQ(registry.result(id).kind, ResultLookup::Kind::Ready) << id;
  const RegistrySnapshot s = registry.snapshot();
  EXPECT_EQ(s.forgotten, 0u);
  EXPECT_EQ(s.jobs_by_state.at(JobState::Succeeded), 1300u);
  EXPECT_GT(s.finished_bytes, 1300u * 1000);  // each record counts its status, events and surface
  EXPECT_LT(s.finished_bytes, registry.limits().finished_jobs_bytes / 20);
  std::printf("[ registry ] a finished tiny job is counted as %zu bytes\n", s.finished_bytes / 1300);
}

/// Runs a small job to success and returns its id.
std::string run_small(JobRegistry& registry, BasisCache& cache) {
  const std::string id = *registry.submit(small_job());
  run_job(registry, *registry.take_next(), cache, {});
  return id;
}

TEST(JobRegistry, FinishedJobsAreForgottenOldestFirstBeyondTheByteBudget) {
  BasisCache cache(64u << 20);
  std::size_t one = 0;
  {
    JobRegistry probe;
    run_small(probe, cache);
    one = probe.snapshot().finished_bytes;
  }
  RegistryLimits limits;
  limits.finished_jobs_bytes = one * 7 / 2;  // room for three
  JobRegistry registry(limits);
  std::vector<std::string> ids;
  for (int i = 0; i < 5; ++i) ids.push_back(run_small(registry, cache));
  EXPECT_FALSE(registry.status(ids[0]));
  EXPECT_FALSE(registry.status(ids[1]));
  for (int i = 2; i < 5; ++i) EXPECT_EQ(registry.result(ids[i]).kind, ResultLookup::Kind::Ready);
  EXPECT_EQ(registry.snapshot().forgotten, 2u);
  EXPECT_LE(registry.snapshot().finished_bytes, limits.finished_jobs_bytes);
  EXPECT_EQ(registry.list(10, std::nullopt).size(), 3u);
}

TEST(JobRegistry, TheNewestFinishedJobIsKeptEvenAboveTheBudget) {
  RegistryLimits limits;
  limits.finished_jobs_bytes = 1;
  JobRegistry registry(limits);
  BasisCache cache(64u << 20);
  const std::string a = run_small(registry, cache);
  EXPECT_EQ(registry.result(a).kind, ResultLookup::Kind::Ready);  // its client can still fetch it
  const std::string b = run_small(registry, cache);
  EXPECT_FALSE(registry.status(a));
  EXPECT_EQ(registry.result(b).kind, ResultLookup::Kind::Ready);
  // Queued jobs are never forgotten (nor running ones: only final records are counted).
  const std::string c = *registry.submit(small_job());
  const auto ticket = registry.take_next();
  const std::string queued = *registry.submit(small_job());
  run_job(registry, *ticket, cache, {});
  EXPECT_FALSE(registry.status(b));
  EXPECT_EQ(registry.result(c).kind, ResultLookup::Kind::Ready);
  EXPECT_EQ(registry.status(queued)->at("state"), "queued");
}

/// Submits a job, marks it running and feeds it `rows` synthetic metrics rows, then finishes it.
std::string run_synthetic(JobRegistry& registry, int rows) {
  const std::string id = *registry.submit(small_job());
  registry.take_next();
  for (int i = 0; i < rows; ++i) registry.on_metrics(id, row(i));
  RunOutcome outcome;
  outcome.stop = StopReason::MaxSteps;
  registry.finish(id, outcome);
  return id;
}

// The SSE wire stays as it was: event ids 1, 2, 3, ... with the state texts where they were and
// every metrics event's data the JSON of its row, whether the row is in memory or spilled.
TEST(JobRegistry, MetricsEventsAreMadeFromRowsInMemoryAndSpilled) {
  RegistryLimits limits;
  limits.job_metrics_memory_bytes = 10 * sizeof(MetricsRecord);
  limits.spill_directory = scratch_dir("events").string();
  JobRegistry registry(limits);
  const int n = 1000;
  const std::string id = run_synthetic(registry, n);
  EXPECT_EQ(files_in(limits.spill_directory), 1u);
  const EventBatch all = registry.events_after(id, 0, 5000);
  ASSERT_EQ(all.events.size(), n + 4u);
  EXPECT_TRUE(all.complete);
  for (std::size_t i = 0; i < all.events.size(); ++i) ASSERT_EQ(all.events[i].id, i + 1);
  EXPECT_EQ(all.events[0].type, "state");
  EXPECT_EQ(all.events[1].type, "state");
  for (int i = 0; i < n; ++i) {
    ASSERT_EQ(all.events[2 + i].type, "metrics");
    ASSERT_EQ(all.events[2 + i].data, metrics_event_json(row(i)).dump());
  }
  EXPECT_EQ(all.events[n + 2].type, "state");
  EXPECT_EQ(all.events[n + 3].type, "done");
  // Resume from every point in small batches: the same events, none lost or repeated.
  for (std::uint64_t after : {0u, 1u, 2u, 3u, 500u, 997u, 1001u, 1002u, 1003u, 1004u}) {
    std::vector<JobEvent> got;
    EventBatch batch;
    do {
      batch = registry.events_after(id, got.empty() ? after : got.back().id, 7);
      got.insert(got.end(), batch.events.begin(), batch.events.end());
    } while (!batch.complete);
    ASSERT_EQ(got.size(), all.events.size() - after) << after;
    for (std::size_t i = 0; i < got.size(); ++i) {
      EXPECT_EQ(got[i].id, all.events[after + i].id);
      EXPECT_EQ(got[i].data, all.events[after + i].data);
    }
  }
  EXPECT_TRUE(registry.events_after(id, 5000).events.empty());
  EXPECT_EQ(registry.metrics(id)->log->memory_bytes(), 0u);  // a finished long history is all in its file
  const auto history = *registry.history(id);
  ASSERT_EQ(history.size(), static_cast<std::size_t>(n));
  EXPECT_EQ(history[777].willmore_energy, row(777).willmore_energy);
  EXPECT_EQ(registry.status(id)->at("progress").at("step"), n - 1);
  registry.on_metrics(id, row(n));  // after the end: ignored
  EXPECT_EQ(registry.events_after(id, 0, 5000).events.size(), n + 4u);
}

TEST(JobRegistry, ForgottenJobsRemoveTheirSpillFiles) {
  RegistryLimits limits;
  limits.job_metrics_memory_bytes = 10 * sizeof(MetricsRecord);
  limits.spill_directory = scratch_dir("forget").string();
  limits.finished_jobs_spill_bytes = 150 * sizeof(MetricsRecord);  // one job's spill
  JobRegistry registry(limits);
  const std::string a = run_synthetic(registry, 100);
  EXPECT_EQ(files_in(limits.spill_directory), 1u);
  EXPECT_GT(registry.snapshot().finished_spill_bytes, 80 * sizeof(MetricsRecord));
  const std::string b = run_synthetic(registry, 100);  // over the spill budget: `a` goes
  EXPECT_FALSE(registry.status(a));
  EXPECT_TRUE(registry.status(b));
  EXPECT_EQ(files_in(limits.spill_directory), 1u);
  EXPECT_EQ(registry.history(b)->size(), 100u);
}

TEST(JobRegistry, LiveReadersGetEveryEventOnceWhileTheWorkerSpills) {
  RegistryLimits limits;
  limits.job_metrics_memory_bytes = 32 * sizeof(MetricsRecord);
  JobRegistry registry(limits);
  const std::string id = *registry.submit(small_job());
  registry.take_next();
  const int n = 20000;
  std::thread worker([&] {
    for (int i = 0; i < n; ++i) registry.on_metrics(id, row(i));
    RunOutcome outcome;
    outcome.stop = StopReason::MaxSteps;
    registry.finish(id, outcome);
  });
  std::uint64_t last = 0;
  int next_row = 0;
  for (;;) {
    const EventBatch batch = registry.wait_events(id, last, std::chrono::milliseconds(1000), 256);
    for (const JobEvent& e : batch.events) {
      ASSERT_EQ(e.id, last + 1);
      last = e.id;
      if (e.type == "metrics") {
        ASSERT_EQ(nlohmann::json::parse(e.data).at("step"), next_row++);
      }
    }
    if (batch.complete) break;
  }
  worker.join();
  EXPECT_EQ(next_row, n);
  EXPECT_EQ(last, n + 4u);
}

// Reproducer 3 with the engine: a run that never converges, stopped by the time limit, spills
// beyond its metrics budget and keeps every row.
TEST(JobRunner, ARunThatNeverConvergesKeepsItsWholeHistoryInBoundedMemory) {
  RegistryLimits limits;
  limits.job_metrics_memory_bytes = 16u << 10;  // 146 rows
  JobRegistry registry(limits);
  BasisCache cache(256u << 20);
  Job slow = parse_job_text(read_file(SUBFLOW_SOURCE_DIR "/examples/catenoid.json"));
  slow.flow.max_steps = 1000000;
  slow.flow.stop = StopRule::Displacement;
  slow.flow.tolerance = 1e-300;
  const auto id = registry.submit(slow);
  RunSettings settings;
  settings.time_limit = std::chrono::milliseconds(1500);
  run_job(registry, *registry.take_next(), cache, settings);
  const auto status = *registry.status(*id);
  EXPECT_EQ(status.at("stop_reason"), "time_limit");
  const auto view = *registry.metrics(*id);
  EXPECT_EQ(view.rows, status.at("progress").at("step").get<std::size_t>() + 2);  // step 0 .. n, the finer row
  EXPECT_LE(view.log->memory_bytes(), limits.job_metrics_memory_bytes);
  if (view.rows > view.log->memory_rows_limit()) {
    EXPECT_GT(view.log->spilled_bytes(), 0u);
  }
  const auto history = *registry.history(*id);
  for (std::size_t i = 0; i + 1 < history.size(); ++i) ASSERT_EQ(history[i].step, static_cast<int>(i));
  std::printf("[ registry ] %zu rows in 1.5 s: %zu bytes in memory, %zu spilled\n", view.rows, view.log->memory_bytes(),
              view.log->spilled_bytes());
}

TEST(JobRegistry, ARowThatCannotBeSpilledFailsTheRun) {
  RegistryLimits limits;
  limits.job_metrics_memory_bytes = 4 * sizeof(MetricsRecord);
  limits.spill_directory = "/proc/subflow-cannot-make-this";
  JobRegistry registry(limits);
  const std::string id = *registry.submit(small_job());
  registry.take_next();
  for (int i = 0; i < 4; ++i) registry.on_metrics(id, row(i));
  EXPECT_THROW(registry.on_metrics(id, row(4)), std::system_error);  // run_job turns it into failed
  EXPECT_EQ(registry.history(id)->size(), 4u);
  EXPECT_EQ(registry.events_after(id, 0).events.size(), 6u);
}

}  // namespace
}  // namespace subflow
