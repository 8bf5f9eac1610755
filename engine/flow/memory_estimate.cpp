#include "engine/flow/memory_estimate.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "engine/fem/knot_geometry.h"
#include "engine/fem/quadrature.h"
#include "engine/flow/flow_run.h"
#include "engine/flow/willmore_flow.h"

namespace subflow {
namespace {

/// Per face: the number of vertices of the faces around its corners (a bound on the support
/// of the basis functions on it), and the number of vertex pairs sharing a support (the
/// system's block nonzeros).
struct SupportCounts {
  std::size_t support_sum = 0;  // Σ over faces
  std::size_t pairs = 0;        // distinct (a, b) in a common support
};

SupportCounts support_counts(const Topology& t) {
  SupportCounts c;
  const int V = t.num_vertices(), F = t.num_faces();
  std::vector<int> mark(V, -1);
  std::vector<std::vector<int>> supports(F);
  for (int f = 0; f < F; ++f) {
    const Face& face = t.face(f);
    for (int i = 0; i < t.face_size(f); ++i)
      for (int h : t.outgoing(face[i])) {
        const int g = t.face_of(h);
        for (int j = 0; j < t.face_size(g); ++j) {
          const int v = t.face(g)[j];
          if (mark[v] != f) mark[v] = f, supports[f].push_back(v);
        }
      }
    c.support_sum += supports[f].size();
  }
  std::vector<std::vector<int>> faces_of(V);
  for (int f = 0; f < F; ++f)
    for (int v : supports[f]) faces_of[v].push_back(f);
  std::fill(mark.begin(), mark.end(), -1);
  for (int a = 0; a < V; ++a)
    for (int f : faces_of[a])
      for (int b : supports[f])
        if (mark[b] != a) mark[b] = a, ++c.pairs;
  return c;
}

/// Bytes of the global refinement to level k and its stencil on M(0), at its largest (while
/// the last stencil product is formed: the old, the new and the step's stencils at once).
double refinement_bytes(const Topology& t, int k) {
  if (k == 0) return 0;
  const double faces = static_cast<double>(t.num_faces()) * std::pow(4.0, k);
  const double vertices = faces + 2.0 * t.num_vertices();  // #V(k) ≈ #F(k) for meshes of quads and triangles
  constexpr double kTopologyPerFace = 400;  // half-edges, edges, faces, tags, vertex tables (measured 300-400)
  constexpr double kStencilRow = 16 * 12.0 + 4;  // ~14 nonzeros of 12 B per row of S(k), and a margin
  return faces * kTopologyPerFace + vertices * (2.5 * kStencilRow) + vertices * 4;  // + the neighbourhood builder
}

}  // namespace

std::size_t estimate_flow_bytes(const Topology& t, const FlowOptions& options, int k) {
  const SupportCounts c = support_counts(t);
  const double knots_per_element = 4.0 * std::pow(4.0, k);
  const double E = t.num_faces();
  const double mean_support = E > 0 ? static_cast<double>(c.support_sum) / E : 0;
  // The basis table: values (6 derivatives per support vertex), their offsets, the weights
  // and faces per knot; the values reserved 8 % beyond their size (build_basis_table).
  auto table_bytes = [&](double kpe) {
    return 1.08 * E * kpe * (static_cast<double>(kNumDerivatives) * mean_support * 8 + 8 + 8 + 4) + 8.0 * c.support_sum;
  };
  const double table = table_bytes(knots_per_element);
  const double geometry = E * knots_per_element * sizeof(KnotGeometry);
  // Peak 1: building the table (refinement alive, table growing).
  const double building = refinement_bytes(t, k) + table;
  // Peak 2: the steps. Table, geometry, the system and its solver.
  double system = 0;
  const double V = t.num_vertices();
  if (options.type == FlowType::Willmore) {
    // 18 scalar entries per pair (XX, YX, YY diagonal; XY full), 12 B each, in the pattern,
    // its block form, the steps' block copy and the scalar copy for LU; the scatter map
    // (4 ints per (a, b) of every element) and the element matrices.
    const double entries = 18.0 * c.pairs;
    const double scatter = 4.0 * 4 * E * mean_support * mean_support;
    const double unknowns = 6 * V;
    // LU (below 4000 unknowns): the scalar copy and UMFPACK's factors and workspace, taken as
    // 8x the matrix (measured 400 quads: 57 MB in all at k = 1); multigrid above: no scalar
    // copy, its levels and smoothers ~1.5x the matrix (900 quads: 53 MB in all at k = 1).
    const bool lu = unknowns < WillmoreStepper::kMultigridFromUnknowns;
    const double copies = lu ? 4 : 3, solver = lu ? 8 * entries * 12 : 1.5 * entries * 12;
    system = copies * entries * 12 + scatter + solver + 50.0 * 8 * unknowns;
  } else if (options.type == FlowType::MeanCurvature) {
    const double entries = c.pairs;
    system = 3 * entries * 12 + 4.0 * E * mean_support * mean_support + 20 * entries * 12 + 20.0 * 8 * V;
  }
  const double stepping = table + geometry + system;
  // Peak 3: the final figures at k + 1, streamed, while the run's table lives (the geometry
  // and the steppers are gone by then).
  const double final_batch = 1 << 14;  // knots per batch
  const double finishing = table + refinement_bytes(t, k + 1) +
                           final_batch * (static_cast<double>(kNumDerivatives) * mean_support * 8 + 20 + sizeof(KnotGeometry));
  // MCF's pattern lives in the cached topology for every flow.
  const double mcf_pattern = 12.0 * c.pairs + 4.0 * E * mean_support * mean_support;
  const double peak = std::max({building, stepping, finishing}) + mcf_pattern;
  // The terms above come within 5-15 % of the measured peaks of regular sheets; irregular
  // meshes (larger supports near extraordinary vertices, more local configurations cached),
  // UMFPACK's fill and the allocator's fragmentation vary more.
  constexpr double kMargin = 1.25;
  constexpr double kAllocatorSlack = 8 << 20;  // allocator arenas, thread stacks
  return static_cast<std::size_t>(kMargin * peak + kAllocatorSlack);
}

std::size_t estimate_flow_bytes(const Topology& t, const Points& X0, const FlowOptions& options) {
  const int k = options.type == FlowType::None ? 0 : flow_quadrature_level(t, X0, options);
  return estimate_flow_bytes(t, options, k);
}

std::size_t estimate_flow_bytes(const Topology& t, const FlowOptions& options) {
  const int k = options.type == FlowType::None ? 0
                : options.quadrature_level    ? std::clamp(*options.quadrature_level, 1, kMaxQuadratureLevel)
                                              : kMaxQuadratureLevel;
  return estimate_flow_bytes(t, options, k);
}

}  // namespace subflow
