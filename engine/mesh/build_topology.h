#pragma once
// From a designer's control mesh to validated topology: checks what the half-edge builder
// cannot see (non-finite coordinates, curves that are not edge chains, co-normal counts) and
// turns curves and corners into sharp tags (ENGINE.md §1).

#include "engine/mesh/control_mesh.h"
#include "engine/mesh/topology.h"

namespace subflow {

/// Validates `mesh` and builds its topology. Throws InvalidInputError with a JSON pointer
/// into the job format for the first problem found.
Topology build_topology(const ControlMesh& mesh);

/// The sharp tags of `mesh`: every edge of every curve, and the listed corners.
/// Throws InvalidInputError if a curve is not a chain of mesh edges (checked by build_topology).
SharpTags sharp_tags(const ControlMesh& mesh);

}  // namespace subflow
