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

// --- Minimal-surface test cases -------------------------------------------------------------
/// Mean distance from the axis of the periodic cubic B-spline whose control points lie on a
/// regular n-gon of radius 1, averaged over the curve parameter.
double bspline_mean_radius(int n);

/// An open tube between two coaxial circles of radius R at z = -h and z = +h, with `around`
/// vertices per ring and `along` bands. hybrid: one half of the tube (by angle) quads, the
/// other half triangles, meeting along two lines of regular 2-quad + 3-triangle vertices;
/// else all quads.
/// The two boundary rings are scaled so that the mean radius of their limit B-spline curves
/// is R; the interior starts on the cylinder of radius R.
ControlMesh catenoid_tube(int around, int along, double R, double h, bool hybrid);
/// c with c cosh(h/c) = R on the stable (larger c) branch, and the catenoid's area
/// pi c (2h + c sinh(2h/c)).
double catenoid_parameter(double R, double h);
double catenoid_area(double R, double h);

/// A planar disk of radius rho in z = 0: a centre vertex, a fan of triangles, then `rings` - 1
/// rings of quads, `around` vertices per ring; the boundary ring is scaled so that its limit
/// B-spline curve has mean radius rho. Counter-clockwise from +z. The boundary ring is the
/// last `around` vertices.
ControlMesh polar_disk(int around, int rings, double rho);

/// Two disjoint components: m and a copy of its vertices and faces moved by (dx, 0, 0), the
/// copy's vertices numbered after m's (curves are not copied).
ControlMesh with_shifted_copy(const ControlMesh& m, double dx);

/// A mesh of the corpus by name; throws std::out_of_range if none has it.
ControlMesh by_name(const std::string& name);

}  // namespace subflow::corpus
