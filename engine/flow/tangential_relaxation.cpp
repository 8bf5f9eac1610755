#include "engine/flow/tangential_relaxation.h"

#include <Eigen/Dense>

#include "engine/mesh/vector_area.h"

namespace subflow {

TangentialRelaxation::TangentialRelaxation(const Topology& t, const std::vector<char>& moving, const Points& X0)
    : topology_(t) {
  std::vector<std::vector<int>> around(t.num_vertices());
  for (int e = 0; e < t.num_edges(); ++e) {
    const auto [a, b] = t.edge_vertices(e);
    around[a].push_back(b);
    around[b].push_back(a);
  }
  neighbour_first_.push_back(0);
  for (int v = 0; v < t.num_vertices(); ++v) {
    if (!moving[v] || around[v].size() < 3) continue;
    vertices_.push_back(v);
    neighbours_.insert(neighbours_.end(), around[v].begin(), around[v].end());
    neighbour_first_.push_back(static_cast<int>(neighbours_.size()));
  }
  // Weights closest to uniform with the input point as their tangential barycentre:
  // w = u + Aᵀ (A Aᵀ)⁻¹ (b − A u), A = [tangent-frame coordinates of the edges; 1ᵀ], b = (0, 0, 1).
  for (std::size_t i = 0; i < vertices_.size(); ++i) {
    const int first = neighbour_first_[i], k = neighbour_first_[i + 1] - first;
    const Eigen::Vector3d n = normal(X0, static_cast<int>(i)), e1 = n.unitOrthogonal(), e2 = n.cross(e1);
    Eigen::MatrixXd A(3, k);
    for (int j = 0; j < k; ++j) {
      const Eigen::Vector3d edge = (X0.row(neighbours_[first + j]) - X0.row(vertices_[i])).transpose();
      A.col(j) << edge.dot(e1), edge.dot(e2), 1.0;
    }
    const Eigen::VectorXd u = Eigen::VectorXd::Constant(k, 1.0 / k);
    const Eigen::Vector3d b(0, 0, 1);
    const Eigen::Matrix3d AAt = A * A.transpose();
    Eigen::VectorXd w = u + A.transpose() * AAt.ldlt().solve(b - A * u);
    if (!w.allFinite()) w = u;  // a degenerate fan (all neighbours collinear): plain umbrella
    weights_.insert(weights_.end(), w.data(), w.data() + k);
  }
}

Eigen::Vector3d TangentialRelaxation::normal(const Points& X, int i) const {
  const Eigen::Vector3d n = vertex_vector_area(topology_, X, vertices_[i]);
  const double length = n.norm();
  return length > 0 ? Eigen::Vector3d(n / length) : Eigen::Vector3d::UnitZ();
}

void TangentialRelaxation::apply(Points& X, double lambda) const {
  std::vector<Eigen::Vector3d> move(vertices_.size());
  for (std::size_t i = 0; i < vertices_.size(); ++i) {
    Eigen::Vector3d barycentre = Eigen::Vector3d::Zero();
    for (int k = neighbour_first_[i]; k < neighbour_first_[i + 1]; ++k) barycentre += weights_[k] * X.row(neighbours_[k]).transpose();
    const Eigen::Vector3d n = normal(X, static_cast<int>(i)), d = barycentre - X.row(vertices_[i]).transpose();
    move[i] = lambda * (d - n.dot(d) * n);
  }
  for (std::size_t i = 0; i < vertices_.size(); ++i) X.row(vertices_[i]) += move[i].transpose();
}

}  // namespace subflow
