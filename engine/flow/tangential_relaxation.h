#pragma once
// Keeps the control mesh's tangential layout during a Willmore flow.
//
// The Willmore stepper's velocity is normal in the continuum, but the control points' discrete
// velocity has small tangential parts (M⁻¹ of a normal load is not normal at the control points)
// and nothing restores them: they accumulate, e.g. the rings of a polar disk pair up two by two,
// until the parametrisation degenerates and the flow blows up (ENGINE.md §11). After each step,
// every moving control point is moved within its tangent plane towards the layout it had at the
// start. The layout is each point's generalised barycentric coordinates w_ij over its edge
// neighbours j, fitted once on the input: Σ_j w_ij = 1, P⁰_i (Σ_j w_ij x⁰_j − x⁰_i) = 0, and
// closest to the uniform weights 1/k. A sweep moves
//   x_i ← x_i + λ P_i (Σ_j w_ij x_j − x_i),   P = I − n nᵀ,
// which is zero on the input and on every rigid motion or scaling of it, and damps fastest the
// high-frequency tangential modes, the ones that pair points up.
// The move is tangential to the control polygon, so it changes the limit surface only at second
// order; but the discrete optimum of a flow generally has a layout other than the input's, so
// relaxing towards the input biases fixed points a little. Hence it is the job's choice
// (flow.tangential_relaxation, default off). Measured at rate 0.05 (τ = 0.002 unless said):
// - spherical cap, 145 vertices: without it the rings pair up two by two and the run blows up
//   near step 1000; with it W is steady for 1600 steps (0.7993, exact 0.8418 at this size);
// - stretched closed cuboctahedron, 42 vertices: W settles at 12.75 instead of 13.22 and stops
//   creeping up (4π = 12.57); at 162 vertices 12.612 against 12.607 without;
// - Navier tube (τ = 0.01, 200 steps): area 4.88469 against 4.88416 without, catenoid 4.88379;
// - the tri-pipe examples run without the seed's regularisation (the tilted one diverged
//   without regularisation before).
// Tried and dropped: projecting each step on the normals (stable, but the projected flow stalls
// short of the optimum: tri-pipe W 0.61 instead of 0.33); smoothing each step's tangential part
// (does not stop the pairing); relaxing only the oscillating part of the layout deviation (the
// same bias: a hybrid mesh's own layout oscillates between its triangle and quad rows).

#include <Eigen/Geometry>
#include <vector>

#include "engine/mesh/control_mesh.h"
#include "engine/mesh/topology.h"

namespace subflow {

class TangentialRelaxation {
 public:
  /// `moving`: per vertex, whether the flow moves it. X0: the layout to keep.
  TangentialRelaxation(const Topology& t, const std::vector<char>& moving, const Points& X0);

  /// One relaxation sweep with rate lambda in (0, 1].
  void apply(Points& X, double lambda) const;

 private:
  Eigen::Vector3d normal(const Points& X, int i) const;

  const Topology& topology_;
  std::vector<int> vertices_;               // the moving ones
  std::vector<int> neighbour_first_, neighbours_;
  std::vector<double> weights_;             // w_ij, parallel to neighbours_
};

}  // namespace subflow
