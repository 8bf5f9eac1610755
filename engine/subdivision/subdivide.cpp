#include "engine/subdivision/subdivide.h"

#include "engine/core/sparse_rows.h"

#include <cmath>
#include <numbers>
#include <vector>

namespace subflow {
namespace {

/// The split position of a child vertex (§2.1) in terms of parent vertices.
class SplitPoints {
 public:
  explicit SplitPoints(const Topology& p) : p_(p), quad_face_(p.num_quads()) {
    for (int f = 0; f < p.num_faces(); ++f)
      if (p.quad_index(f) >= 0) quad_face_[p.quad_index(f)] = f;
  }
  /// Adds w times split point `c` to the current row.
  void add(SparseRowBuilder& row, int c, double w) const {
    const int V = p_.num_vertices(), E = p_.num_edges();
    if (c < V) {
      row.add(c, w);
    } else if (c < V + E) {
      auto [a, b] = p_.edge_vertices(c - V);
      row.add(a, w / 2);
      row.add(b, w / 2);
    } else {
      const Face& f = p_.face(quad_face_[c - V - E]);
      for (int i = 0; i < 4; ++i) row.add(f[i], w / 4);
    }
  }

 private:
  const Topology& p_;
  std::vector<int> quad_face_;
};

/// The averaging pass (§2.2) over the split mesh `c`, composed with the split: one stencil row
/// per child vertex in terms of the parent vertices.
SparseMatrix stencil_matrix(const Topology& parent, const Topology& c, const Interruption& interruption) {
  const int N = c.num_vertices();
  const SplitPoints split(parent);
  SparseRowBuilder row(N, parent.num_vertices(), 12 * static_cast<std::size_t>(N));
  constexpr double quad_weight = std::numbers::pi / 2, tri_weight = std::numbers::pi / 3;
  InterruptionTicker ticker(interruption, 4096);  // rows take ~0.1 µs each
  for (int v = 0; v < N; ++v) {
    ticker.tick();
    switch (c.kind(v)) {
      case VertexKind::Corner:
        split.add(row, v, 1.0);
        break;
      case VertexKind::Crease:
        split.add(row, v, 0.5);
        c.for_each_edge(v, [&](int e, int w) {
          if (c.edge_sharp(e)) split.add(row, w, 0.25);
        });
        break;
      case VertexKind::Smooth:
      case VertexKind::Dart: {
        int n_quads = 0, n_tris = 0;
        for (int h : c.outgoing(v)) (c.face_size(c.face_of(h)) == 4 ? n_quads : n_tris)++;
        const double alpha = smooth_alpha(n_quads, n_tris);
        const double total = n_quads * quad_weight + n_tris * tri_weight;
        double centre = 1.0 - alpha;
        for (int h : c.outgoing(v)) {
          const int a = c.target(h), b = c.origin(c.prev(h));
          if (c.face_size(c.face_of(h)) == 4) {
            const double w = alpha * quad_weight / total / 4;  // c_f = (v + a + d + b)/4
            centre += w;
            split.add(row, a, w);
            split.add(row, c.target(c.next(h)), w);
            split.add(row, b, w);
          } else {
            const double w = alpha * tri_weight / total;  // c_f = v/4 + 3(a + b)/8
            centre += w / 4;
            split.add(row, a, 3 * w / 8);
            split.add(row, b, 3 * w / 8);
          }
        }
        split.add(row, v, centre);
        break;
      }
    }
    row.end_row();
  }
  return row.build();
}

}  // namespace

double smooth_alpha(int n_quads, int n_tris) {
  const int n = n_quads + n_tris;
  if (n_tris == 0) return 4.0 / n;
  if (n_quads == 0) {
    const double c = 3.0 / 8 + std::cos(2 * std::numbers::pi / n) / 4;
    return 5.0 / 3 - 8.0 / 3 * c * c;
  }
  return 12.0 / (3 * n_quads + 2 * n_tris);
}

Topology refine_topology(const Topology& p) {
  const int V = p.num_vertices(), E = p.num_edges();
  std::vector<Face> faces(4 * static_cast<std::size_t>(p.num_faces()));
  for (int f = 0; f < p.num_faces(); ++f) {
    const int n = p.face_size(f), first = p.face_first(f);
    auto vert = [&](int i) { return p.face(f)[i]; };
    auto edge_point = [&](int i) { return V + p.edge_of(first + (i + n) % n); };  // on (v_i, v_i+1)
    if (n == 4) {
      const int centre = V + E + p.quad_index(f);
      for (int i = 0; i < 4; ++i) faces[4 * f + i] = Face::quad(vert(i), edge_point(i), centre, edge_point(i - 1));
    } else {
      for (int i = 0; i < 3; ++i) faces[4 * f + i] = Face::tri(vert(i), edge_point(i), edge_point(i - 1));
      faces[4 * f + 3] = Face::tri(edge_point(0), edge_point(1), edge_point(2));
    }
  }
  SharpTags tags;
  tags.corners = p.listed_corners();
  for (int e = 0; e < E; ++e)
    if (p.edge_sharp(e) && !p.edge_boundary(e)) {
      auto [a, b] = p.edge_vertices(e);
      tags.edges.emplace_back(a, V + e);
      tags.edges.emplace_back(V + e, b);
    }
  return Topology::build(V + E + p.num_quads(), std::move(faces), tags);
}

SubdivisionStep subdivide(const Topology& parent, const Interruption& interruption) {
  SubdivisionStep step{refine_topology(parent), {}};
  interruption.check();
  step.stencil = stencil_matrix(parent, step.child, interruption);
  return step;
}

}  // namespace subflow
