// The basis cache behind flows (issue: finite elements, "Cache" tests): a second run with the
// same topology and moved vertices reuses the entry; another topology does not; the byte
// limit holds.
#include "engine/flow/basis_cache.h"

#include <gtest/gtest.h>

#include "engine/mesh/build_topology.h"
#include "tests/corpus/corpus.h"

namespace subflow {
namespace {

FlowOptions short_mcf() {
  FlowOptions o;
  o.type = FlowType::MeanCurvature;
  o.time_step = 0.05;
  o.max_steps = 3;
  o.quadrature_level = 1;
  return o;
}

TEST(BasisCacheUse, SameTopologyWithMovedVerticesHitsAndDifferentTopologyMisses) {
  BasisCache cache(512u << 20);
  ControlMesh a = corpus::by_name("hybrid_sheet_6x4_perturbed");
  const Topology ta = build_topology(a);

  CacheUse first;
  FlowContext c1;
  c1.topology_provider = cached_topology(cache, first);
  const FlowResult r1 = run_flow(ta, a.positions, short_mcf(), c1);
  EXPECT_FALSE(first.hit);
  EXPECT_GT(first.build_seconds, 0);

  Points moved = a.positions;
  moved.col(2).array() += 0.1 * moved.col(0).array().sin();
  CacheUse second;
  FlowContext c2;
  c2.topology_provider = cached_topology(cache, second);
  const FlowResult r2 = run_flow(ta, moved, short_mcf(), c2);
  EXPECT_TRUE(second.hit);
  EXPECT_EQ(second.build_seconds, 0);
  EXPECT_EQ(second.key, first.key);
  EXPECT_EQ(cache.stats().hits, 1u);
  EXPECT_EQ(cache.stats().misses, 1u);
  // The cached objects give the same flow as freshly built ones.
  const FlowResult fresh = run_flow(ta, moved, short_mcf());
  EXPECT_EQ((r2.X - fresh.X).cwiseAbs().maxCoeff(), 0.0);

  const ControlMesh b = corpus::by_name("hybrid_grid_6x6_random");
  CacheUse third;
  FlowContext c3;
  c3.topology_provider = cached_topology(cache, third);
  run_flow(build_topology(b), b.positions, short_mcf(), c3);
  EXPECT_FALSE(third.hit);
  EXPECT_NE(third.key, first.key);
  EXPECT_EQ(cache.stats().entries, 2u);
}

TEST(BasisCacheUse, ByteLimitEvictsOldTopologies) {
  const ControlMesh a = corpus::by_name("hybrid_sheet_6x4_perturbed");
  const Topology ta = build_topology(a);
  const std::size_t one = build_flow_topology(ta, 1).bytes();
  BasisCache cache(one + one / 2);  // room for one entry of this size
  for (const char* name : {"hybrid_sheet_6x4_perturbed", "quad_grid_5x3_perturbed", "tri_grid_5x4_perturbed"}) {
    const ControlMesh m = corpus::by_name(name);
    CacheUse use;
    FlowContext c;
    c.topology_provider = cached_topology(cache, use);
    run_flow(build_topology(m), m.positions, short_mcf(), c);
    EXPECT_LE(cache.stats().bytes, cache.byte_limit()) << name;
  }
  EXPECT_GE(cache.stats().evictions, 1u);
}

}  // namespace
}  // namespace subflow
