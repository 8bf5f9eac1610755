// The tangential relaxation of Willmore flows (engine/flow/tangential_relaxation.h).
#include "engine/flow/tangential_relaxation.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "engine/flow/mean_curvature_flow.h"
#include "engine/mesh/build_topology.h"
#include "tests/corpus/corpus.h"

namespace subflow {
namespace {

TEST(TangentialRelaxation, LeavesTheInputLayoutAndItsRigidMotionsUnchanged) {
  ControlMesh m = corpus::hybrid_sheet(6, 5, 1.0);
  for (int v = 0; v < m.num_vertices(); ++v) m.positions(v, 2) = 0.3 * std::sin(2 * m.positions(v, 0) + m.positions(v, 1));
  const Topology t = build_topology(m);
  const TangentialRelaxation relaxation(t, moving_vertices(t), m.positions);
  Points X = m.positions;
  relaxation.apply(X, 0.5);
  EXPECT_LT((X - m.positions).cwiseAbs().maxCoeff(), 1e-15);
  // Rotated and moved as a whole: the layout is the same, so nothing moves.
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  Points moved = (m.positions * R.transpose()).rowwise() + Eigen::RowVector3d(0.3, -1, 2);
  const Points before = moved;
  relaxation.apply(moved, 0.5);
  EXPECT_LT((moved - before).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(TangentialRelaxation, DampsAPairingOfControlPointsWithinTheTangentPlane) {
  const ControlMesh m = corpus::quad_grid(8, 8, 1.0);
  const Topology t = build_topology(m);
  const std::vector<char> moving = moving_vertices(t);
  const TangentialRelaxation relaxation(t, moving, m.positions);
  // Columns pair up two by two (the mode that broke the spherical cap), within the plane.
  Points X = m.positions;
  for (int v = 0; v < m.num_vertices(); ++v)
    if (moving[v]) X(v, 0) += ((v % 9) % 2 ? 0.02 : -0.02);
  const double before = (X - m.positions).norm();
  for (int sweep = 0; sweep < 20; ++sweep) relaxation.apply(X, 0.05);
  EXPECT_LT((X - m.positions).norm(), 0.5 * before);
  EXPECT_LT(X.col(2).cwiseAbs().maxCoeff(), 1e-15);  // tangential: the flat sheet stays flat
}

}  // namespace
}  // namespace subflow
