#include "engine/mesh/build_topology.h"

#include <cmath>
#include <sstream>
#include <string>

#include "engine/core/errors.h"

namespace subflow {
namespace {

std::string curve_pointer(std::size_t c) { return "/curves/" + std::to_string(c); }

void check_conormals(const std::vector<Eigen::Vector3d>& normals, std::size_t num_vertices, const std::string& pointer) {
  if (normals.empty()) return;
  if (normals.size() != num_vertices)
    throw InvalidInputError(pointer, "expected one co-normal per curve vertex (" + std::to_string(num_vertices) + "), got " +
                                         std::to_string(normals.size()));
  for (std::size_t i = 0; i < normals.size(); ++i) checked_conormal(normals[i], pointer + "/" + std::to_string(i));
}

}  // namespace

Eigen::Vector3d checked_conormal(const Eigen::Vector3d& n, const std::string& pointer) {
  if (!n.allFinite()) throw InvalidInputError(pointer, "co-normal is not a finite vector");
  // Exactly zero by components, not by norm: (1e-200, 0, 0) has a norm that underflows to 0
  // in squaredNorm() and would silently turn into "no control" (issue 14).
  if ((n.array() == 0).all()) return Eigen::Vector3d::Zero();
  // stableNorm: (1e160, 0, 0) overflows squaredNorm() to infinity, which normalized() turns
  // into the zero vector, again "no control" without a word.
  const double length = n.stableNorm();
  if (!(std::abs(length - 1) <= kConormalUnitTolerance)) {
    std::ostringstream detail;
    detail << "co-normal has length " << length << ": a prescribed co-normal is a unit vector (length within "
           << kConormalUnitTolerance << " of 1), or [0, 0, 0] for no control at that vertex";
    throw InvalidInputError(pointer, detail.str());
  }
  return n / length;
}

SharpTags sharp_tags(const ControlMesh& mesh) {
  SharpTags tags;
  for (const FeatureCurve& curve : mesh.curves) {
    const auto& cv = curve.vertices;
    const std::size_t segments = curve.closed ? cv.size() : cv.size() - 1;
    for (std::size_t i = 0; i < segments && cv.size() >= 2; ++i) tags.edges.emplace_back(cv[i], cv[(i + 1) % cv.size()]);
  }
  tags.corners = mesh.corners;
  return tags;
}

Topology build_topology(const ControlMesh& mesh) {
  const int V = mesh.num_vertices();
  for (int v = 0; v < V; ++v)
    if (!mesh.positions.row(v).allFinite())
      throw InvalidInputError("/mesh/vertices/" + std::to_string(v), "vertex " + std::to_string(v) + " has a non-finite coordinate");
  if (mesh.faces.empty()) throw InvalidInputError("/mesh/faces", "the mesh has no faces");

  Topology topology = Topology::build(V, mesh.faces);  // validates faces, edges, orientation

  for (std::size_t c = 0; c < mesh.curves.size(); ++c) {
    const FeatureCurve& curve = mesh.curves[c];
    const auto& cv = curve.vertices;
    const std::size_t min_size = curve.closed ? 3 : 2;
    if (cv.size() < min_size)
      throw InvalidInputError(curve_pointer(c) + "/vertices", std::string("a ") + (curve.closed ? "closed" : "open") +
                                                                  " curve needs at least " + std::to_string(min_size) + " vertices");
    for (std::size_t i = 0; i < cv.size(); ++i)
      if (cv[i] < 0 || cv[i] >= V)
        throw InvalidInputError(curve_pointer(c) + "/vertices/" + std::to_string(i),
                                "curve vertex " + std::to_string(cv[i]) + " does not exist");
    const std::size_t segments = curve.closed ? cv.size() : cv.size() - 1;
    for (std::size_t i = 0; i < segments; ++i) {
      const int a = cv[i], b = cv[(i + 1) % cv.size()];
      if (topology.find_edge(a, b) < 0)
        throw InvalidInputError(curve_pointer(c) + "/vertices/" + std::to_string((i + 1) % cv.size()),
                                "curve is not a chain of mesh edges: (" + std::to_string(a) + ", " + std::to_string(b) +
                                    ") is not an edge");
    }
    check_conormals(curve.conormals, cv.size(), curve_pointer(c) + "/conormals");
    check_conormals(curve.conormals_right, cv.size(), curve_pointer(c) + "/conormals_right");
  }
  for (std::size_t i = 0; i < mesh.corners.size(); ++i)
    if (mesh.corners[i] < 0 || mesh.corners[i] >= V)
      throw InvalidInputError("/corners/" + std::to_string(i), "corner " + std::to_string(mesh.corners[i]) + " does not exist");

  topology.tag(sharp_tags(mesh));
  return topology;
}

}  // namespace subflow
