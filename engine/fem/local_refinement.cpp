#include "engine/fem/local_refinement.h"

#include <algorithm>

#include "engine/core/errors.h"
#include "engine/fem/basis_table.h"
#include "engine/fem/knot_cell.h"
#include "engine/patch/regular_cell.h"
#include "engine/patch/regular_patch.h"
#include "engine/subdivision/subdivide.h"

namespace subflow {

void NeighbourhoodBuilder::build(int f, Neighbourhood& n) {
    n.global.clear();
    n.faces.clear();
    n.tags.edges.clear();
    n.tags.corners.clear();
    n.key.clear();
    seen_faces_.clear();
    add_face(f, t_.face_first(f), n);
    for (int i = 0; i < t_.face_size(f); ++i) {
      const int c = t_.face(f)[i];
      const auto out = t_.outgoing(c);
      const int start = static_cast<int>(std::find(out.begin(), out.end(), t_.face_first(f) + i) - out.begin());
      for (std::size_t m = 0; m < out.size(); ++m) {
        const int h = out[(start + m) % out.size()];
        if (std::find(seen_faces_.begin(), seen_faces_.end(), t_.face_of(h)) == seen_faces_.end()) add_face(t_.face_of(h), h, n);
      }
    }
    for (int v : n.global) local_[v] = -1;
    // Key: faces, sharp edges, listed corners, all in local numbering.
    for (const Face& face : n.faces) {
      n.key += static_cast<char>(face.size());
      for (int i = 0; i < face.size(); ++i) append(n.key, face[i]);
    }
    n.key += '|';
    for (auto [a, b] : n.tags.edges) { append(n.key, a); append(n.key, b); }
    n.key += '|';
    for (int c : n.tags.corners) append(n.key, c);
}

namespace {

/// An outer vertex can be touched by faces of the neighbourhood that do not connect around
/// it; it then gets one local copy per fan (its own rule never reaches the face's cells).
/// Returns, for every local vertex after the split, the vertex it copies.
std::vector<int> split_nonmanifold(std::vector<Face>& faces, int num_vertices) {
  const int V = num_vertices;
  std::vector<int> original(V);
  for (int v = 0; v < V; ++v) original[v] = v;
  std::vector<std::vector<std::pair<int, int>>> corners(V);  // (face, corner) per vertex
  for (int f = 0; f < static_cast<int>(faces.size()); ++f)
    for (int i = 0; i < faces[f].size(); ++i) corners[faces[f][i]].emplace_back(f, i);
  for (int v = 0; v < V; ++v) {
    auto& cs = corners[v];
    if (cs.size() < 2) continue;
    // Union-find over the corners of v: two corners join when their faces share an edge at v.
    std::vector<int> parent(cs.size());
    for (std::size_t i = 0; i < cs.size(); ++i) parent[i] = static_cast<int>(i);
    auto find = [&](int x) { while (parent[x] != x) x = parent[x] = parent[parent[x]]; return x; };
    auto neighbours = [&](std::pair<int, int> c) {
      const Face& f = faces[c.first];
      return std::pair{f[(c.second + 1) % f.size()], f[(c.second + f.size() - 1) % f.size()]};
    };
    for (std::size_t i = 0; i < cs.size(); ++i)
      for (std::size_t j = i + 1; j < cs.size(); ++j) {
        auto [a1, b1] = neighbours(cs[i]);
        auto [a2, b2] = neighbours(cs[j]);
        if (a1 == b2 || b1 == a2 || a1 == a2 || b1 == b2) parent[find(static_cast<int>(i))] = find(static_cast<int>(j));
      }
    std::vector<int> copy_of_root(cs.size(), -1);
    for (std::size_t i = 0; i < cs.size(); ++i) {
      const int r = find(static_cast<int>(i));
      if (r == find(0)) continue;
      if (copy_of_root[r] < 0) {
        copy_of_root[r] = static_cast<int>(original.size());
        original.push_back(v);
      }
      faces[cs[i].first].v[cs[i].second] = copy_of_root[r];
    }
  }
  return original;
}

template <class Basis, std::size_t N>
void add_patch(const Basis& b, const std::array<int, N>& points, const SparseMatrix& C, std::vector<double>& w, int n) {
  const std::array<const double*, kNumDerivatives> rows = {b.f.data(), b.du.data(), b.dv.data(),
                                                            b.duu.data(), b.duv.data(), b.dvv.data()};
  for (std::size_t l = 0; l < N; ++l)
    for (SparseMatrix::InnerIterator it(C, points[l]); it; ++it)
      for (int d = 0; d < kNumDerivatives; ++d) w[d * n + it.col()] += rows[d][l] * it.value();
}

}  // namespace

LocalKnots evaluate_local(const Neighbourhood& nb, std::span<const QuadraturePoint> points) {
  const int n = static_cast<int>(nb.global.size());
  std::vector<Face> faces = nb.faces;
  const std::vector<int> original = split_nonmanifold(faces, n);
  const int n_split = static_cast<int>(original.size());
  SharpTags tags = nb.tags;
  if (n_split > n) {  // tags at split (outer) vertices cannot matter: drop them
    std::vector<char> split(n, 0);
    for (int c = n; c < n_split; ++c) split[original[c]] = 1;
    std::erase_if(tags.edges, [&](auto e) { return split[e.first] || split[e.second]; });
    std::erase_if(tags.corners, [&](int c) { return split[c] != 0; });
  }
  Topology level = Topology::build(n_split, std::move(faces), tags);
  SparseMatrix C;  // level-3 local vertices in terms of level-k local vertices
  for (int l = 0; l < 3; ++l) {
    SubdivisionStep step = subdivide(level);
    C = l == 0 ? step.stencil : SparseMatrix(step.stencil * C);
    level = std::move(step.child);
  }
  const int size = nb.faces[0].size();
  LocalKnots out;
  out.num_local = n;
  for (const QuadraturePoint& q : points) {
    const KnotCell cell = locate_knot(size, q.u, q.v);
    const int face = cell.cell_face(0);
    std::vector<double> w(kNumDerivatives * n_split, 0.0);
    if (size == 4) {
      const auto points = quad_patch_points(level, face);
      if (!points) throw NumericalError("a quadrature knot's cell is not a regular quad (seed Lemma 1)");
      add_patch(eval_bspline(cell.s, cell.t), *points, C, w, n_split);
    } else {
      const auto points = triangle_patch_points(level, face);
      if (!points) throw NumericalError("a quadrature knot's cell is not a regular triangle (seed Lemma 1)");
      add_patch(eval_box_spline(cell.s, cell.t), *points, C, w, n_split);
    }
    std::vector<double> folded(kNumDerivatives * n, 0.0);  // copies back onto their vertex
    for (int d = 0; d < kNumDerivatives; ++d)
      for (int j = 0; j < n_split; ++j) folded[d * n + original[j]] += w[d * n_split + j];
    out.w.push_back(std::move(folded));
    out.weight.push_back(q.weight * 64);  // the cell is 1/64 of the face in parameter area
  }
  return out;
}


std::span<const QuadraturePoint> face_rule(int size) {
  if (size == 4) return quad_rule();
  return triangle_rule();
}

}  // namespace subflow
