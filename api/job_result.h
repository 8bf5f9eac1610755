#pragma once
// A finished job's surface and its renderings (API.md "Result"): shared by the service
// (GET /v1/jobs/{id}/result, rendered lazily per format/surface/level; which renderings are
// kept is api/render_cache.h's budget, not this class's) and the offline tool (`subflow run`),
// so both write the same files.

#include <atomic>
#include <cstdint>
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

/// \brief The final surface of a succeeded job and its renderings. Thread-safe.
class JobResult {
 public:
  JobResult(Topology topology, Points X, std::string name, nlohmann::json extras);

  /// The rendering in (format, surface, level). Built on request under this result's lock, so
  /// two requests for the same rendering build it once; remembered only while someone holds
  /// it (a weak memo: keeping renderings is RenderCache's job, within its byte budget).
  std::shared_ptr<const std::string> render(OutputFormat format, SurfaceKind surface, int level);
  /// An upper estimate of render()'s size from the patch count and 4^level, made before
  /// rendering so that a rendering too large for the budget is refused without being built.
  std::size_t estimated_bytes(OutputFormat format, SurfaceKind surface, int level) const;
  /// Bytes of the renderings alive (held by a cache or a download) so far.
  std::size_t rendered_bytes() const;
  /// Unique per JobResult in this process (a cache key that no later result can reuse).
  std::uint64_t serial() const { return serial_; }

 private:
  const Topology topology_;
  const Points X_;
  const std::string name_;
  const nlohmann::json extras_;
  const std::uint64_t serial_;
  mutable std::mutex mutex_;
  std::map<std::tuple<int, int, int>, std::weak_ptr<const std::string>> renders_;
};

}  // namespace subflow
