#include "engine/mesh/topology.h"

#include <algorithm>
#include <cstdint>
#include <string>

#include "engine/core/errors.h"

namespace subflow {
namespace {

std::string face_pointer(int f) { return "/mesh/faces/" + std::to_string(f); }

std::uint64_t edge_key(int a, int b, int num_vertices) {
  auto lo = static_cast<std::uint64_t>(std::min(a, b));
  auto hi = static_cast<std::uint64_t>(std::max(a, b));
  return lo * static_cast<std::uint64_t>(num_vertices) + hi;
}

}  // namespace

int Topology::next(int h) const {
  const int f = he_face_[h];
  const int first = face_first_[f];
  const int n = face_first_[f + 1] - first;
  return first + (h - first + 1) % n;
}

int Topology::prev(int h) const {
  const int f = he_face_[h];
  const int first = face_first_[f];
  const int n = face_first_[f + 1] - first;
  return first + (h - first + n - 1) % n;
}

int Topology::find_edge(int a, int b) const {
  const auto out = outgoing(a);
  for (int h : out)
    if (target(h) == b) return he_edge_[h];
  if (on_boundary(a) && !out.empty()) {
    const int in = prev(out.back());  // the incoming boundary half-edge
    if (origin(in) == b) return he_edge_[in];
  }
  return -1;
}

std::vector<std::pair<int, int>> Topology::sharp_edge_pairs() const {
  std::vector<std::pair<int, int>> pairs;
  for (int e = 0; e < num_edges(); ++e)
    if (edge_sharp_[e]) pairs.push_back(edge_vertices_[e]);
  return pairs;
}

Topology Topology::build(int num_vertices, std::vector<Face> faces, const SharpTags& tags) {
  Topology t;
  t.num_vertices_ = num_vertices;
  t.faces_ = std::move(faces);
  const int F = t.num_faces();

  // Faces: ranges, repeated vertices, and half-edges.
  t.face_first_.resize(F + 1);
  t.quad_index_.assign(F, -1);
  int H = 0;
  for (int f = 0; f < F; ++f) {
    const Face& face = t.faces_[f];
    const int n = face.size();
    for (int i = 0; i < n; ++i) {
      if (face[i] < 0 || face[i] >= num_vertices)
        throw InvalidInputError(face_pointer(f), "face " + std::to_string(f) + " refers to vertex " +
                                                     std::to_string(face[i]) + ", which does not exist (the mesh has " +
                                                     std::to_string(num_vertices) + " vertices)");
      for (int j = 0; j < i; ++j)
        if (face[i] == face[j])
          throw InvalidInputError(face_pointer(f), "face " + std::to_string(f) + " repeats vertex " + std::to_string(face[i]));
    }
    t.face_first_[f] = H;
    if (n == 4) t.quad_index_[f] = t.num_quads_++;
    H += n;
  }
  t.face_first_[F] = H;
  t.he_origin_.resize(H);
  t.he_face_.resize(H);
  for (int f = 0; f < F; ++f)
    for (int i = 0; i < t.faces_[f].size(); ++i) {
      t.he_origin_[t.face_first_[f] + i] = t.faces_[f][i];
      t.he_face_[t.face_first_[f] + i] = f;
    }

  // Edges: group half-edges by their undirected vertex pair.
  std::vector<std::pair<std::uint64_t, int>> keyed(H);
  for (int h = 0; h < H; ++h) keyed[h] = {edge_key(t.he_origin_[h], t.target(h), num_vertices), h};
  std::sort(keyed.begin(), keyed.end());
  t.he_twin_.assign(H, -1);
  t.he_edge_.assign(H, -1);
  for (int i = 0; i < H;) {
    int j = i + 1;
    while (j < H && keyed[j].first == keyed[i].first) ++j;
    const int h0 = keyed[i].second;
    if (j - i > 2) {
      const int f = t.he_face_[keyed[i + 2].second];
      throw InvalidInputError(face_pointer(f), "edge (" + std::to_string(t.origin(h0)) + ", " + std::to_string(t.target(h0)) +
                                                   ") has more than two faces (non-manifold); face " + std::to_string(f) +
                                                   " is the third");
    }
    const int e = t.num_edges();
    t.edge_vertices_.emplace_back(t.origin(h0), t.target(h0));
    t.edge_he_.push_back(h0);
    t.edge_faces_.push_back(static_cast<std::uint8_t>(j - i));
    t.he_edge_[h0] = e;
    if (j - i == 2) {
      const int h1 = keyed[i + 1].second;
      if (t.origin(h0) == t.origin(h1)) {
        const int f = std::max(t.he_face_[h0], t.he_face_[h1]);
        throw InvalidInputError(face_pointer(f), "face " + std::to_string(f) + " is oriented inconsistently with face " +
                                                     std::to_string(std::min(t.he_face_[h0], t.he_face_[h1])) +
                                                     ": both run along edge (" + std::to_string(t.origin(h0)) + ", " +
                                                     std::to_string(t.target(h0)) + ") in the same direction");
      }
      t.he_twin_[h0] = h1;
      t.he_twin_[h1] = h0;
      t.he_edge_[h1] = e;
    }
    i = j;
  }

  // Outgoing half-edges per vertex in counter-clockwise order.
  std::vector<int> count(num_vertices + 1, 0);
  for (int h = 0; h < H; ++h) ++count[t.he_origin_[h] + 1];
  t.vertex_out_first_.assign(num_vertices + 1, 0);
  for (int v = 0; v < num_vertices; ++v) t.vertex_out_first_[v + 1] = t.vertex_out_first_[v] + count[v + 1];
  std::vector<int> any_out(num_vertices, -1), boundary_start(num_vertices, -1);
  for (int h = 0; h < H; ++h) {
    const int v = t.he_origin_[h];
    if (any_out[v] < 0) any_out[v] = h;
    if (t.he_twin_[h] < 0) {
      if (boundary_start[v] >= 0)
        throw InvalidInputError("/mesh/vertices/" + std::to_string(v),
                                "vertex " + std::to_string(v) + " is non-manifold: several separate fans of faces meet there");
      boundary_start[v] = h;
    }
  }
  t.vertex_out_.resize(H);
  t.vertex_boundary_.assign(num_vertices, 0);
  for (int v = 0; v < num_vertices; ++v) {
    if (any_out[v] < 0)
      throw InvalidInputError("/mesh/vertices/" + std::to_string(v), "vertex " + std::to_string(v) + " is not used by any face");
    const int start = boundary_start[v] >= 0 ? boundary_start[v] : any_out[v];
    t.vertex_boundary_[v] = boundary_start[v] >= 0;
    int k = t.vertex_out_first_[v];
    const int end = t.vertex_out_first_[v + 1];
    int h = start;
    do {
      if (k == end) break;
      t.vertex_out_[k++] = h;
      h = t.ccw(h);
    } while (h >= 0 && h != start);
    if (k != end)
      throw InvalidInputError("/mesh/vertices/" + std::to_string(v),
                              "vertex " + std::to_string(v) + " is non-manifold: several separate fans of faces meet there");
  }

  t.tag(tags);
  return t;
}


void Topology::tag(const SharpTags& tags) {
  const int E = num_edges();
  const int num_vertices = num_vertices_;
  // Sharp edges: every boundary edge, plus the tagged ones.
  edge_sharp_.assign(E, 0);
  for (int e = 0; e < E; ++e)
    if (edge_faces_[e] == 1) edge_sharp_[e] = 1;

  for (const auto& [a, b] : tags.edges) {
    const int e = (a >= 0 && a < num_vertices && b >= 0 && b < num_vertices) ? find_edge(a, b) : -1;
    if (e < 0)
      throw InvalidInputError("/curves", "(" + std::to_string(a) + ", " + std::to_string(b) + ") is not an edge of the mesh");
    edge_sharp_[e] = 1;
  }

  // Vertex kinds (ENGINE.md §1).
  vertex_sharp_count_.assign(num_vertices, 0);
  for (int e = 0; e < E; ++e)
    if (edge_sharp_[e]) {
      auto [a, b] = edge_vertices_[e];
      ++vertex_sharp_count_[a];
      ++vertex_sharp_count_[b];
    }
  vertex_kind_.assign(num_vertices, VertexKind::Smooth);
  for (int v = 0; v < num_vertices; ++v) {
    const int s = vertex_sharp_count_[v];
    vertex_kind_[v] = s == 0 ? VertexKind::Smooth : s == 1 ? VertexKind::Dart : s == 2 ? VertexKind::Crease : VertexKind::Corner;
    if (vertex_boundary_[v] && num_vertex_faces(v) == 1) vertex_kind_[v] = VertexKind::Corner;
  }
  for (int c : tags.corners) {
    if (c < 0 || c >= num_vertices)
      throw InvalidInputError("/corners", "corner " + std::to_string(c) + " is not a vertex of the mesh");
    vertex_kind_[c] = VertexKind::Corner;
  }
  listed_corners_ = tags.corners;
  std::sort(listed_corners_.begin(), listed_corners_.end());
  listed_corners_.erase(std::unique(listed_corners_.begin(), listed_corners_.end()), listed_corners_.end());
}

}  // namespace subflow
