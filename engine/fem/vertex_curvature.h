#pragma once
// Mean curvature at the output vertices (ENGINE.md §8, glTF `_MEAN_CURVATURE`).
//
// At a vertex with a regular face around it (in its sector) the limit surface there is a
// box-spline or bicubic patch: H is evaluated exactly at the patch corner (averaged over the
// sector's regular faces, which agree where the surface is C2). Elsewhere — extraordinary,
// mixed quad/triangle, crease, corner and near-boundary vertices, where the curvature may not
// even exist at the point — H is taken in the nearest regular cell three levels down: at the
// point of face parameters (3/16, 3/16) from the vertex's corner of a quad, barycentric
// (2/3, 1/6, 1/6) of a triangle, i.e. within a quarter of an edge of the vertex.

#include <Eigen/Core>

#include "engine/mesh/control_mesh.h"
#include "engine/subdivision/limit.h"
#include "engine/subdivision/tessellation.h"

namespace subflow {

/// H per sector of `masks` (one value per output vertex of tessellate_level()).
Eigen::VectorXd sector_mean_curvature(const LevelMesh& level, const LimitMasks& masks);

/// limit_tessellation() with `mean_curvature` filled in.
Tessellation limit_tessellation_with_curvature(const Topology& topology, const Points& X0, int level);

}  // namespace subflow
