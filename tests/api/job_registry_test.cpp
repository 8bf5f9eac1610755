#include "api/job_registry.h"

#include <gtest/gtest.h>

#include <thread>

#include "api/job_runner.h"
#include "engine/io/read_file.h"

namespace subflow {
namespace {

using namespace std::chrono_literals;


Job small_job(const std::string& name = "quad") {
  return parse_job_text(R"({"name":")" + name + R"(","mesh":{"vertices":[[0,0,0],[1,0,0],[1,1,0],[0,1,0]],"faces":[[0,1,2,3]]}})");
}

TEST(JobRegistry, SubmitQueuesWithStatusAndFirstEvent) {
  JobRegistry registry;
  const auto id = registry.submit(small_job("first"));
  ASSERT_TRUE(id);
  const auto status = registry.status(*id);
  ASSERT_TRUE(status);
  EXPECT_EQ(status->at("id"), *id);
  EXPECT_EQ(status->at("name"), "first");
  EXPECT_EQ(status->at("state"), "queued");
  EXPECT_TRUE(status->at("started_at").is_null());
  EXPECT_TRUE(status->at("finished_at").is_null());
  EXPECT_TRUE(status->at("stop_reason").is_null());
  EXPECT_TRUE(status->at("cache").is_null());
  EXPECT_TRUE(status->at("error").is_null());
  EXPECT_EQ(status->at("links").at("self"), "/v1/jobs/" + *id);
  EXPECT_EQ(status->at("links").at("events"), "/v1/jobs/" + *id + "/events");
  EXPECT_EQ(status->at("links").at("result"), "/v1/jobs/" + *id + "/result");
  EXPECT_EQ(status->at("progress").at("step"), 0);
  const std::string created = status->at("created_at");
  EXPECT_EQ(created.size(), 24u);  // 2024-05-01T12:00:00.123Z
  EXPECT_EQ(created.back(), 'Z');
  const EventBatch batch = registry.events_after(*id, 0);
  ASSERT_EQ(batch.events.size(), 1u);
  EXPECT_EQ(batch.events[0].id, 1u);
  EXPECT_EQ(batch.events[0].type, "state");
  EXPECT_EQ(nlohmann::json::parse(batch.events[0].data).at("state"), "queued");
  EXPECT_FALSE(batch.complete);
  EXPECT_FALSE(registry.status("nope"));
}

TEST(JobRegistry, RunToSuccessLogsStateMetricsDone) {
  JobRegistry registry;
  BasisCache cache(64u << 20);
  const auto id = registry.submit(small_job());
  auto ticket = registry.take_next();
  ASSERT_TRUE(ticket);
  EXPECT_EQ(ticket->id, *id);
  EXPECT_EQ(registry.status(*id)->at("state"), "running");
  run_job(registry, *ticket, cache, {});
  const auto status = *registry.status(*id);
  EXPECT_EQ(status.at("state"), "succeeded");
  EXPECT_EQ(status.at("stop_reason"), "converged");
  EXPECT_FALSE(status.at("finished_at").is_null());
  EXPECT_FALSE(status.at("cache").at("hit"));
  EXPECT_FALSE(status.at("cache").at("key").get<std::string>().empty());
  EXPECT_TRUE(status.at("last_metrics").is_object());
  const EventBatch batch = registry.events_after(*id, 0);
  EXPECT_TRUE(batch.complete);
  std::vector<std::string> types;
  for (std::size_t i = 0; i < batch.events.size(); ++i) {
    EXPECT_EQ(batch.events[i].id, i + 1);
    types.push_back(batch.events[i].type);
  }
  // queued, running, step 0, the final row, succeeded, done
  EXPECT_EQ(types, (std::vector<std::string>{"state", "state", "metrics", "metrics", "state", "done"}));
  EXPECT_EQ(nlohmann::json::parse(batch.events.back().data).at("state"), "succeeded");
  // Resume after the 4th event: only what is missing.
  const EventBatch rest = registry.events_after(*id, 4);
  ASSERT_EQ(rest.events.size(), 2u);
  EXPECT_EQ(rest.events[0].id, 5u);
  EXPECT_TRUE(rest.complete);
  // A second run of the same topology hits the cache.
  const auto id2 = registry.submit(small_job());
  run_job(registry, *registry.take_next(), cache, {});
  EXPECT_TRUE(registry.status(*id2)->at("cache").at("hit"));
  EXPECT_EQ(registry.status(*id2)->at("cache").at("key"), status.at("cache").at("key"));
  const ResultLookup result = registry.result(*id);
  ASSERT_EQ(result.kind, ResultLookup::Kind::Ready);
  const auto glb = result.result->render(OutputFormat::Glb, SurfaceKind::Limit, 2);
  EXPECT_EQ(glb->substr(0, 4), "glTF");
  EXPECT_EQ(result.result->render(OutputFormat::Glb, SurfaceKind::Limit, 2), glb);  // memoised
}

/// A job run with RunSettings::threads = 2 (subflow serve --job-threads 2) succeeds with the
/// energy of the one-thread run, to what the linear solver's tolerance leaves.
TEST(JobRegistry, JobThreadsRunTheSameFlow) {
  nlohmann::json vertices = nlohmann::json::array(), faces = nlohmann::json::array();
  const int n = 6;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) vertices.push_back({i / double(n), j / double(n), 0.1 * ((i * 7 + j * 3) % 5) / 5.0});
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i;
      faces.push_back({a, a + 1, a + n + 2, a + n + 1});
    }
  const nlohmann::json job = {{"name", "bumpy"},
                              {"mesh", {{"vertices", vertices}, {"faces", faces}}},
                              {"flow", {{"type", "willmore"}, {"time_step", 1e-3}, {"max_steps", 5}}}};
  double energy[2] = {0, 0};
  for (int threads : {1, 2}) {
    JobRegistry registry;
    BasisCache cache(64u << 20);
    const auto id = registry.submit(parse_job_text(job.dump()));
    RunSettings settings;
    settings.threads = threads;
    run_job(registry, *registry.take_next(), cache, settings);
    const auto status = *registry.status(*id);
    ASSERT_EQ(status.at("state"), "succeeded") << status.dump();
    energy[threads - 1] = status.at("last_metrics").at("willmore_energy");
  }
  EXPECT_GT(energy[0], 0);
  // The runs differ only in rounding and in when the kept-factor solver refactors (it decides
  // by measured time), each solve to a residual of 1e-10: measured 1.6e-9 apart under ASan.
  EXPECT_NEAR(energy[0], energy[1], 1e-8 * energy[0]);
}

TEST(JobRegistry, BoundedFifoQueueRefusesWhenFullAndLosesNothing) {
  JobRegistry registry(RegistryLimits(2, std::chrono::seconds(60)));
  const auto a = registry.submit(small_job("a"));
  const auto b = registry.submit(small_job("b"));
  EXPECT_FALSE(registry.submit(small_job("c")));
  EXPECT_EQ(registry.snapshot().rejected, 1u);
  EXPECT_EQ(registry.queue_depth(), 2u);
  EXPECT_EQ(registry.take_next()->id, *a);
  const auto c = registry.submit(small_job("c"));  // a place is free again
  ASSERT_TRUE(c);
  EXPECT_EQ(registry.take_next()->id, *b);
  EXPECT_EQ(registry.take_next()->id, *c);
}

TEST(JobRegistry, CancelQueuedRunningAndFinished) {
  JobRegistry registry;
  BasisCache cache(64u << 20);
  const auto a = registry.submit(small_job("a"));
  const auto b = registry.submit(small_job("b"));
  EXPECT_EQ(registry.cancel(*b), JobState::Cancelled);  // queued: removed
  EXPECT_EQ(registry.queue_depth(), 1u);
  EXPECT_EQ(registry.status(*b)->at("stop_reason"), "cancelled");
  EXPECT_TRUE(registry.events_after(*b, 0).complete);
  auto ticket = registry.take_next();
  EXPECT_EQ(ticket->id, *a);
  EXPECT_EQ(registry.cancel(*a), JobState::Running);  // running: flag set
  EXPECT_TRUE(ticket->cancel->load());
  RunOutcome outcome;
  outcome.state = JobState::Cancelled;
  outcome.stop = StopReason::Cancelled;
  registry.finish(*a, outcome);
  EXPECT_EQ(registry.wait_final(*a, 10ms), JobState::Cancelled);
  EXPECT_EQ(registry.result(*a).kind, ResultLookup::Kind::NoResult);
  // Finished: result deleted.
  const auto c = registry.submit(small_job("c"));
  run_job(registry, *registry.take_next(), cache, {});
  EXPECT_EQ(registry.result(*c).kind, ResultLookup::Kind::Ready);
  EXPECT_EQ(registry.cancel(*c), JobState::Succeeded);
  EXPECT_EQ(registry.result(*c).kind, ResultLookup::Kind::Expired);
  EXPECT_FALSE(registry.cancel("unknown"));
}

TEST(JobRegistry, ListNewestFirstWithLimitAndState) {
  JobRegistry registry;
  const auto a = registry.submit(small_job("a"));
  const auto b = registry.submit(small_job("b"));
  const auto c = registry.submit(small_job("c"));
  registry.cancel(*b);
  const auto all = registry.list(10, std::nullopt);
  ASSERT_EQ(all.size(), 3u);
  EXPECT_EQ(all[0].at("id"), *c);
  EXPECT_EQ(all[2].at("id"), *a);
  EXPECT_EQ(registry.list(1, std::nullopt).size(), 1u);
  const auto cancelled = registry.list(10, JobState::Cancelled);
  ASSERT_EQ(cancelled.size(), 1u);
  EXPECT_EQ(cancelled[0].at("id"), *b);
}

TEST(JobRegistry, SweepExpiresResultsAfterTtl) {
  JobRegistry registry(RegistryLimits(4, std::chrono::seconds(10)));
  BasisCache cache(64u << 20);
  std::vector<std::string> ids;
  for (int i = 0; i < 3; ++i) {
    ids.push_back(*registry.submit(small_job()));
    run_job(registry, *registry.take_next(), cache, {});
  }
  EXPECT_EQ(registry.sweep(JobRegistry::Clock::now()), 0u);
  EXPECT_EQ(registry.result(ids[0]).kind, ResultLookup::Kind::Ready);
  const std::size_t with_results = registry.snapshot().finished_bytes;
  EXPECT_EQ(registry.sweep(JobRegistry::Clock::now() + std::chrono::seconds(11)), 3u);
  EXPECT_EQ(registry.result(ids[1]).kind, ResultLookup::Kind::Expired);
  EXPECT_EQ(registry.status(ids[1])->at("state"), "succeeded");
  EXPECT_EQ(registry.snapshot().expired, 3u);
  EXPECT_LT(registry.snapshot().finished_bytes, with_results);  // the surfaces are no longer counted
}

TEST(JobRegistry, SubscribersAreNotifiedAndWaitersWake) {
  JobRegistry registry;
  const auto id = registry.submit(small_job());
  std::atomic<int> calls{0};
  const auto token = registry.subscribe(*id, [&] { ++calls; });
  EXPECT_NE(token, 0u);
  EXPECT_EQ(registry.subscribe("unknown", [] {}), 0u);
  std::thread appender([&] {
    std::this_thread::sleep_for(20ms);
    registry.take_next();
  });
  const EventBatch batch = registry.wait_events(*id, 1, 5s);
  appender.join();
  ASSERT_EQ(batch.events.size(), 1u);
  EXPECT_EQ(batch.events[0].id, 2u);
  EXPECT_EQ(calls.load(), 1);
  registry.unsubscribe(*id, token);
  registry.cancel(*id);
  EXPECT_EQ(calls.load(), 1);
}

TEST(JobRegistry, CloseCancelsQueuedAndStopsTakers) {
  JobRegistry registry;
  const auto id = registry.submit(small_job());
  std::optional<RunTicket> taken = RunTicket{};
  registry.close();
  std::thread taker([&] { taken = registry.take_next(); });
  taker.join();
  EXPECT_FALSE(taken);
  EXPECT_EQ(registry.status(*id)->at("state"), "cancelled");
  EXPECT_FALSE(registry.submit(small_job()));
  EXPECT_TRUE(registry.closed());
}

TEST(JobRegistry, MetricsEventHasTheKeysOfApiMd) {
  StepMetrics m;
  m.step = 3;
  m.volume = 1.5;
  const nlohmann::json j = metrics_event_json(m);
  std::vector<std::string> keys;
  for (const auto& [k, v] : j.items()) keys.push_back(k);
  std::sort(keys.begin(), keys.end());
  EXPECT_EQ(keys, (std::vector<std::string>{"area", "max_abs_mean_curvature", "max_displacement", "quadrature_level", "seconds",
                                            "solver", "step", "time", "time_step", "volume", "willmore_energy"}));
  EXPECT_EQ(j.at("solver").size(), 2u);
  EXPECT_EQ(j.at("seconds").size(), 4u);
  m.volume.reset();
  EXPECT_FALSE(metrics_event_json(m).contains("volume"));
}

TEST(JobRegistry, CatenoidRunReportsEveryIterationAndTheHistogram) {
  JobRegistry registry;
  BasisCache cache(256u << 20);
  const auto id = registry.submit(parse_job_text(read_file(SUBFLOW_SOURCE_DIR "/examples/catenoid.json")));
  run_job(registry, *registry.take_next(), cache, {});
  const auto status = *registry.status(*id);
  EXPECT_EQ(status.at("state"), "succeeded");
  EXPECT_EQ(status.at("stop_reason"), "converged");
  const auto history = *registry.history(*id);
  ASSERT_GT(history.size(), 3u);
  EXPECT_EQ(history.front().step, 0);
  EXPECT_EQ(status.at("progress").at("step"), history.back().step);
  const RegistrySnapshot snap = registry.snapshot();
  EXPECT_EQ(snap.step_count, history.size() - 2);  // iterations only
  EXPECT_EQ(snap.step_buckets.back(), snap.step_count);
}

TEST(JobRunner, TimeLimitAndWillmoreCheck) {
  JobRegistry registry;
  BasisCache cache(256u << 20);
  Job slow = parse_job_text(read_file(SUBFLOW_SOURCE_DIR "/examples/catenoid.json"));
  slow.flow.max_steps = 1000000;
  slow.flow.stop = StopRule::Displacement;
  slow.flow.tolerance = 1e-300;
  const auto id = registry.submit(slow);
  // Long enough for the basis table and a few steps in a loaded parallel test run.
  run_job(registry, *registry.take_next(), cache, {std::chrono::milliseconds(1500)});
  EXPECT_EQ(registry.status(*id)->at("stop_reason"), "time_limit");
  EXPECT_EQ(registry.status(*id)->at("state"), "succeeded");
  // A limit that passes before the first step ends leaves no evolved surface: a failure.
  const auto early = registry.submit(slow);
  BasisCache cold(256u << 20);
  run_job(registry, *registry.take_next(), cold, {std::chrono::milliseconds(1)});
  EXPECT_EQ(registry.status(*early)->at("state"), "failed");
  EXPECT_EQ(registry.status(*early)->at("stop_reason"), "time_limit");
  EXPECT_NE(registry.status(*early)->at("error").at("detail").get<std::string>().find("before its first step"), std::string::npos);

  Job willmore = small_job();
  willmore.flow.type = FlowType::Willmore;
  try {
    check_flow_available(willmore);
    SUCCEED() << "the Willmore flow is available in this engine";
  } catch (const ProblemError& e) {
    EXPECT_EQ(e.problem().status, 422);
    EXPECT_EQ(e.problem().pointer, "/flow/type");
  }
  EXPECT_NO_THROW(check_flow_available(small_job()));
}

}  // namespace
}  // namespace subflow
