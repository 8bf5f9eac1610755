// estimate_flow_bytes() against the measured peak of real runs (issue 14): at least the
// measured increase of the peak resident memory, at most about twice it.
#include "engine/flow/memory_estimate.h"

#include <gtest/gtest.h>
#include <malloc.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <iostream>
#include <string>

#include "engine/flow/flow_run.h"
#include "engine/mesh/build_topology.h"
#include "tests/corpus/corpus.h"
#include "tests/sanitizers.h"

namespace subflow {
namespace {

/// A field of /proc/self/status in bytes (VmRSS, VmHWM), or -1.
long long status_bytes(const std::string& field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(field + ":", 0) == 0) return std::stoll(line.substr(field.size() + 1)) * 1024;
  return -1;
}

/// The increase of the peak resident memory while `run` runs, measured in a forked child (so
/// that the peak starts from the child's memory at the fork and nothing is left behind).
/// -1 if the peak cannot be reset (clear_refs needs Linux 4.0).
template <class Run>
long long measured_peak_increase(Run run) {
  int pipe_fds[2];
  if (pipe(pipe_fds) != 0) return -1;
  const pid_t pid = fork();
  if (pid == 0) {
    close(pipe_fds[0]);
    long long increase = -1;
    // Free heap the parent kept (earlier tests) would serve the run without raising the
    // resident size: give it back first, so that the run's memory shows.
    malloc_trim(0);
    if (std::ofstream("/proc/self/clear_refs") << "5") {  // reset VmHWM to the current RSS
      const long long before = status_bytes("VmRSS");
      run();
      increase = status_bytes("VmHWM") - before;
    }
    [[maybe_unused]] const auto n = write(pipe_fds[1], &increase, sizeof increase);
    _exit(0);
  }
  close(pipe_fds[1]);
  long long increase = -1;
  if (read(pipe_fds[0], &increase, sizeof increase) != sizeof increase) increase = -1;
  close(pipe_fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  return increase;
}

ControlMesh bent_sheet(int n) {
  ControlMesh m = corpus::quad_grid(n, n, 1.0);
  for (int v = 0; v < m.num_vertices(); ++v) m.positions(v, 2) = 0.2 * std::sin(3 * m.positions(v, 0)) * m.positions(v, 1);
  return m;
}

struct Case {
  std::string name;
  ControlMesh mesh;
  FlowType type;
  int level;
};

TEST(FlowMemory, EstimateBoundsTheMeasuredPeakWithinTwice) {
  SKIP_MEMORY_MEASUREMENT_UNDER_ASAN();
  const std::vector<Case> cases = {
      {"400 quads, Willmore, k = 4", bent_sheet(20), FlowType::Willmore, 4},
      {"400 quads, Willmore, k = 2", bent_sheet(20), FlowType::Willmore, 2},
      {"400 quads, Willmore, k = 1", bent_sheet(20), FlowType::Willmore, 1},
      {"900 quads, Willmore, k = 1 (multigrid)", bent_sheet(30), FlowType::Willmore, 1},
      {"1600 quads, Willmore, k = 3", bent_sheet(40), FlowType::Willmore, 3},
      {"hybrid 24x16, MCF, k = 3", corpus::hybrid_sheet(24, 16, 1.0), FlowType::MeanCurvature, 3},
  };
  for (const Case& c : cases) {
    const Topology t = build_topology(c.mesh);
    FlowOptions o;
    o.type = c.type;
    o.time_step = c.type == FlowType::Willmore ? 1e-4 : 1e-3;
    o.max_steps = 2;
    o.tolerance = 0;
    o.quadrature_level = c.level;
    const long long measured = measured_peak_increase([&] { run_flow(t, c.mesh.positions, o); });
    if (measured < 0) GTEST_SKIP() << "cannot reset the peak resident memory here";
    const double estimate = static_cast<double>(estimate_flow_bytes(t, o));
    std::cout << c.name << ": measured " << measured / 1e6 << " MB, estimate " << estimate / 1e6 << " MB (x"
              << estimate / measured << ")\n";
    EXPECT_GE(estimate, measured) << c.name;
    EXPECT_LE(estimate, 2.0 * measured) << c.name;
  }
}

/// The job that hit bad_alloc: refused at submit by any per-job limit below its estimate.
TEST(FlowMemory, EstimateOfThe1600QuadLevel4Job) {
  const ControlMesh m = bent_sheet(40);
  FlowOptions o;
  o.type = FlowType::Willmore;
  o.quadrature_level = 4;
  const double estimate = static_cast<double>(estimate_flow_bytes(build_topology(m), o));
  std::cout << "1600 quads, Willmore, k = 4: estimate " << estimate / 1e6 << " MB\n";
  EXPECT_GT(estimate, 2.5e9);  // four times the 400-quad job's 0.77 GB
  EXPECT_LT(estimate, 4.5e9);
}

TEST(FlowMemory, WithoutALevelTheEstimateAssumesTheLargest) {
  const ControlMesh m = bent_sheet(10);
  const Topology t = build_topology(m);
  FlowOptions o;
  o.type = FlowType::Willmore;
  FlowOptions level4 = o;
  level4.quadrature_level = 4;
  EXPECT_EQ(estimate_flow_bytes(t, o), estimate_flow_bytes(t, level4));
  EXPECT_LT(estimate_flow_bytes(t, m.positions, o), estimate_flow_bytes(t, o) + 1);
}

}  // namespace
}  // namespace subflow
