#pragma once
// Local refinement around one face (ENGINE.md §4, "Memory"): the faces of M(k) around the
// face's corners, relabelled canonically, refined three more times on their own. Everything
// strictly inside the face depends on that neighbourhood alone, so a result computed once per
// configuration (the canonical key) serves every face with the same surroundings. Used for the
// basis tables at the Gaussian knots and for exact curvature at output vertices.

#include <span>
#include <string>
#include <vector>

#include "engine/fem/quadrature.h"
#include "engine/mesh/topology.h"

namespace subflow {

/// The faces of M(k) around the corners of one face, relabelled locally in a canonical order
/// (corners of the face first, then each corner's fan counter-clockwise from the face), with
/// the sharp tags and listed corners that apply to them.
struct Neighbourhood {
  std::vector<int> global;  // local vertex -> vertex of M(k)
  std::vector<Face> faces;  // local faces; faces[0] is the face itself, in its own vertex order
  SharpTags tags;
  std::string key;          // equal keys <=> identical local configurations
};

class NeighbourhoodBuilder {
 public:
  explicit NeighbourhoodBuilder(const Topology& t) : t_(t), local_(t.num_vertices(), -1) {}

  /// The neighbourhood of face f, written into n (its buffers are reused).
  void build(int f, Neighbourhood& n);

 private:
  static void append(std::string& key, int x) { key.append(reinterpret_cast<const char*>(&x), sizeof x); }

  int local_of(int v, Neighbourhood& n) {
    if (local_[v] < 0) {
      local_[v] = static_cast<int>(n.global.size());
      n.global.push_back(v);
      if (std::binary_search(t_.listed_corners().begin(), t_.listed_corners().end(), v)) n.tags.corners.push_back(local_[v]);
    }
    return local_[v];
  }

  /// Adds face_of(h) with its vertices starting at origin(h).
  void add_face(int f, int h, Neighbourhood& n) {
    seen_faces_.push_back(f);
    Face face;
    const int size = t_.face_size(f);
    for (int i = 0; i < size; ++i, h = t_.next(h)) face.v[i] = local_of(t_.origin(h), n);
    for (int i = 0, g = h; i < size; ++i, g = t_.next(g)) {
      const int e = t_.edge_of(g);
      if (t_.edge_sharp(e) && !t_.edge_boundary(e)) n.tags.edges.emplace_back(face[i], face[(i + 1) % size]);
    }
    n.faces.push_back(face);
  }

  const Topology& t_;
  std::vector<int> local_;
  std::vector<int> seen_faces_;
};

/// Basis weights of the local level-k vertices at the knots of local face 0.
struct LocalKnots {
  int num_local = 0;
  std::vector<std::vector<double>> w;  // per knot: kNumDerivatives x num_local
  std::vector<double> weight;          // per knot
};

/// Basis weights at `points` (face parameters of local face 0) of the local level-k vertices,
/// from three local subdivisions; each point must lie strictly inside a regular cell.
/// Throws NumericalError otherwise.
LocalKnots evaluate_local(const Neighbourhood& nb, std::span<const QuadraturePoint> points);

/// The quadrature rule of a face of `size` corners.
std::span<const QuadraturePoint> face_rule(int size);

}  // namespace subflow
