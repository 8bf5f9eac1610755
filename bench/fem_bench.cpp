// Finite-element set-up and per-step costs at the seed's Table 5 sizes (k = 1).
// Table 5 (seed): Fig. 8 basis 3.01 s, assembly 1.12 s/step, solve 0.008 s/step;
//                 Fig. 9 basis 1.38 s, assembly 0.34 s/step, solve 0.0013 s/step.
#include <benchmark/benchmark.h>

#include "bench/seed_meshes.h"
#include "engine/fem/basis_table.h"
#include "engine/mesh/build_topology.h"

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

}  // namespace
}  // namespace subflow

BENCHMARK_MAIN();
