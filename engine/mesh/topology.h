#pragma once
// Half-edge connectivity of a hybrid triangle/quad mesh with sharp-edge tags and vertex kinds
// (ENGINE.md §1). Pure topology: no positions. Built once, then read-only; every subdivision
// level, basis table and sparsity pattern is derived from it.
//
// Half-edges are the face corners: half-edge h = face_first(f) + i runs from face vertex i to
// vertex i+1 of face f. Around a vertex, twin(prev(h)) turns counter-clockwise and
// next(twin(h)) clockwise.

#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "engine/mesh/control_mesh.h"

namespace subflow {

enum class VertexKind : std::uint8_t {
  Smooth,  // no sharp edge
  Dart,    // one sharp edge: subdivided like a smooth vertex
  Crease,  // two sharp edges: cubic B-spline curve rule
  Corner,  // three or more sharp edges, listed, or a boundary vertex with one face: interpolated
};

/// Which edges are sharp beyond the mesh boundary, and which vertices are corners.
struct SharpTags {
  std::vector<std::pair<int, int>> edges;  // vertex pairs, either order
  std::vector<int> corners;
};

class Topology {
 public:
  /// Builds connectivity and tags. Throws InvalidInputError naming the element for: a vertex
  /// index out of range, a repeated vertex in a face, an edge with more than two faces,
  /// inconsistent orientation, a non-manifold or unused vertex, a sharp edge that is not a
  /// mesh edge. Pointers refer to the job format ("/mesh/faces/17").
  static Topology build(int num_vertices, std::vector<Face> faces, const SharpTags& tags = {});

  /// Replaces the sharp tags (boundary edges stay sharp) and recomputes the vertex kinds.
  void tag(const SharpTags& tags);

  int num_vertices() const { return num_vertices_; }
  int num_faces() const { return static_cast<int>(faces_.size()); }
  int num_edges() const { return static_cast<int>(edge_vertices_.size()); }
  int num_halfedges() const { return static_cast<int>(he_origin_.size()); }
  int num_quads() const { return num_quads_; }

  const std::vector<Face>& faces() const { return faces_; }
  const Face& face(int f) const { return faces_[f]; }
  int face_size(int f) const { return face_first_[f + 1] - face_first_[f]; }
  int face_first(int f) const { return face_first_[f]; }
  /// Index of quad f among the quads (its face point in the next level), or -1 for a triangle.
  int quad_index(int f) const { return quad_index_[f]; }

  // Half-edges.
  int origin(int h) const { return he_origin_[h]; }
  int target(int h) const { return he_origin_[next(h)]; }
  int face_of(int h) const { return he_face_[h]; }
  int next(int h) const {
    const int f = he_face_[h], first = face_first_[f], n = face_first_[f + 1] - first;
    return h + 1 - first == n ? first : h + 1;
  }
  int prev(int h) const {
    const int f = he_face_[h], first = face_first_[f], n = face_first_[f + 1] - first;
    return h == first ? first + n - 1 : h - 1;
  }
  int twin(int h) const { return he_twin_[h]; }  // -1 on the mesh boundary
  int edge_of(int h) const { return he_edge_[h]; }
  /// Next outgoing half-edge counter-clockwise around origin(h), -1 past a boundary.
  int ccw(int h) const { int p = twin(prev(h)); return p; }
  /// Next outgoing half-edge clockwise around origin(h), -1 past a boundary.
  int cw(int h) const { int t = twin(h); return t < 0 ? -1 : next(t); }

  // Edges.
  std::pair<int, int> edge_vertices(int e) const { return edge_vertices_[e]; }
  bool edge_sharp(int e) const { return edge_sharp_[e] != 0; }
  bool edge_boundary(int e) const { return edge_faces_[e] == 1; }
  /// A half-edge of edge e (the one with a twin-less side when e is a boundary edge).
  int edge_halfedge(int e) const { return edge_he_[e]; }

  // Vertices.
  VertexKind kind(int v) const { return vertex_kind_[v]; }
  bool is_sharp_vertex(int v) const { return vertex_kind_[v] == VertexKind::Crease || vertex_kind_[v] == VertexKind::Corner; }
  bool on_boundary(int v) const { return vertex_boundary_[v] != 0; }
  int num_sharp_edges(int v) const { return vertex_sharp_count_[v]; }
  /// The outgoing half-edges of v, counter-clockwise; for a boundary vertex the first one is
  /// the boundary edge with no face clockwise of it.
  std::span<const int> outgoing(int v) const {
    return {vertex_out_.data() + vertex_out_first_[v], vertex_out_.data() + vertex_out_first_[v + 1]};
  }
  /// Number of faces around v (its valence in faces).
  int num_vertex_faces(int v) const { return vertex_out_first_[v + 1] - vertex_out_first_[v]; }
  /// Number of edge neighbours of v (faces + 1 on the boundary).
  int valence(int v) const { return num_vertex_faces(v) + (on_boundary(v) ? 1 : 0); }
  /// Calls fn(edge, neighbour) for every edge incident to v, counter-clockwise.
  template <class Fn>
  void for_each_edge(int v, Fn&& fn) const {
    const auto out = outgoing(v);
    for (int h : out) fn(edge_of(h), target(h));
    if (on_boundary(v) && !out.empty()) {
      const int in = prev(out.back());
      fn(edge_of(in), origin(in));
    }
  }
  const std::vector<int>& listed_corners() const { return listed_corners_; }
  /// The sharp edges as vertex pairs (both boundary and tagged), for building a child level.
  std::vector<std::pair<int, int>> sharp_edge_pairs() const;
  /// Edge id of (a, b), or -1.
  int find_edge(int a, int b) const;

 private:
  int num_vertices_ = 0;
  int num_quads_ = 0;
  std::vector<Face> faces_;
  std::vector<int> face_first_;  // F + 1
  std::vector<int> quad_index_;
  std::vector<int> he_origin_, he_face_, he_twin_, he_edge_;
  std::vector<std::pair<int, int>> edge_vertices_;
  std::vector<std::uint8_t> edge_sharp_, edge_faces_;
  std::vector<int> edge_he_;
  std::vector<VertexKind> vertex_kind_;
  std::vector<std::uint8_t> vertex_boundary_, vertex_sharp_count_;
  std::vector<int> vertex_out_first_, vertex_out_;  // CSR of outgoing half-edges, ccw order
  std::vector<int> listed_corners_;
};

}  // namespace subflow
