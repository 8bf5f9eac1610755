#include "api/job_result.h"

#include <algorithm>
#include <atomic>
#include <utility>

#include "engine/fem/vertex_curvature.h"
#include "engine/io/gltf.h"
#include "engine/io/obj.h"

namespace subflow {

nlohmann::json result_extras(const Job& job, const FlowResult& result) {
  nlohmann::json parameters = job_to_json(job);
  parameters.erase("mesh");  // the control mesh is the input, not a parameter
  const SurfaceMetrics& f = result.final_metrics;
  nlohmann::json metrics = {{"area", f.area},
                            {"willmore_energy", f.willmore_energy},
                            {"max_abs_mean_curvature", f.max_abs_mean_curvature},
                            {"quadrature_level", f.quadrature_level},
                            {"steps", result.history.empty() ? 0 : result.history.back().step}};
  if (f.volume) metrics["volume"] = *f.volume;
  return {{"job", parameters}, {"metrics", metrics}, {"stop_reason", to_string(result.stop)}};
}

Tessellation result_surface(const Topology& topology, const Points& X, SurfaceKind surface, int level) {
  return surface == SurfaceKind::Limit ? limit_tessellation_with_curvature(topology, X, level) : control_tessellation(topology, X);
}

std::string render_surface(const Tessellation& tess, OutputFormat format, const GltfOptions& options) {
  switch (format) {
    case OutputFormat::Glb: {
      const std::vector<std::uint8_t> bytes = write_glb(tess, options);
      return std::string(bytes.begin(), bytes.end());
    }
    case OutputFormat::Gltf: return write_gltf(tess, options);
    case OutputFormat::Obj: return write_obj(tess);
  }
  return {};
}

namespace {
std::atomic<std::uint64_t> next_serial{1};
}  // namespace

JobResult::JobResult(Topology topology, Points X, std::string name, nlohmann::json extras)
    : topology_(std::move(topology)), X_(std::move(X)), name_(std::move(name)), extras_(std::move(extras)), serial_(next_serial++) {}

std::shared_ptr<const std::string> JobResult::render(OutputFormat format, SurfaceKind surface, int level) {
  if (surface == SurfaceKind::Control) level = 0;  // the control mesh has no level
  const auto key = std::make_tuple(static_cast<int>(format), static_cast<int>(surface), level);
  std::lock_guard lock(mutex_);
  if (const auto it = renders_.find(key); it != renders_.end())
    if (auto alive = it->second.lock()) return alive;
  const Tessellation tess = result_surface(topology_, X_, surface, level);
  auto bytes = std::make_shared<const std::string>(render_surface(tess, format, GltfOptions{name_, extras_}));
  renders_[key] = bytes;
  return bytes;
}

std::size_t JobResult::estimated_bytes(OutputFormat format, SurfaceKind surface, int level) const {
  // Per level-`level` face of a quad patch (a triangle patch has fewer): about one output
  // vertex (position, normal, curvature) and one face. Measured on the catenoid (384 faces):
  // glb 27-28 bytes at levels 2 and 4, 35 at level 6; gltf (base64) 36-37 and 46; obj 122-128
  // and 134. The factors here are above all of those, so the estimate is an upper bound.
  std::size_t per_face = 40;
  if (format == OutputFormat::Gltf) per_face = 54;
  else if (format == OutputFormat::Obj) per_face = 150;
  const std::size_t faces = static_cast<std::size_t>(topology_.num_faces()) *
                            (surface == SurfaceKind::Control ? 1 : std::size_t{1} << (2 * std::max(level, 0)));
  return 4096 + extras_.dump().size() + faces * per_face;
}

std::size_t JobResult::rendered_bytes() const {
  std::lock_guard lock(mutex_);
  std::size_t n = 0;
  for (const auto& [key, weak] : renders_)
    if (const auto bytes = weak.lock()) n += bytes->size();
  return n;
}

}  // namespace subflow
