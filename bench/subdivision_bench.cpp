// Topology, stencils and limit tessellation of a ~100k-face hybrid mesh (issue: foundation).
// Run: build/bench/subdivision_bench (or --benchmark_filter=...). Reports, never asserts.
#include <benchmark/benchmark.h>

#include "engine/io/gltf.h"
#include "engine/mesh/build_topology.h"
#include "engine/subdivision/limit.h"
#include "engine/subdivision/subdivide.h"
#include "engine/subdivision/tessellation.h"
#include "tests/corpus/corpus.h"

namespace subflow {
namespace {

/// A wavy hybrid sheet with about 100k faces (half quads, half triangles by area).
const ControlMesh& mesh_100k() {
  static const ControlMesh m = [] {
    ControlMesh s = corpus::hybrid_sheet(258, 258, 1.0);
    for (int v = 0; v < s.num_vertices(); ++v)
      s.positions(v, 2) = 0.05 * std::sin(20 * s.positions(v, 0)) * std::cos(17 * s.positions(v, 1));
    return s;
  }();
  return m;
}

void set_counters(benchmark::State& state) {
  state.counters["faces"] = static_cast<double>(mesh_100k().num_faces());
}

void BM_Topology(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(build_topology(mesh_100k()));
  set_counters(state);
}
BENCHMARK(BM_Topology)->Unit(benchmark::kMillisecond);

void BM_TopologyAndStencilsTwoLevels(benchmark::State& state) {
  for (auto _ : state) {
    const Topology t = build_topology(mesh_100k());
    const SubdivisionStep s1 = subdivide(t);
    const SubdivisionStep s2 = subdivide(s1.child);
    benchmark::DoNotOptimize(s2.stencil.nonZeros());
  }
  set_counters(state);
}
BENCHMARK(BM_TopologyAndStencilsTwoLevels)->Unit(benchmark::kMillisecond);

void BM_LimitMasksLevel2(benchmark::State& state) {
  const Topology t = build_topology(mesh_100k());
  const Topology t2 = subdivide(subdivide(t).child).child;
  for (auto _ : state) benchmark::DoNotOptimize(limit_masks(t2).position.nonZeros());
  state.counters["vertices"] = t2.num_vertices();
}
BENCHMARK(BM_LimitMasksLevel2)->Unit(benchmark::kMillisecond);

void BM_LimitTessellationLevel2AndGlb(benchmark::State& state) {
  std::size_t bytes = 0;
  for (auto _ : state) {
    const Topology t = build_topology(mesh_100k());
    const Tessellation tess = limit_tessellation(t, mesh_100k().positions, 2);
    bytes = write_glb(tess, GltfOptions{"bench", {}}).size();
    benchmark::DoNotOptimize(bytes);
  }
  set_counters(state);
  state.counters["glb_MB"] = static_cast<double>(bytes) / 1e6;
}
BENCHMARK(BM_LimitTessellationLevel2AndGlb)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace subflow

BENCHMARK_MAIN();
