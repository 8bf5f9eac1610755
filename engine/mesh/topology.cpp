#include "engine/mesh/topology.h"

#include <algorithm>
#include <cstdint>
#include <string>

#include "engine/core/errors.h"

namespace subflow {
namespace {

std::string face_pointer(int f) { return "/mesh/faces/" + std::to_string(f); }

}  // namespace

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

  // Edges: group half-edges by their undirected vertex pair, bucketed by the lower vertex
  // (a counting sort: buckets hold a vertex's few edges), numbered by (lower, upper) vertex.
  std::vector<int> lower(H), upper(H);
  for (int h = 0; h < H; ++h) {
    const int a = t.he_origin_[h], b = t.target(h);
    lower[h] = std::min(a, b);
    upper[h] = std::max(a, b);
  }
  std::vector<int> bucket_first(num_vertices + 1, 0);
  for (int h = 0; h < H; ++h) ++bucket_first[lower[h] + 1];
  for (int v = 0; v < num_vertices; ++v) bucket_first[v + 1] += bucket_first[v];
  std::vector<int> bucket(H), fill(bucket_first.begin(), bucket_first.end() - 1);
  for (int h = 0; h < H; ++h) bucket[fill[lower[h]]++] = h;
  t.he_twin_.assign(H, -1);
  t.he_edge_.assign(H, -1);
  t.edge_vertices_.reserve(H / 2 + 1);
  for (int v = 0; v < num_vertices; ++v) {
    const auto first = bucket.begin() + bucket_first[v], last = bucket.begin() + bucket_first[v + 1];
    // Insertion sort by (upper vertex, half-edge): a bucket holds a handful of half-edges.
    for (auto i = first + (first != last); i < last; ++i)
      for (auto j = i; j != first && (upper[*(j - 1)] > upper[*j] || (upper[*(j - 1)] == upper[*j] && *(j - 1) > *j)); --j)
        std::iter_swap(j - 1, j);
    for (auto i = first; i != last;) {
      auto j = i + 1;
      while (j != last && upper[*j] == upper[*i]) ++j;
      const int h0 = *i;
      if (j - i > 2) {
        const int f = t.he_face_[*(i + 2)];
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
        const int h1 = *(i + 1);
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
