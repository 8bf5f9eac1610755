#pragma once
// Surfaces ready to be written to a file: the limit tessellation at level L (the level-L mesh
// with every vertex at its exact limit position, ENGINE.md §2.4) or the control mesh itself.

#include <Eigen/Core>
#include <vector>

#include "engine/mesh/control_mesh.h"
#include "engine/mesh/topology.h"
#include "engine/subdivision/limit.h"

namespace subflow {

struct Tessellation {
  Points positions;  // #out by 3
  Points normals;    // #out by 3, unit length
  Eigen::VectorXd mean_curvature;  // #out, or empty when not computed
  /// Triangles belong to triangle patches, quads to quad patches (a level-L face has the size
  /// of the control face it comes from). Indices into positions.
  std::vector<Face> faces;
  /// For each output vertex, the level-L mesh vertex it samples. Creases and corners have one
  /// output vertex per sector, so sharp features keep their own normal on each side.
  std::vector<int> source_vertex;

  int num_vertices() const { return static_cast<int>(positions.rows()); }
  int num_triangles() const;
  int num_quads() const;
};

/// The exact limit surface of control points X0 on `topology`, sampled on the level-`level` mesh.
Tessellation limit_tessellation(const Topology& topology, const Points& X0, int level);

/// The level-`level` mesh and its control points (level 0: the input).
struct LevelMesh {
  Topology topology;
  Points X;
};
LevelMesh refine_to_level(const Topology& topology, const Points& X0, int level);

/// The tessellation of a level mesh with the limit masks of its topology.
Tessellation tessellate_level(const LevelMesh& level, const LimitMasks& masks);

/// The control mesh as a surface: its own faces and vertices, area-weighted vertex normals.
Tessellation control_tessellation(const Topology& topology, const Points& X0);

}  // namespace subflow
