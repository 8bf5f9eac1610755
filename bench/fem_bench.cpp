// Finite-element set-up and per-step costs at the seed's Table 5 sizes (k = 1).
// Table 5 (seed): Fig. 8 basis 3.01 s, assembly 1.12 s/step, solve 0.008 s/step;
//                 Fig. 9 basis 1.38 s, assembly 0.34 s/step, solve 0.0013 s/step;
//                 Fig. 1 (Willmore) assembly 0.76 s/step, solve 0.0117 s/step;
//                 Fig. 7 (Willmore) assembly 11.88 s/step, solve 0.183 s/step.
#include <benchmark/benchmark.h>

#include "bench/seed_meshes.h"
#include "engine/fem/basis_table.h"
#include "engine/fem/knot_geometry.h"
#include "engine/flow/flow_run.h"
#include "engine/flow/mean_curvature_flow.h"
#include "engine/flow/pieces.h"
#include "engine/flow/willmore_flow.h"
#include "engine/core/errors.h"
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

/// One MCF step split into its parts: geometry at the knots, assembly, solve (LDLᵀ refactor).
void BM_McfStep(benchmark::State& state, bench::SeedSize size) {
  const ControlMesh m = bench::seed_sheet(size);
  const Topology t = build_topology(m);
  const FlowTopology ft = build_flow_topology(t, 1);
  McfStepper stepper(ft.basis, ft.mcf);
  std::vector<KnotGeometry> geometry;
  Points X = m.positions;
  using Clock = std::chrono::steady_clock;
  double geometry_s = 0, assemble_s = 0, solve_s = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    evaluate_knot_geometry(ft.basis, X, geometry);
    const auto t1 = Clock::now();
    stepper.assemble(geometry, X, 0.01);
    const auto t2 = Clock::now();
    stepper.solve(X);
    const auto t3 = Clock::now();
    geometry_s += std::chrono::duration<double>(t1 - t0).count();
    assemble_s += std::chrono::duration<double>(t2 - t1).count();
    solve_s += std::chrono::duration<double>(t3 - t2).count();
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["geometry_ms"] = 1e3 * geometry_s / n;
  state.counters["assemble_ms"] = 1e3 * assemble_s / n;
  state.counters["solve_ms"] = 1e3 * solve_s / n;
  state.counters["unknowns"] = ft.mcf.num_unknowns;
  state.counters["nonzeros"] = static_cast<double>(ft.mcf.matrix.nonZeros());
}
BENCHMARK_CAPTURE(BM_McfStep, fig8, bench::kFig8)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_McfStep, fig9, bench::kFig9)->Unit(benchmark::kMillisecond);

/// Willmore steps (Navier boundary) at the seed's Table 5 sizes, split into geometry, assembly
/// and solve. The first step (which factors the system) runs before the timing; the timed
/// steps continue the flow and refine the kept factors, refactoring when they go stale — the
/// per-step cost a run sees. BM_WillmoreFactorize times one fresh factorisation.
void BM_WillmoreStep(benchmark::State& state, bench::SeedSize size) {
  const ControlMesh m = bench::seed_sheet(size);
  const Topology t = build_topology(m);
  const FlowTopology ft = build_flow_topology(t, 1);
  const WillmorePattern pattern = build_willmore_pattern(t, ft.basis, surface_pieces(t), {});
  WillmoreStepper stepper(ft.basis, pattern);
  std::vector<KnotGeometry> geometry;
  Points X = m.positions;
  const double tau = 1e-4;
  evaluate_knot_geometry(ft.basis, X, geometry);
  stepper.assemble(geometry, X, tau);
  try {
    stepper.solve(X);
  } catch (const NumericalError& e) {
    state.SkipWithError(e.what());
    return;
  }
  const int factorizations_before = stepper.factorizations();
  using Clock = std::chrono::steady_clock;
  double geometry_s = 0, assemble_s = 0, solve_s = 0;
  int sweeps = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    evaluate_knot_geometry(ft.basis, X, geometry);
    const auto t1 = Clock::now();
    stepper.assemble(geometry, X, tau);
    const auto t2 = Clock::now();
    sweeps += stepper.solve(X).iterations;
    const auto t3 = Clock::now();
    geometry_s += std::chrono::duration<double>(t1 - t0).count();
    assemble_s += std::chrono::duration<double>(t2 - t1).count();
    solve_s += std::chrono::duration<double>(t3 - t2).count();
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["geometry_ms"] = 1e3 * geometry_s / n;
  state.counters["assemble_ms"] = 1e3 * assemble_s / n;
  state.counters["solve_ms"] = 1e3 * solve_s / n;
  state.counters["sweeps"] = sweeps / n;
  state.counters["refactors"] = stepper.factorizations() - factorizations_before;
  state.counters["vertices"] = t.num_vertices();
  state.counters["unknowns"] = 3 * pattern.num_blocks;
  state.counters["nonzeros"] = static_cast<double>(pattern.matrix.nonZeros());
}
BENCHMARK_CAPTURE(BM_WillmoreStep, fig1, bench::kFig1)->Unit(benchmark::kMillisecond)->Iterations(20);
BENCHMARK_CAPTURE(BM_WillmoreStep, fig6, bench::kFig6)->Unit(benchmark::kMillisecond)->Iterations(20);
BENCHMARK_CAPTURE(BM_WillmoreStep, fig7, bench::kFig7)->Unit(benchmark::kMillisecond)->Iterations(5);

void BM_WillmoreFactorize(benchmark::State& state, bench::SeedSize size) {
  const ControlMesh m = bench::seed_sheet(size);
  const Topology t = build_topology(m);
  const FlowTopology ft = build_flow_topology(t, 1);
  const WillmorePattern pattern = build_willmore_pattern(t, ft.basis, surface_pieces(t), {});
  WillmoreStepper stepper(ft.basis, pattern);
  std::vector<KnotGeometry> geometry;
  evaluate_knot_geometry(ft.basis, m.positions, geometry);
  stepper.assemble(geometry, m.positions, 1e-4);
  UmfpackLu lu;
  for (auto _ : state) {
    try {
      lu.factorize(stepper.matrix());
    } catch (const NumericalError& e) {  // e.g. out of memory (Fig. 7 needs more than 20 GB)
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
