// Tangential mesh regularisation (seed §4, ENGINE.md §7) on a ~5000-face hybrid sheet.
// Run: build/bench/regularization_bench (or --benchmark_filter=...). Reports, never asserts.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <random>

#include "engine/flow/regularization.h"
#include "engine/mesh/build_topology.h"
#include "tests/corpus/corpus.h"

namespace subflow {
namespace {

/// A wavy hybrid sheet of 5046 faces (58 x 58 cells, quads left, triangles right) whose free
/// vertices are jittered in the plane by ±0.3 cell before the lift, so every iteration has work.
struct Case {
  ControlMesh mesh;
  Topology topology;
  std::vector<char> fixed;
};

const Case& sheet_5k() {
  static const Case c = [] {
    Case s;
    const int n = 58;
    s.mesh = corpus::hybrid_sheet(n, n, 1.0);
    s.topology = build_topology(s.mesh);
    s.fixed = fixed_vertices(s.topology);
    std::mt19937 gen(2024);
    auto uniform = [&](double d) { return d * (2.0 * static_cast<double>(gen()) / 4294967296.0 - 1.0); };
    Points& X = s.mesh.positions;
    for (int v = 0; v < s.mesh.num_vertices(); ++v) {
      const double dx = uniform(0.3 / n), dy = uniform(0.3 / n);
      if (!s.fixed[v]) {
        X(v, 0) += dx;
        X(v, 1) += dy;
      }
      X(v, 2) = 0.05 * std::sin(8 * X(v, 0)) * std::cos(7 * X(v, 1));
    }
    return s;
  }();
  return c;
}

RegularizationOptions one_iteration(double tau) {
  RegularizationOptions o;
  o.enabled = true;
  o.time_step = tau;
  o.max_iterations = 1;
  return o;
}

void set_counters(benchmark::State& state, const RegularizationResult& r) {
  state.counters["faces"] = sheet_5k().topology.num_faces();
  state.counters["unknowns"] = 3.0 * Regularizer(sheet_5k().topology, sheet_5k().fixed).num_moving();
  state.counters["solver_its"] = r.solver_iterations;
}

/// Topology-only work: limit masks of the moving vertices, system pattern and value slots.
void BM_RegularizerSetup(benchmark::State& state) {
  const Case& c = sheet_5k();
  for (auto _ : state) {
    Regularizer reg(c.topology, c.fixed);
    benchmark::DoNotOptimize(reg.num_moving());
  }
  state.counters["faces"] = c.topology.num_faces();
}
BENCHMARK(BM_RegularizerSetup)->Unit(benchmark::kMillisecond);

/// One iteration with the topology work cached (what the time loop pays per iteration):
/// normals, refill, BiCGSTAB solve, energy and spread. Argument: τ × 100.
void BM_RegularizationIteration(benchmark::State& state) {
  const Case& c = sheet_5k();
  const double tau = static_cast<double>(state.range(0)) / 100.0;
  Regularizer reg(c.topology, c.fixed);
  RegularizationResult r;
  Points X;
  for (auto _ : state) {
    X = c.mesh.positions;  // same start every time (a copy of 3.5k rows: negligible)
    r = reg.run(X, one_iteration(tau));
    benchmark::DoNotOptimize(X.data());
  }
  set_counters(state, r);
}
BENCHMARK(BM_RegularizationIteration)->Arg(5)->Arg(20)->Arg(100)->Arg(500)->Unit(benchmark::kMillisecond);

/// regularize() with one iteration: setup plus iteration, as a one-off call pays it.
void BM_RegularizeOneShot(benchmark::State& state) {
  const Case& c = sheet_5k();
  RegularizationResult r;
  Points X;
  for (auto _ : state) {
    X = c.mesh.positions;
    r = regularize(c.topology, X, c.fixed, one_iteration(0.2));
    benchmark::DoNotOptimize(X.data());
  }
  set_counters(state, r);
}
BENCHMARK(BM_RegularizeOneShot)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace subflow

BENCHMARK_MAIN();
