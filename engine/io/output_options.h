#pragma once
// What a job returns (API.md "Result"): file format, which surface, tessellation depth.

namespace subflow {

enum class OutputFormat { Glb, Gltf, Obj };
enum class SurfaceKind {
  Limit,    // the exact limit surface tessellated at `level`
  Control,  // the control mesh M(0) itself
};

struct OutputOptions {
  OutputFormat format = OutputFormat::Glb;
  SurfaceKind surface = SurfaceKind::Limit;
  int level = 3;  // limit tessellation depth, 0..6
};

}  // namespace subflow
