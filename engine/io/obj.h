#pragma once
// Wavefront OBJ: the control mesh in (API.md "Job request", mesh given as OBJ text) and a
// tessellated surface out (API.md "Result", format=obj).

#include <string>
#include <string_view>

#include "engine/mesh/control_mesh.h"
#include "engine/subdivision/tessellation.h"

namespace subflow {

/// \brief Reads the vertices and faces of a Wavefront OBJ text.
///
/// Only `v` and `f` lines are used; every other statement (vt, vn, o, g, s, usemtl, mtllib,
/// l, ...), comments (`#` to the end of the line), blank lines and `\r\n` line ends are
/// ignored. A `v` line needs at least 3 coordinates (extra ones, e.g. w or colours, are
/// ignored). Face corners may be written `a`, `a/b`, `a//c` or `a/b/c`; only the vertex index
/// `a` is used. Indices are 1-based; negative ones count back from the last vertex defined so
/// far (-1 is the latest). Faces must have 3 or 4 corners.
///
/// Non-finite coordinates are accepted: the topology validation reports them with the rest.
/// The returned mesh has no feature curves or corners.
///
/// \throws InvalidInputError with pointer() == `pointer` and a detail that starts with
///         "line N: " (1-based) for malformed numbers, index 0, indices out of range, `v`
///         lines with fewer than 3 coordinates and faces with other than 3 or 4 corners.
ControlMesh read_obj(std::string_view text, const std::string& pointer = "/mesh/obj");

/// \brief read_obj() on the contents of a file.
/// \throws std::runtime_error if the file cannot be read; InvalidInputError as read_obj().
ControlMesh read_obj_file(const std::string& path);

/// \brief The tessellation as OBJ text: a header comment, one `v` and one `vn` line per vertex
/// (shortest decimal form that reads back to the same double), then one `f` line per face in
/// `a//a` form; quads stay quads. Without normals (normals.rows() != positions.rows()) the
/// `vn` lines are left out and faces are written `a b c`.
std::string write_obj(const Tessellation& tess);

}  // namespace subflow
