#pragma once
// The shared corpus of named test meshes (OpenSubdiv-style): every suite draws from it.
// All meshes are consistently oriented (counter-clockwise seen from outside / from +z).

#include <string>
#include <vector>

#include "engine/mesh/control_mesh.h"

namespace subflow::corpus {

struct NamedMesh {
  std::string name;
  ControlMesh mesh;
};

// --- Planar sheets in the z = 0 plane (boundary = sharp) ----------------------------------
ControlMesh quad_grid(int nx, int ny, double size = 1.0);  // nx by ny quads on [0,size]^2
ControlMesh tri_grid(int nx, int ny, double size = 1.0);   // regular (valence-6) triangle lattice
/// Hybrid sheet: quads on the left half, triangles on the right, one straight junction.
ControlMesh hybrid_sheet(int nx, int ny, double size = 1.0);

// --- Named cases ---------------------------------------------------------------------------
/// Every mesh of the corpus, pure-quad, pure-triangle and hybrid, open and closed.
std::vector<NamedMesh> all();
std::vector<NamedMesh> pure_quads();
std::vector<NamedMesh> pure_triangles();
std::vector<NamedMesh> hybrids();

/// A mesh of the corpus by name; throws std::out_of_range if none has it.
ControlMesh by_name(const std::string& name);

}  // namespace subflow::corpus
