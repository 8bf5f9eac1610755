// The shared corpus of named test meshes (see corpus.h).
//
// Every mesh is built from scratch here, without the engine, so that suites can test the engine
// against it. Conventions:
//  - sheets lie near the z = 0 plane, faces counter-clockwise seen from +z;
//  - closed meshes are (perturbed) convex polyhedra or spheres around the origin, faces
//    counter-clockwise seen from outside (the face lists of the polyhedra are derived from their
//    convex hull, so the orientation is right by construction);
//  - "_perturbed" and most named cases move the vertices by a deterministic pseudo-random
//    offset so that tests do not only see symmetric grids. The numbers come from std::mt19937
//    (its output sequence is fixed by the C++ standard) mapped to [lo, hi) by hand, so the
//    corpus is bit-identical across standard libraries (std::uniform_real_distribution is not).
//  - Feature curves and corners are listed where the name says so ("crease", "dart", "corner",
//    "sharp"); mesh boundaries are sharp anyway (ENGINE.md §1).

#include "tests/corpus/corpus.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <numbers>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>

namespace subflow::corpus {
namespace {

using Vec3 = Eigen::Vector3d;

/// Deterministic uniform numbers in [lo, hi).
class Random {
 public:
  explicit Random(std::uint32_t seed) : gen_(seed) {}
  double uniform(double lo, double hi) {
    const auto bits = static_cast<std::uint32_t>(gen_());  // mt19937 yields 32-bit values
    return lo + (hi - lo) * (static_cast<double>(bits) / 4294967296.0);
  }
  bool coin() { return (static_cast<std::uint32_t>(gen_()) >> 31) != 0; }

 private:
  std::mt19937 gen_;
};

ControlMesh make_mesh(const std::vector<Vec3>& points, std::vector<Face> faces) {
  ControlMesh m;
  m.positions.resize(static_cast<Eigen::Index>(points.size()), 3);
  for (std::size_t i = 0; i < points.size(); ++i) m.positions.row(static_cast<Eigen::Index>(i)) = points[i].transpose();
  m.faces = std::move(faces);
  return m;
}

FeatureCurve curve(std::vector<int> vertices, bool closed = false) {
  FeatureCurve c;
  c.vertices = std::move(vertices);
  c.closed = closed;
  return c;
}

/// Adds uniform offsets in [-xy, xy] to x and y and in [-z, z] to z.
ControlMesh perturbed(ControlMesh m, std::uint32_t seed, double xy, double z) {
  Random rng(seed);
  for (int v = 0; v < m.num_vertices(); ++v) {
    m.positions(v, 0) += rng.uniform(-xy, xy);
    m.positions(v, 1) += rng.uniform(-xy, xy);
    m.positions(v, 2) += rng.uniform(-z, z);
  }
  return m;
}

/// Moves every vertex onto the sphere of radius r around the origin.
ControlMesh on_sphere(ControlMesh m, double r) {
  for (int v = 0; v < m.num_vertices(); ++v) m.positions.row(v) *= r / m.positions.row(v).norm();
  return m;
}

/// Linear split (no smoothing): every edge gets its midpoint, every quad its centroid; a quad
/// becomes 4 quads (v_i, e_i, c, e_{i-1}), a triangle 4 triangles. Curves gain the midpoints of
/// their edges, corners stay. New vertices: edge midpoints in order of first appearance, then
/// quad centroids interleaved as they come.
ControlMesh linear_split(const ControlMesh& m) {
  std::vector<Vec3> pts;
  for (int v = 0; v < m.num_vertices(); ++v) pts.push_back(m.positions.row(v).transpose());
  std::map<std::pair<int, int>, int> midpoint;
  auto mid = [&](int a, int b) {
    const auto key = std::minmax(a, b);
    auto it = midpoint.find(key);
    if (it != midpoint.end()) return it->second;
    const int id = static_cast<int>(pts.size());
    pts.push_back(0.5 * (pts[a] + pts[b]));
    midpoint.emplace(key, id);
    return id;
  };
  std::vector<Face> faces;
  for (const Face& f : m.faces) {
    const int n = f.size();
    std::array<int, 4> e{};  // e[i] on (v_i, v_i+1)
    for (int i = 0; i < n; ++i) e[i] = mid(f[i], f[(i + 1) % n]);
    if (n == 4) {
      const int c = static_cast<int>(pts.size());
      pts.push_back(0.25 * (pts[f[0]] + pts[f[1]] + pts[f[2]] + pts[f[3]]));
      for (int i = 0; i < 4; ++i) faces.push_back(Face::quad(f[i], e[i], c, e[(i + 3) % 4]));
    } else {
      for (int i = 0; i < 3; ++i) faces.push_back(Face::tri(f[i], e[i], e[(i + 2) % 3]));
      faces.push_back(Face::tri(e[0], e[1], e[2]));
    }
  }
  ControlMesh out = make_mesh(pts, std::move(faces));
  for (const FeatureCurve& c : m.curves) {
    FeatureCurve r;
    r.closed = c.closed;
    const std::size_t k = c.vertices.size();
    for (std::size_t i = 0; i < k; ++i) {
      r.vertices.push_back(c.vertices[i]);
      if (i + 1 < k || c.closed) r.vertices.push_back(mid(c.vertices[i], c.vertices[(i + 1) % k]));
    }
    out.curves.push_back(std::move(r));
  }
  out.corners = m.corners;
  return out;
}

/// A disk of faces around vertex 0 in the z = 0 plane. `types` lists the faces counter-clockwise
/// ('q' quad, 't' triangle); each face's angle at the centre is proportional to its regular angle
/// (pi/2 for a quad, pi/3 for a triangle). Vertex 0 is the centre, 1.. the spoke ends on the
/// unit circle (spoke i at angle theta_i, spoke 1 along +x), then one outer corner per quad
/// (the fourth corner of the parallelogram on its two spokes). `half`: the faces span pi only
/// and the centre lies on the boundary (one more spoke).
ControlMesh fan(const std::string& types, bool half) {
  const int n = static_cast<int>(types.size());
  const int spokes = half ? n + 1 : n;
  double total = 0;
  for (char t : types) total += t == 'q' ? std::numbers::pi / 2 : std::numbers::pi / 3;
  const double span = half ? std::numbers::pi : 2 * std::numbers::pi;
  std::vector<Vec3> pts = {Vec3::Zero()};
  double angle = 0;
  for (int i = 0; i < spokes; ++i) {
    pts.emplace_back(std::cos(angle), std::sin(angle), 0.0);
    if (i < n) angle += span * (types[i] == 'q' ? std::numbers::pi / 2 : std::numbers::pi / 3) / total;
  }
  std::vector<Face> faces;
  for (int i = 0; i < n; ++i) {
    const int a = 1 + i, b = 1 + (i + 1) % spokes;
    if (types[i] == 'q') {
      const int d = static_cast<int>(pts.size());
      pts.push_back(pts[a] + pts[b]);
      faces.push_back(Face::quad(0, a, d, b));
    } else {
      faces.push_back(Face::tri(0, a, b));
    }
  }
  return make_mesh(pts, std::move(faces));
}

/// Faces of the convex hull of `points` (general position is not required: coplanar points
/// form one face), counter-clockwise seen from outside. Every hull face must be a triangle or
/// a quad. Deterministic: faces in order of discovery over vertex triples.
ControlMesh convex_polyhedron(const std::vector<Vec3>& points) {
  const int n = static_cast<int>(points.size());
  double scale = 0;
  for (const Vec3& p : points) scale = std::max(scale, p.norm());
  const double eps = 1e-9 * scale;
  std::set<std::vector<int>> seen;
  std::vector<Face> faces;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      for (int k = j + 1; k < n; ++k) {
        Vec3 normal = (points[j] - points[i]).cross(points[k] - points[i]);
        if (normal.norm() < eps * scale) continue;
        normal.normalize();
        bool above = false, below = false;
        std::vector<int> on;
        for (int v = 0; v < n; ++v) {
          const double s = normal.dot(points[v] - points[i]);
          if (s > eps) above = true;
          else if (s < -eps) below = true;
          else on.push_back(v);
        }
        if (above && below) continue;
        if (above) normal = -normal;  // outward
        if (!seen.insert(on).second) continue;
        Vec3 centre = Vec3::Zero();
        for (int v : on) centre += points[v];
        centre /= static_cast<double>(on.size());
        const Vec3 u = (points[on[0]] - centre).normalized(), w = normal.cross(u);
        std::sort(on.begin(), on.end(), [&](int a, int b) {
          const Vec3 pa = points[a] - centre, pb = points[b] - centre;
          return std::atan2(pa.dot(w), pa.dot(u)) < std::atan2(pb.dot(w), pb.dot(u));
        });
        if (on.size() == 3) faces.push_back(Face::tri(on[0], on[1], on[2]));
        else if (on.size() == 4) faces.push_back(Face::quad(on[0], on[1], on[2], on[3]));
        else throw std::logic_error("corpus: convex hull face with " + std::to_string(on.size()) + " vertices");
      }
  return make_mesh(points, std::move(faces));
}

/// All sign combinations of the non-zero coordinates of the cyclic or all permutations of p.
std::vector<Vec3> signed_permutations(const Vec3& p, bool cyclic_only) {
  std::vector<std::array<int, 3>> perms = {{0, 1, 2}, {1, 2, 0}, {2, 0, 1}};
  if (!cyclic_only) perms.insert(perms.end(), {{0, 2, 1}, {2, 1, 0}, {1, 0, 2}});
  std::vector<Vec3> out;
  for (const auto& perm : perms)
    for (int signs = 0; signs < 8; ++signs) {
      Vec3 q;
      for (int c = 0; c < 3; ++c) q[c] = p[perm[c]] * ((signs >> c) & 1 ? -1.0 : 1.0);
      bool dup = false;
      for (const Vec3& r : out) dup = dup || (r - q).norm() < 1e-12;
      if (!dup) out.push_back(q);
    }
  return out;
}

// --- Closed meshes -------------------------------------------------------------------------

ControlMesh cube() { return convex_polyhedron(signed_permutations(Vec3(0.5, 0.5, 0.5), true)); }
ControlMesh tetrahedron() {
  return convex_polyhedron({Vec3(1, 1, 1), Vec3(1, -1, -1), Vec3(-1, 1, -1), Vec3(-1, -1, 1)});
}
ControlMesh octahedron() { return convex_polyhedron(signed_permutations(Vec3(1, 0, 0), true)); }
ControlMesh icosahedron() {
  return convex_polyhedron(signed_permutations(Vec3(0, 1, std::numbers::phi), true));
}
ControlMesh cuboctahedron() { return convex_polyhedron(signed_permutations(Vec3(1, 1, 0), true)); }
ControlMesh rhombicuboctahedron() {
  return convex_polyhedron(signed_permutations(Vec3(1, 1, 1 + std::numbers::sqrt2), true));
}
ControlMesh triangular_prism() {
  std::vector<Vec3> pts;
  for (int z : {-1, 1})
    for (int k = 0; k < 3; ++k) pts.emplace_back(std::cos(2 * std::numbers::pi * k / 3), std::sin(2 * std::numbers::pi * k / 3), z);
  return convex_polyhedron(pts);
}

/// Index of the vertex nearest to p.
int nearest(const ControlMesh& m, const Vec3& p) {
  int best = 0;
  for (int v = 1; v < m.num_vertices(); ++v)
    if ((m.positions.row(v).transpose() - p).norm() < (m.positions.row(best).transpose() - p).norm()) best = v;
  return best;
}

/// The cube with some faces cut into two triangles (along alternating diagonals).
ControlMesh cube_with_split_faces(int num_split) {
  ControlMesh c = cube();
  std::vector<Face> faces;
  int split = 0;
  for (const Face& f : c.faces) {
    if (split < num_split) {
      if (split % 2 == 0) {
        faces.push_back(Face::tri(f[0], f[1], f[2]));
        faces.push_back(Face::tri(f[0], f[2], f[3]));
      } else {
        faces.push_back(Face::tri(f[1], f[2], f[3]));
        faces.push_back(Face::tri(f[1], f[3], f[0]));
      }
      ++split;
    } else {
      faces.push_back(f);
    }
  }
  c.faces = std::move(faces);
  return c;
}

// --- Sheets --------------------------------------------------------------------------------

/// Vertex (i, j) of an nx by ny grid of cells.
int grid_vertex(int nx, int i, int j) { return j * (nx + 1) + i; }

std::vector<Vec3> grid_points(int nx, int ny, double size) {
  std::vector<Vec3> pts;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) pts.emplace_back(size * i / nx, size * j / ny, 0.0);
  return pts;
}

/// Cell (i, j) as a quad, or as two triangles along the diagonal (i,j)-(i+1,j+1) (`rising`) or
/// (i+1,j)-(i,j+1).
void add_cell(std::vector<Face>& faces, int nx, int i, int j, char type) {
  const int a = grid_vertex(nx, i, j), b = grid_vertex(nx, i + 1, j), c = grid_vertex(nx, i + 1, j + 1),
            d = grid_vertex(nx, i, j + 1);
  if (type == 'q') {
    faces.push_back(Face::quad(a, b, c, d));
  } else if (type == 'r') {  // rising diagonal
    faces.push_back(Face::tri(a, b, c));
    faces.push_back(Face::tri(a, c, d));
  } else {  // falling diagonal
    faces.push_back(Face::tri(a, b, d));
    faces.push_back(Face::tri(b, c, d));
  }
}

/// A grid sheet whose cell types come from cell_type(i, j).
template <class CellType>
ControlMesh grid_sheet(int nx, int ny, double size, CellType cell_type) {
  std::vector<Face> faces;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) add_cell(faces, nx, i, j, cell_type(i, j));
  return make_mesh(grid_points(nx, ny, size), std::move(faces));
}

/// A curve through the grid vertices (i, j) listed as pairs.
FeatureCurve grid_curve(int nx, const std::vector<std::pair<int, int>>& ij, bool closed = false) {
  std::vector<int> v;
  for (auto [i, j] : ij) v.push_back(grid_vertex(nx, i, j));
  return curve(std::move(v), closed);
}

std::vector<std::pair<int, int>> row(int j, int i0, int i1) {
  std::vector<std::pair<int, int>> out;
  for (int i = i0; i <= i1; ++i) out.emplace_back(i, j);
  return out;
}

// The named grid cases on a 6 x 6 sheet, shared by the quad, triangle and hybrid versions.
const std::vector<std::pair<int, int>> kBentPath = {{0, 2}, {1, 2}, {2, 2}, {3, 2}, {3, 3}, {3, 4}, {3, 5}, {3, 6}};
const std::vector<std::pair<int, int>> kLoopPath = {{2, 2}, {3, 2}, {4, 2}, {4, 3}, {4, 4}, {3, 4}, {2, 4}, {2, 3}};

ControlMesh with_curves(ControlMesh m, std::vector<FeatureCurve> curves, std::vector<int> corners = {}) {
  m.curves = std::move(curves);
  m.corners = std::move(corners);
  return m;
}

/// The feature cases on a 6 x 6 grid of the given cell type; `seed` perturbs them.
void add_grid_cases(std::vector<NamedMesh>& out, const std::string& prefix, const std::function<ControlMesh(int, int)>& sheet,
                    std::uint32_t seed) {
  const double xy = 0.02, z = 0.05;
  const int n = 6;
  auto add = [&](const std::string& name, ControlMesh m) { out.push_back({prefix + name, perturbed(std::move(m), seed++, xy, z)}); };
  add("_grid_6x6_crease_open", with_curves(sheet(n, n), {grid_curve(n, row(3, 0, n))}));
  add("_grid_6x6_crease_bent", with_curves(sheet(n, n), {grid_curve(n, kBentPath)}));
  add("_grid_6x6_crease_loop", with_curves(sheet(n, n), {grid_curve(n, kLoopPath, true)}));
  // Listed corners: on the inner curve (two sectors), on the boundary (two faces, one sector),
  // and at an interior vertex with no sharp edge.
  add("_grid_6x6_corners", with_curves(sheet(n, n), {grid_curve(n, row(3, 0, n))},
                                       {grid_vertex(n, 3, 3), grid_vertex(n, 3, 0), grid_vertex(n, 1, 5)}));
  // The bend of the bent curve listed as a corner: corner sectors of 1 and 3 faces whose sharp
  // edges meet at right angles.
  add("_grid_6x6_crease_bent_corners", with_curves(sheet(n, n), {grid_curve(n, kBentPath)}, {grid_vertex(n, 3, 2)}));
  // A curve from the boundary ending inside the sheet: a dart at its inner end.
  add("_grid_6x6_dart", with_curves(sheet(n, n), {grid_curve(n, row(3, 0, 3))}));
  // A curve of a single interior edge: a dart at both ends.
  add("_grid_5x5_dart_edge", with_curves(sheet(5, 5), {grid_curve(5, {{2, 2}, {3, 2}})}));
}

std::vector<NamedMesh> build_all() {
  std::vector<NamedMesh> out;
  auto add = [&](std::string name, ControlMesh m) { out.push_back({std::move(name), std::move(m)}); };
  const double disk_xy = 0.05, disk_z = 0.1;
  auto disk = [&](const std::string& types, bool half, std::uint32_t seed, std::vector<FeatureCurve> curves = {}) {
    ControlMesh m = fan(types, half);
    m.curves = std::move(curves);
    return perturbed(linear_split(m), seed, disk_xy, disk_z);
  };

  // --- Pure quads ----------------------------------------------------------------------------
  add("quad_grid_4x4", quad_grid(4, 4));
  add("quad_grid_5x3_perturbed", perturbed(quad_grid(5, 3, 1.0), 101, 0.03, 0.08));
  // Disks of n quads around an interior extraordinary vertex (split once: rings of valence 4).
  add("quad_disk_valence3", disk("qqq", false, 102));
  add("quad_disk_valence5", disk("qqqqq", false, 103));
  add("quad_disk_valence6", disk("qqqqqq", false, 104));
  add("quad_disk_valence8", disk("qqqqqqqq", false, 105));
  // Boundary vertices with 3 and 5 faces (regular: 2).
  add("quad_halfdisk_faces3", disk("qqq", true, 106));
  add("quad_halfdisk_faces5", disk("qqqqq", true, 107));
  add_grid_cases(out, "quad", [](int nx, int ny) { return quad_grid(nx, ny); }, 110);
  // An inner crease through an extraordinary vertex (sectors of 2 and 3 faces), and a dart at one.
  add("quad_disk_valence5_crease", disk("qqqqq", false, 120, {curve({1, 0, 3})}));
  add("quad_disk_valence3_dart", disk("qqq", false, 121, {curve({1, 0})}));
  // Closed.
  add("cube", cube());
  add("cube_split_once", perturbed(linear_split(cube()), 130, 0.03, 0.03));
  {
    ControlMesh c = cube();  // the 12 cube edges sharp: corners with three one-face sectors
    for (const Face& f : c.faces)
      for (int i = 0; i < 4; ++i)
        if (f[i] < f[(i + 1) % 4]) c.curves.push_back(curve({f[i], f[(i + 1) % 4]}));
    add("cube_split_once_sharp_edges", perturbed(linear_split(c), 131, 0.03, 0.03));
  }
  {
    ControlMesh c = cube();  // the boundary of one face as a closed crease loop
    const Face& top = c.faces.front();
    c.curves.push_back(curve({top[0], top[1], top[2], top[3]}, true));
    add("cube_split_once_crease_loop", perturbed(linear_split(c), 132, 0.03, 0.03));
  }

  // --- Pure triangles ------------------------------------------------------------------------
  add("tri_grid_4x4", tri_grid(4, 4));
  add("tri_grid_5x4_perturbed", perturbed(tri_grid(5, 4, 1.0), 201, 0.03, 0.08));
  add("tri_disk_valence3", disk("ttt", false, 202));
  add("tri_disk_valence4", disk("tttt", false, 203));
  add("tri_disk_valence5", disk("ttttt", false, 204));
  add("tri_disk_valence7", disk("ttttttt", false, 205));
  add("tri_disk_valence8", disk("tttttttt", false, 206));
  // Boundary vertices with 2 and 4 faces (regular: 3), and 1 (a corner).
  add("tri_halfdisk_faces2", disk("tt", true, 207));
  add("tri_halfdisk_faces4", disk("tttt", true, 208));
  add_grid_cases(out, "tri", [](int nx, int ny) { return tri_grid(nx, ny); }, 210);
  add("tri_disk_valence7_crease", disk("ttttttt", false, 220, {curve({1, 0, 4})}));
  add("tri_disk_valence5_dart", disk("ttttt", false, 221, {curve({1, 0})}));
  // Closed.
  add("tetrahedron", tetrahedron());
  add("octahedron", octahedron());
  add("icosahedron", icosahedron());
  add("icosphere_split_once", perturbed(on_sphere(linear_split(icosahedron()), 1.0), 230, 0.02, 0.02));
  {
    ControlMesh o = octahedron();  // the equator as a closed crease: crease vertices with 2 + 2 faces
    o.curves.push_back(curve({nearest(o, Vec3(1, 0, 0)), nearest(o, Vec3(0, 1, 0)), nearest(o, Vec3(-1, 0, 0)),
                              nearest(o, Vec3(0, -1, 0))},
                             true));
    add("octahedron_crease_equator", perturbed(o, 231, 0.05, 0.05));
  }
  {
    ControlMesh ico = icosahedron();  // one sharp edge: two darts of valence 5
    ico.curves.push_back(curve({ico.faces[0][0], ico.faces[0][1]}));
    add("icosahedron_dart_edge", perturbed(ico, 232, 0.05, 0.05));
  }

  // --- Hybrids -------------------------------------------------------------------------------
  add("hybrid_sheet_4x4", hybrid_sheet(4, 4));
  add("hybrid_sheet_6x4_perturbed", perturbed(hybrid_sheet(6, 4, 1.0), 301, 0.03, 0.08));
  {
    Random rng(302);  // each cell a quad or two triangles (either diagonal), at random
    std::vector<char> types(36);
    for (char& t : types) t = rng.coin() ? 'q' : (rng.coin() ? 'r' : 'f');
    add("hybrid_grid_6x6_random",
        perturbed(grid_sheet(6, 6, 1.0, [&](int i, int j) { return types[6 * j + i]; }), 303, 0.02, 0.05));
  }
  // Mixed interior vertices with a given cyclic sequence of faces.
  add("hybrid_disk_qqttt", disk("qqttt", false, 310));        // the regular mixed vertex
  add("hybrid_disk_qtttt", disk("qtttt", false, 311));        // 1 quad + 4 triangles
  add("hybrid_disk_qqqt", disk("qqqt", false, 312));          // 3 quads + 1 triangle
  add("hybrid_disk_qtqt", disk("qtqt", false, 313));          // alternating 2 + 2
  add("hybrid_disk_qqtt", disk("qqtt", false, 314));          // adjacent 2 + 2
  add("hybrid_disk_qtqtt", disk("qtqtt", false, 315));        // 2 + 3, quads apart
  add("hybrid_disk_qqqqqt", disk("qqqqqt", false, 316));      // 5 quads + 1 triangle
  add("hybrid_disk_qttttttt", disk("qttttttt", false, 317));  // 1 quad + 7 triangles
  // Mixed boundary vertices.
  add("hybrid_halfdisk_qt", disk("qt", true, 320));
  add("hybrid_halfdisk_tqt", disk("tqt", true, 321));
  add("hybrid_halfdisk_qtq", disk("qtq", true, 322));
  // Features across the junction of the hybrid sheet.
  {
    const int nx = 6, ny = 4;
    add("hybrid_sheet_6x4_crease", perturbed(with_curves(hybrid_sheet(nx, ny), {grid_curve(nx, row(2, 0, nx))}), 330, 0.02, 0.05));
    add("hybrid_sheet_6x4_dart", perturbed(with_curves(hybrid_sheet(nx, ny), {grid_curve(nx, row(2, 0, 3))}), 331, 0.02, 0.05));
    add("hybrid_sheet_6x4_corners",
        perturbed(with_curves(hybrid_sheet(nx, ny), {grid_curve(nx, {{3, 0}, {3, 1}, {3, 2}, {3, 3}, {3, 4}})}, {grid_vertex(nx, 3, 2)}), 332,
                  0.02, 0.05));
  }
  add("hybrid_disk_qqttt_crease", disk("qqttt", false, 333, {curve({1, 0, 3})}));
  add("hybrid_disk_qtqtt_dart", disk("qtqtt", false, 334, {curve({1, 0})}));
  // Closed hybrids.
  add("triangular_prism", triangular_prism());
  add("cube_split_faces", perturbed(cube_with_split_faces(3), 340, 0.03, 0.03));
  add("cuboctahedron", cuboctahedron());
  add("rhombicuboctahedron", perturbed(rhombicuboctahedron(), 341, 0.05, 0.05));
  add("hybrid_sphere", perturbed(on_sphere(linear_split(cuboctahedron()), 1.0), 342, 0.02, 0.02));
  return out;
}

const std::vector<NamedMesh>& corpus() {
  static const std::vector<NamedMesh> meshes = build_all();
  return meshes;
}

template <class Pred>
std::vector<NamedMesh> select(Pred pred) {
  std::vector<NamedMesh> out;
  for (const NamedMesh& m : corpus())
    if (pred(m.mesh)) out.push_back(m);
  return out;
}

int count_quads(const ControlMesh& m) {
  return static_cast<int>(std::count_if(m.faces.begin(), m.faces.end(), [](const Face& f) { return f.is_quad(); }));
}

}  // namespace

ControlMesh quad_grid(int nx, int ny, double size) { return grid_sheet(nx, ny, size, [](int, int) { return 'q'; }); }

ControlMesh tri_grid(int nx, int ny, double size) { return grid_sheet(nx, ny, size, [](int, int) { return 'r'; }); }

ControlMesh hybrid_sheet(int nx, int ny, double size) {
  return grid_sheet(nx, ny, size, [nx](int i, int) { return i < nx / 2 ? 'q' : 'r'; });
}

std::vector<NamedMesh> all() { return corpus(); }

std::vector<NamedMesh> pure_quads() {
  return select([](const ControlMesh& m) { return count_quads(m) == m.num_faces(); });
}

std::vector<NamedMesh> pure_triangles() {
  return select([](const ControlMesh& m) { return count_quads(m) == 0; });
}

std::vector<NamedMesh> hybrids() {
  return select([](const ControlMesh& m) { return count_quads(m) > 0 && count_quads(m) < m.num_faces(); });
}

ControlMesh by_name(const std::string& name) {
  for (const NamedMesh& m : corpus())
    if (m.name == name) return m.mesh;
  throw std::out_of_range("corpus: no mesh named \"" + name + "\"");
}

ControlMesh with_shifted_copy(const ControlMesh& m, double dx) {
  ControlMesh two = m;
  two.curves.clear();
  const int V = m.num_vertices();
  two.positions.conservativeResize(2 * V, 3);
  two.positions.bottomRows(V) = m.positions;
  two.positions.bottomRows(V).col(0).array() += dx;
  for (Face copy : m.faces) {
    for (int i = 0; i < copy.size(); ++i) copy.v[i] += V;
    two.faces.push_back(copy);
  }
  return two;
}

}  // namespace subflow::corpus
