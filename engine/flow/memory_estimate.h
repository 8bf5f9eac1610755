#pragma once
// An upper estimate of a run's peak memory, for the service to refuse jobs above a per-job
// limit at submit time, before any table is built (issue 14: 400 quads at quadrature level 4
// peaked at 2.75 GB, 1600 quads hit bad_alloc).
//
// Where a run's memory goes. Everything per knot dominates from level 2 on: 4·4^k knots per
// element, each with 6 derivatives × support (16 for a regular quad) doubles of basis values
// (768 B) and a KnotGeometry (200 B); the global refinement M(0) -> M(k) the table is built
// from (the level-k topology and its stencil on M(0), ~14 nonzeros per row) is alive while it
// is built. The final figures one level finer (ENGINE.md §8) once built a second table four
// times the flow's own (1.3 GB of the 2.75 GB above), now streamed in batches
// (streamed_surface_metrics), which leaves the level-(k+1) refinement and the flow's table
// alive (the knot geometry is released first). Per control
// vertex: the sparse system (Willmore: 18 scalar entries per vertex pair sharing an element,
// in four copies), its LU factors or multigrid hierarchy.
//
// The estimate counts those terms from the topology and the options, with the supports taken
// as the vertices of the faces around each element's corners (which holds the support of its
// basis functions), plus 25 %. Against measured peaks (flow_memory_test.cpp): 1.3x-1.7x.

#include <cstddef>

#include "engine/flow/flow_options.h"
#include "engine/mesh/control_mesh.h"
#include "engine/mesh/topology.h"

namespace subflow {

/// The bytes a run at quadrature level k may need at its peak beyond what the caller holds
/// (the topology, the positions), for options.type and k >= 0.
std::size_t estimate_flow_bytes(const Topology& t, const FlowOptions& options, int k);

/// The same at the level the run will use: options.quadrature_level if given, else the
/// epsilon rule on X0 (flow_quadrature_level()).
/// \throws InvalidInputError as flow_quadrature_level() (no admissible level).
std::size_t estimate_flow_bytes(const Topology& t, const Points& X0, const FlowOptions& options);

/// Without positions: needs options.quadrature_level (or options.type None); otherwise
/// assumes the largest level the epsilon rule may choose (kMaxQuadratureLevel), an upper bound.
std::size_t estimate_flow_bytes(const Topology& t, const FlowOptions& options);

}  // namespace subflow
