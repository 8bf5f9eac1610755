// Finite-element set-up and per-step costs at the seed's Table 5 sizes (k = 1).
// Table 5 (seed): Fig. 8 basis 3.01 s, assembly 1.12 s/step, solve 0.008 s/step;
//                 Fig. 9 basis 1.38 s, assembly 0.34 s/step, solve 0.0013 s/step;
//                 Fig. 1 (Willmore) basis 3.02 s, assembly 0.76 s/step, solve 0.0117 s/step;
//                 Fig. 6 (Willmore) basis 4.87 s, assembly 0.87 s/step, solve 0.0138 s/step;
//                 Fig. 7 (Willmore) basis 26.1 s, assembly 11.88 s/step, solve 0.183 s/step.
#include <atomic>
#include <benchmark/benchmark.h>

#include "bench/seed_meshes.h"
#include "engine/core/interruption.h"
#include "engine/core/errors.h"
#include "engine/fem/basis_table.h"
#include "engine/fem/knot_geometry.h"
#include "engine/flow/flow_run.h"
#include "engine/flow/mean_curvature_flow.h"
#include "engine/flow/pieces.h"
#include "engine/flow/willmore_flow.h"
#include "engine/mesh/build_topology.h"
#include "engine/solvers/umfpack_lu.h"

#include <chrono>

namespace subflow {
namespace {

void BM_BasisTable(benchmark::State& state, bench::SeedSize size) {
  const ControlMesh m = bench::seed_sheet(size);
  const Topology t = build_topology(m);
  std::size_t bytes = 0;
  int knots = 0;
  for (auto _ : state) {
    const BasisTable table = build_basis_table(t, 1);
    bytes = table.bytes();
    knots = table.num_knots();
  }
  state.counters["faces"] = t.num_faces();
  state.counters["knots"] = knots;
  state.counters["MB"] = bytes / 1e6;
  state.counters["bytes_per_knot"] = static_cast<double>(bytes) / knots;
}
BENCHMARK_CAPTURE(BM_BasisTable, fig8, bench::kFig8)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BasisTable, fig9, bench::kFig9)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BasisTable, fig1, bench::kFig1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BasisTable, fig6, bench::kFig6)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BasisTable, fig7, bench::kFig7)->Unit(benchmark::kMillisecond);

/// The same build with a cancel flag and a deadline that never fire (a service job's build:
/// checked per element, so a cancel stops it within milliseconds); compare with BM_BasisTable.
void BM_BasisTableInterruptible(benchmark::State& state, bench::SeedSize size) {
  const ControlMesh m = bench::seed_sheet(size);
  const Topology t = build_topology(m);
  std::atomic<bool> never{false};
  const Interruption checking(&never, std::chrono::steady_clock::now() + std::chrono::hours(24));
  for (auto _ : state) benchmark::DoNotOptimize(build_basis_table(t, 1, checking).num_knots());
  state.counters["faces"] = t.num_faces();
}
BENCHMARK_CAPTURE(BM_BasisTableInterruptible, fig1, bench::kFig1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BasisTableInterruptible, fig7, bench::kFig7)->Unit(benchmark::kMillisecond);

/// Seconds spent in each part of the timed steps of a flow.
struct StepTimes {
  double geometry = 0, assemble = 0, solve = 0;
  int solver_iterations = 0;
};

/// One step of `stepper` (McfStepper or WillmoreStepper) split into its parts: geometry at the
/// knots, assembly, solve.
template <class Stepper>
void timed_step(const BasisTable& basis, Stepper& stepper, Points& X, std::vector<KnotGeometry>& geometry, double tau,
                StepTimes& times, int threads = 1) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  evaluate_knot_geometry(basis, X, geometry, threads);
  const auto t1 = Clock::now();
  stepper.assemble(geometry, X, tau);
  const auto t2 = Clock::now();
  times.solver_iterations += stepper.solve(X).iterations;
  const auto t3 = Clock::now();
  times.geometry += std::chrono::duration<double>(t1 - t0).count();
  times.assemble += std::chrono::duration<double>(t2 - t1).count();
  times.solve += std::chrono::duration<double>(t3 - t2).count();
}

void report_step_times(benchmark::State& state, const StepTimes& times) {
  const double n = static_cast<double>(state.iterations());
  state.counters["geometry_ms"] = 1e3 * times.geometry / n;
  state.counters["assemble_ms"] = 1e3 * times.assemble / n;
  state.counters["solve_ms"] = 1e3 * times.solve / n;
}

/// MCF steps (LDLᵀ refactor each step).
void BM_McfStep(benchmark::State& state, bench::SeedSize size, int threads) {
  const ControlMesh m = bench::seed_sheet(size);
  const Topology t = build_topology(m);
  const FlowTopology ft = build_flow_topology(t, 1);
  McfStepper stepper(ft.basis, ft.mcf);
  stepper.set_threads(threads);
  std::vector<KnotGeometry> geometry;
  Points X = m.positions;
  StepTimes times;
  for (auto _ : state) timed_step(ft.basis, stepper, X, geometry, 0.01, times, threads);
  report_step_times(state, times);
  state.counters["unknowns"] = ft.mcf.num_unknowns;
  state.counters["nonzeros"] = static_cast<double>(ft.mcf.matrix.nonZeros());
}
BENCHMARK_CAPTURE(BM_McfStep, fig8, bench::kFig8, 1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_McfStep, fig9, bench::kFig9, 1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_McfStep, fig8_2threads, bench::kFig8, 2)->Unit(benchmark::kMillisecond)->UseRealTime();

/// A seed sheet with its Willmore pattern (Navier boundary) and stepper.
struct WillmoreSetup {
  explicit WillmoreSetup(const bench::SeedSize& size)
      : mesh(bench::seed_sheet(size)),
        topology(build_topology(mesh)),
        flow(build_flow_topology(topology, 1)),
        pattern(build_willmore_pattern(topology, flow.basis, surface_pieces(topology), {})),
        stepper(flow.basis, pattern) {}
  ControlMesh mesh;
  Topology topology;
  FlowTopology flow;
  WillmorePattern pattern;
  WillmoreStepper stepper;
};

/// Willmore steps at the seed's Table 5 sizes. The first step (which builds the multigrid
/// hierarchy, or factors the system) runs before the timing; the timed steps continue the
/// flow with the kept hierarchy (or factors), rebuilt when they go stale — the per-step cost a
/// run sees. BM_WillmoreFactorize times one fresh LU factorisation.
/// `solver`: the stepper's choice by default (multigrid at all three sizes), or LU to compare.
void BM_WillmoreStep(benchmark::State& state, bench::SeedSize size, int threads,
                     WillmoreSolver solver = WillmoreSolver::Automatic) {
  WillmoreSetup w(size);
  w.stepper.set_solver(solver);
  w.stepper.set_threads(threads);
  std::vector<KnotGeometry> geometry;
  Points X = w.mesh.positions;
  const double tau = 1e-4;
  StepTimes first;
  try {
    timed_step(w.flow.basis, w.stepper, X, geometry, tau, first, threads);
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  const int factorizations_before = w.stepper.factorizations(), builds_before = w.stepper.multigrid_builds();
  StepTimes times;
  for (auto _ : state) timed_step(w.flow.basis, w.stepper, X, geometry, tau, times, threads);
  report_step_times(state, times);
  state.counters["sweeps"] = times.solver_iterations / static_cast<double>(state.iterations());
  // The seed's Table 5 "One GMRES" column is the time of one GMRES iteration: ours, with the
  // refactorisations spread over the iterations.
  if (times.solver_iterations > 0) state.counters["ms_per_sweep"] = 1e3 * times.solve / times.solver_iterations;
  state.counters["refactors"] = w.stepper.factorizations() - factorizations_before;
  state.counters["multigrid"] = w.stepper.uses_multigrid();
  state.counters["rebuilds"] = w.stepper.multigrid_builds() - builds_before;
  state.counters["vertices"] = w.topology.num_vertices();
  state.counters["triangles"] = size.sheet_triangles();
  state.counters["quads"] = size.sheet_quads();
  state.counters["unknowns"] = 3 * w.pattern.num_blocks;
  state.counters["nonzeros"] = static_cast<double>(w.pattern.matrix.nonZeros());
}
BENCHMARK_CAPTURE(BM_WillmoreStep, fig1, bench::kFig1, 1)->Unit(benchmark::kMillisecond)->Iterations(20);
BENCHMARK_CAPTURE(BM_WillmoreStep, fig6, bench::kFig6, 1)->Unit(benchmark::kMillisecond)->Iterations(20);
BENCHMARK_CAPTURE(BM_WillmoreStep, fig7, bench::kFig7, 1)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK_CAPTURE(BM_WillmoreStep, fig7_2threads, bench::kFig7, 2)->Unit(benchmark::kMillisecond)->Iterations(5)->UseRealTime();
BENCHMARK_CAPTURE(BM_WillmoreStep, fig1_lu, bench::kFig1, 1, WillmoreSolver::DirectLu)->Unit(benchmark::kMillisecond)->Iterations(20);
BENCHMARK_CAPTURE(BM_WillmoreStep, fig6_lu, bench::kFig6, 1, WillmoreSolver::DirectLu)->Unit(benchmark::kMillisecond)->Iterations(20);
// Knot geometry, assembly and the multigrid solve on two threads (FlowContext::threads); wall time.
BENCHMARK_CAPTURE(BM_WillmoreStep, fig1_2threads, bench::kFig1, 2)->Unit(benchmark::kMillisecond)->Iterations(20)->UseRealTime();
BENCHMARK_CAPTURE(BM_WillmoreStep, fig6_2threads, bench::kFig6, 2)->Unit(benchmark::kMillisecond)->Iterations(20)->UseRealTime();
// Beyond the seed: a sheet of 64,000 triangles and 10,880 quads (74,880 patches, 43k vertices,
// 255k unknowns), twice Fig. 7's patches.
constexpr bench::SeedSize kTwiceFig7{"twice_fig7", 64000, 10880, 268, 160, 68};
BENCHMARK_CAPTURE(BM_WillmoreStep, twice_fig7_2threads, kTwiceFig7, 2)->Unit(benchmark::kMillisecond)->Iterations(5)->UseRealTime();

/// Assembly alone (knot geometry fixed).
void BM_WillmoreAssemble(benchmark::State& state, bench::SeedSize size, int threads) {
  WillmoreSetup w(size);
  w.stepper.set_threads(threads);
  std::vector<KnotGeometry> geometry;
  evaluate_knot_geometry(w.flow.basis, w.mesh.positions, geometry);
  for (auto _ : state) w.stepper.assemble(geometry, w.mesh.positions, 1e-4);
}
BENCHMARK_CAPTURE(BM_WillmoreAssemble, fig1, bench::kFig1, 1)->Unit(benchmark::kMillisecond)->Iterations(40);
BENCHMARK_CAPTURE(BM_WillmoreAssemble, fig7, bench::kFig7, 1)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK_CAPTURE(BM_WillmoreAssemble, fig7_2threads, bench::kFig7, 2)->Unit(benchmark::kMillisecond)->Iterations(5)->UseRealTime();

void BM_WillmoreFactorize(benchmark::State& state, bench::SeedSize size) {
  WillmoreSetup w(size);
  std::vector<KnotGeometry> geometry;
  evaluate_knot_geometry(w.flow.basis, w.mesh.positions, geometry);
  w.stepper.assemble(geometry, w.mesh.positions, 1e-4);
  UmfpackLu lu;
  for (auto _ : state) {
    try {
      lu.factorize(w.stepper.matrix());
    } catch (const std::exception& e) {
      state.SkipWithError(e.what());
      break;
    }
  }
  state.counters["factor_nonzeros"] = static_cast<double>(lu.factor_nonzeros());
  state.counters["factor_MB"] = 12e-6 * static_cast<double>(lu.factor_nonzeros());
}
BENCHMARK_CAPTURE(BM_WillmoreFactorize, fig1, bench::kFig1)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_WillmoreFactorize, fig6, bench::kFig6)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_WillmoreFactorize, fig7, bench::kFig7)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
}  // namespace subflow

BENCHMARK_MAIN();
