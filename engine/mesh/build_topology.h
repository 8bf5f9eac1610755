#pragma once
// From a designer's control mesh to validated topology: checks what the half-edge builder
// cannot see (non-finite coordinates, curves that are not edge chains, co-normal counts and
// lengths) and
// turns curves and corners into sharp tags (ENGINE.md §1).

#include <string>

#include "engine/mesh/control_mesh.h"
#include "engine/mesh/topology.h"

namespace subflow {

/// How far the length of a prescribed co-normal may be from 1 (rounding in a designer's tool,
/// 12 printed digits): beyond it the data is not a co-normal, and guessing what was meant
/// (normalising 1e160 or 1e-200 vectors) had silently dropped the control (issue 14).
inline constexpr double kConormalUnitTolerance = 1e-3;

/// A prescribed co-normal as the flow uses it: [0, 0, 0] stays zero (no control there, the
/// Navier condition), a vector of length 1 ± kConormalUnitTolerance is normalised.
/// \throws InvalidInputError at `pointer` for a non-finite vector or any other length.
Eigen::Vector3d checked_conormal(const Eigen::Vector3d& n, const std::string& pointer);

/// Validates `mesh` and builds its topology. Throws InvalidInputError with a JSON pointer
/// into the job format for the first problem found.
Topology build_topology(const ControlMesh& mesh);

/// The sharp tags of `mesh`: every edge of every curve, and the listed corners.
/// Throws InvalidInputError if a curve is not a chain of mesh edges (checked by build_topology).
SharpTags sharp_tags(const ControlMesh& mesh);

}  // namespace subflow
