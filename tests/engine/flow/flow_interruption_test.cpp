// Cancellation and deadlines inside the long phases of a run (issue 14): a quadrature level 4
// basis-table build or step takes seconds, and the server waits about one for a cancelled job.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <iostream>
#include <thread>

#include "engine/core/interruption.h"
#include "engine/flow/basis_cache.h"
#include "engine/flow/flow_run.h"
#include "engine/mesh/build_topology.h"
#include "tests/corpus/corpus.h"

namespace subflow {
namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

/// The sheet of the report: 400 quads, bent so that the Willmore flow has work to do.
ControlMesh bent_sheet(int n) {
  ControlMesh m = corpus::quad_grid(n, n, 1.0);
  for (int v = 0; v < m.num_vertices(); ++v) m.positions(v, 2) = 0.2 * std::sin(3 * m.positions(v, 0)) * m.positions(v, 1);
  return m;
}

FlowOptions willmore_level(int k, int steps) {
  FlowOptions o;
  o.type = FlowType::Willmore;
  o.time_step = 1e-4;
  o.max_steps = steps;
  o.tolerance = 0;
  o.quadrature_level = k;
  return o;
}

/// Sets `flag` `after` from now, and records when.
struct DelayedCancel {
  std::atomic<bool> flag{false};
  Clock::time_point set_at{};
  std::jthread thread;
  explicit DelayedCancel(Clock::duration after) {
    thread = std::jthread([this, after] {
      std::this_thread::sleep_for(after);
      set_at = Clock::now();
      flag = true;
    });
  }
};

constexpr double kLatencyLimit = 0.2;  // seconds from the cancel to run_flow's return (issue 14)

TEST(FlowInterruption, CancelDuringALevel4BasisTableBuildStopsPromptly) {
  const ControlMesh m = bent_sheet(20);  // 400 quads
  const Topology t = build_topology(m);
  DelayedCancel cancel(300ms);  // the build takes seconds
  FlowContext context;
  context.cancel = &cancel.flag;
  const FlowResult r = run_flow(t, m.positions, willmore_level(4, 5), context);
  const double latency = seconds(Clock::now() - cancel.set_at);
  std::cout << "cancel during the level-4 basis-table build: stopped " << latency * 1e3 << " ms after the flag\n";
  EXPECT_EQ(r.stop, StopReason::Cancelled) << r.message;
  EXPECT_TRUE(r.history.empty());
  EXPECT_LT(latency, kLatencyLimit);
}

TEST(FlowInterruption, CancelDuringALevel4StepStopsPromptlyAndKeepsTheLastWholeStep) {
  const ControlMesh m = bent_sheet(20);
  const Topology t = build_topology(m);
  std::atomic<bool> cancel{false};
  Clock::time_point set_at{};
  std::jthread canceller;
  FlowContext context;
  context.cancel = &cancel;
  // Once step 1 is reported, cancel a little into step 2 (a level-4 step takes about a second).
  context.observer = [&](const StepMetrics& row) {
    if (row.step == 1)
      canceller = std::jthread([&] {
        std::this_thread::sleep_for(50ms);
        set_at = Clock::now();
        cancel = true;
      });
  };
  const FlowResult r = run_flow(t, m.positions, willmore_level(4, 50), context);
  const double latency = seconds(Clock::now() - set_at);
  std::cout << "cancel during a level-4 step: stopped " << latency * 1e3 << " ms after the flag, " << r.message << "\n";
  EXPECT_EQ(r.stop, StopReason::Cancelled) << r.message;
  EXPECT_LT(latency, kLatencyLimit);
  ASSERT_GE(r.history.size(), 2u);
}

TEST(FlowInterruption, DeadlineDuringTheBuildEndsAsTimeLimit) {
  const ControlMesh m = bent_sheet(20);
  const Topology t = build_topology(m);
  FlowContext context;
  context.deadline = Clock::now() + 300ms;
  const FlowResult r = run_flow(t, m.positions, willmore_level(4, 5), context);
  const double late = seconds(Clock::now() - *context.deadline);
  std::cout << "deadline during the level-4 build: stopped " << late * 1e3 << " ms after it\n";
  EXPECT_EQ(r.stop, StopReason::TimeLimit) << r.message;
  EXPECT_LT(late, kLatencyLimit);
}

/// The final figures one level finer (here k + 1 = 4: seconds of streamed table) stop too.
TEST(FlowInterruption, CancelDuringTheFinalFiguresStopsPromptly) {
  const ControlMesh m = bent_sheet(20);
  const Topology t = build_topology(m);
  // Cancel 100 ms after the step-0 row: the level-4 figures, which follow it at once, take
  // seconds (a delay from the start instead depended on how fast the level-3 table was built).
  std::atomic<bool> flag{false};
  std::atomic<Clock::rep> set_at{0};
  std::jthread canceller;
  FlowContext context;
  context.cancel = &flag;
  context.observer = [&](const StepMetrics& row) {
    if (row.step == 0 && !canceller.joinable())
      canceller = std::jthread([&] {
        std::this_thread::sleep_for(100ms);
        set_at = Clock::now().time_since_epoch().count();
        flag = true;
      });
  };
  const FlowResult r = run_flow(t, m.positions, willmore_level(3, 0), context);
  ASSERT_TRUE(canceller.joinable());
  canceller.join();
  const double latency = seconds(Clock::now() - Clock::time_point(Clock::duration(set_at.load())));
  std::cout << "cancel during the final figures: stopped " << latency * 1e3 << " ms after the flag, " << r.message << "\n";
  EXPECT_EQ(r.stop, StopReason::Cancelled) << r.message;
  EXPECT_LT(latency, kLatencyLimit);
}

/// A deadline that passes during the steps still gives final figures, at level k (the level
/// k+1 figures would take longer than the flow's own table did).
TEST(FlowInterruption, DeadlineDuringTheStepsGivesFinalFiguresAtLevelK) {
  const ControlMesh m = bent_sheet(12);
  const Topology t = build_topology(m);
  FlowContext context;
  const auto start = Clock::now();
  FlowOptions o = willmore_level(3, 100000);
  context.deadline = start + 1500ms;
  const FlowResult r = run_flow(t, m.positions, o, context);
  const double late = seconds(Clock::now() - *context.deadline);
  EXPECT_EQ(r.stop, StopReason::TimeLimit) << r.message;
  EXPECT_LT(late, kLatencyLimit) << r.message;
  EXPECT_EQ(r.final_metrics.quadrature_level, 3);
  EXPECT_GT(r.final_metrics.area, 0);
}

/// The shared cache: a job cancelled while building an entry leaves nothing behind, and a job
/// waiting for the same entry builds it itself instead of inheriting the cancellation.
TEST(FlowInterruption, CancelledCacheBuildLeavesNoEntryAndAWaitingJobFinishes) {
  const ControlMesh m = bent_sheet(20);
  const Topology t = build_topology(m);
  BasisCache cache(4ull << 30);
  FlowOptions o = willmore_level(3, 1);
  DelayedCancel cancel(150ms);
  CacheUse use_a, use_b;
  FlowContext a, b;
  a.cancel = &cancel.flag;
  a.topology_provider = cached_topology(cache, use_a, &a);
  b.topology_provider = cached_topology(cache, use_b, &b);
  FlowResult ra, rb;
  std::jthread first([&] { ra = run_flow(t, m.positions, o, a); });
  std::this_thread::sleep_for(50ms);  // b asks while a builds
  rb = run_flow(t, m.positions, o, b);
  first.join();
  EXPECT_EQ(ra.stop, StopReason::Cancelled) << ra.message;
  EXPECT_EQ(rb.stop, StopReason::MaxSteps) << rb.message;
  EXPECT_EQ(cache.stats().entries, 1u);  // b's, whole
  EXPECT_EQ(rb.history.size(), 3u);      // step 0, step 1, the final row
}

// The cost of the checks in the build is measured in bench/ (BM_BasisTableInterruptible against
// BM_BasisTable), not here: a timed comparison in a parallel test run is noise.

}  // namespace
}  // namespace subflow
