#pragma once
// A finished job's surface and its renderings (API.md "Result"): shared by the service
// (GET /v1/jobs/{id}/result, rendered lazily per format/surface/level and memoised) and the
// offline tool (`subflow run`), so both write the same files.

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <tuple>

#include <nlohmann/json.hpp>

#include "api/job.h"
#include "engine/flow/flow_run.h"
#include "engine/io/gltf.h"
#include "engine/mesh/topology.h"
#include "engine/subdivision/tessellation.h"

namespace subflow {

/// asset.extras of a result: {job (the normalised job without its mesh), metrics (final
/// figures at level k+1 and the step count), stop_reason}.
nlohmann::json result_extras(const Job& job, const FlowResult& result);

/// The surface to write: the limit surface at `level` with _MEAN_CURVATURE, or the control mesh.
Tessellation result_surface(const Topology& topology, const Points& X, SurfaceKind surface, int level);

/// The bytes of `tess` in `format` (glb, gltf with an embedded buffer, obj).
/// \throws std::invalid_argument as write_glb().
std::string render_surface(const Tessellation& tess, OutputFormat format, const GltfOptions& options);

/// \brief The final surface of a succeeded job and its memoised renderings. Thread-safe.
class JobResult {
 public:
  JobResult(Topology topology, Points X, std::string name, nlohmann::json extras);

  /// The rendering in (format, surface, level); built on first request (under this result's
  /// lock, so two requests for the same rendering build it once) and kept.
  std::shared_ptr<const std::string> render(OutputFormat format, SurfaceKind surface, int level);
  /// Bytes of the renderings kept so far.
  std::size_t rendered_bytes() const;

 private:
  const Topology topology_;
  const Points X_;
  const std::string name_;
  const nlohmann::json extras_;
  mutable std::mutex mutex_;
  std::map<std::tuple<int, int, int>, std::shared_ptr<const std::string>> renders_;
};

}  // namespace subflow
