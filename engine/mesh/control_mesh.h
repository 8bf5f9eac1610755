#pragma once
// The designer's input: a hybrid triangle/quad control mesh with its sharp feature curves,
// corners and optional co-normals (API.md "Job request", ENGINE.md §1).

#include <Eigen/Core>
#include <array>
#include <vector>

namespace subflow {

/// #V by 3 matrix of points, one row per vertex.
using Points = Eigen::Matrix<double, Eigen::Dynamic, 3>;

/// A triangle (v[3] == -1) or a quad, counter-clockwise seen from the front.
struct Face {
  std::array<int, 4> v{-1, -1, -1, -1};

  static Face tri(int a, int b, int c) { return Face{{a, b, c, -1}}; }
  static Face quad(int a, int b, int c, int d) { return Face{{a, b, c, d}}; }
  int size() const { return v[3] < 0 ? 3 : 4; }
  bool is_quad() const { return v[3] >= 0; }
  int operator[](int i) const { return v[i]; }
  bool operator==(const Face&) const = default;
};

/// A boundary or inner sharp feature curve: a chain of mesh edges (ENGINE.md §1).
struct FeatureCurve {
  std::vector<int> vertices;
  bool closed = false;
  /// One per curve vertex or empty: co-normals of the piece left of the directed curve.
  std::vector<Eigen::Vector3d> conormals;
  /// Inner curves only: co-normals of the piece on the right.
  std::vector<Eigen::Vector3d> conormals_right;
};

struct ControlMesh {
  Points positions;
  std::vector<Face> faces;
  std::vector<FeatureCurve> curves;
  std::vector<int> corners;

  int num_vertices() const { return static_cast<int>(positions.rows()); }
  int num_faces() const { return static_cast<int>(faces.size()); }
};

}  // namespace subflow
