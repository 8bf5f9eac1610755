#pragma once
// The shared cache of per-topology flow objects (ENGINE.md §0, §4): basis tables, sparsity
// patterns and scatter maps, keyed by the topology (faces, sharp tags, corners) and the
// quadrature level. Owned by whoever runs jobs (the server hands one to every worker; the
// offline tool makes a small one) and injected through FlowContext, never global.

#include <memory>
#include <string>

#include "engine/core/lru_cache.h"
#include "engine/fem/topology_key.h"
#include "engine/flow/flow_run.h"

namespace subflow {

using BasisCache = LruCache<TopologyKey, FlowTopology>;

/// What a job's lookups found: the status resource's `cache: {hit, key}`.
struct CacheUse {
  bool hit = true;           // every lookup of the run hit (false if any was built)
  std::string key;           // hex key of the flow's topology
  double build_seconds = 0;  // time spent building on misses
};

/// A FlowContext::topology_provider that draws from `cache` and records into `use`.
/// Both must outlive the run. With `context` (the run's own, read when the provider is
/// called), a build on a miss stops within a few milliseconds of its cancel flag or deadline
/// (InterruptedError, which run_flow reports as Cancelled or TimeLimit) and leaves nothing in
/// the cache; other jobs waiting for the same key then build it themselves.
inline std::function<std::shared_ptr<const FlowTopology>(const Topology&, int)> cached_topology(
    BasisCache& cache, CacheUse& use, const FlowContext* context = nullptr) {
  return [&cache, &use, context](const Topology& t, int k) {
    const TopologyKey key = make_topology_key(t, k);
    const Interruption interruption = context ? context->interruption() : Interruption{};
    const auto lookup = cache.get_or_build(key, [&] { return build_flow_topology(t, k, interruption); });
    use.hit = use.hit && lookup.hit;
    use.key = key.hex();
    use.build_seconds += lookup.build_seconds;
    return lookup.value;
  };
}

}  // namespace subflow
