#pragma once
// glTF 2.0 output of a tessellated surface (API.md "Result", format=glb|gltf), and the choice
// of file format by extension for `subflow run -o OUT.(glb|gltf|obj)` (API.md "Offline use").
//
// Layout (Khronos glTF 2.0 specification §3.7 meshes, §4.4 GLB):
//  - one scene -> one node -> one mesh with up to two TRIANGLES primitives: the triangle-patch
//    faces and the quad-patch faces (each quad split along its shorter diagonal), each present
//    only if it has faces, each with its own material (triangle patches yellow, quad patches
//    grey, as the seed paper colours them);
//  - every primitive has its own vertex set (only the vertices its faces use, re-indexed), so
//    its POSITION (with exact float min/max), NORMAL (unit) and, when the tessellation has
//    mean curvature, `_MEAN_CURVATURE` (float SCALAR) accessors are its own;
//  - indices are uint16 when they fit (below the restart value 65535), else uint32;
//  - asset.generator is "Subflow <version>", asset.extras is GltfOptions::extras plus "name".

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "engine/io/output_options.h"
#include "engine/subdivision/tessellation.h"

namespace subflow {

struct GltfOptions {
  /// Name of the surface: asset.extras.name, and the mesh and node name when not empty.
  std::string name;
  /// Carried into asset.extras (e.g. the final metrics). Must be a JSON object (or null).
  nlohmann::json extras = nlohmann::json::object();
};

/// \brief The surface as a binary glTF (.glb): 12-byte header, JSON chunk padded with spaces,
/// BIN chunk padded with zeros, every chunk and buffer view 4-byte aligned.
/// \throws std::invalid_argument if the tessellation has no faces, a face index is out of
///         range, a position is not finite as a float, or extras is not an object.
///         Non-finite mean curvature values are written as 0; zero or non-finite normals as
///         the unit fallback (0, 0, 1).
std::vector<std::uint8_t> write_glb(const Tessellation& tess, const GltfOptions& options);

/// \brief The same asset as glTF JSON (.gltf) with its one buffer embedded as a
/// `data:application/octet-stream;base64,` URI. The buffer bytes equal the GLB BIN chunk.
/// \throws as write_glb().
std::string write_gltf(const Tessellation& tess, const GltfOptions& options);

/// \brief The output format named by the extension of `path` (.glb, .gltf, .obj; any case).
/// \throws std::invalid_argument for any other extension, or none.
OutputFormat format_from_extension(const std::string& path);

/// \brief The file extension of a format, without the dot: "glb", "gltf" or "obj" (the same
/// words as the API's `format=` query).
const char* extension(OutputFormat format);

/// \brief The media type of a format (API.md "Result"): "model/gltf-binary",
/// "model/gltf+json" or "model/obj".
const char* media_type(OutputFormat format);

/// \brief Writes the surface to `path` in the format its extension names (glTF options are
/// ignored for OBJ).
/// \throws std::invalid_argument on an unknown extension (before touching the file system),
///         std::invalid_argument as write_glb(), std::runtime_error if the file cannot be written.
void write_surface_file(const std::string& path, const Tessellation& tess, const GltfOptions& options);

}  // namespace subflow
