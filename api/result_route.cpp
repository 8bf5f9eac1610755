// GET /v1/jobs/{id}/result (API.md "Result"): kept apart from api/routes.cpp because its
// rendering budget and the deferral to the server's render pool are the server hardening's
// (issue 14), while the other routes evolve with the registry.

#include <charconv>
#include <new>

#include "api/query_params.h"
#include "api/render_cache.h"
#include "api/routes.h"
#include "engine/core/text.h"
#include "engine/io/gltf.h"

namespace subflow {
namespace {

using nlohmann::json;

Response not_found(const std::string& what) { return problem_response(make_problem(404, "not-found", "Not found", what)); }

Response text_response(std::string content_type, std::string body) {
  Response r;
  r.set_header("Content-Type", std::move(content_type));
  r.body = std::move(body);
  return r;
}

/// 422 at the `level` parameter (problem+json with `parameter`, like invalid_query).
Response render_too_large(int level, std::size_t estimate, std::size_t limit) {
  Problem p = make_problem(422, "render-too-large", "Rendering too large",
                           "the rendering at level " + std::to_string(level) + " would take about " + std::to_string(estimate >> 20) +
                               " MiB; the limit is " + std::to_string(limit >> 20) + " MiB: ask for a lower level");
  Response r = problem_response(p);
  json body = p.to_json();
  body["parameter"] = "level";
  r.body = body.dump(-1, ' ', false, json::error_handler_t::replace);
  return r;
}

}  // namespace

Response ApiService::result(const Request& request, const std::string& id) const {
  // ?fromat=obj answered glb before: a parameter this route does not take is refused.
  if (auto unknown = reject_unknown_params(request, {"format", "surface", "level"})) return std::move(*unknown);
  const ResultLookup found = registry_.result(id);
  using Kind = ResultLookup::Kind;
  switch (found.kind) {
    case Kind::NotFound: return not_found("no job " + id);
    case Kind::NotReady:
      return problem_response(make_problem(409, "result-not-ready", "Result not ready",
                                           "the job is " + std::string(to_string(found.state)) + "; follow /v1/jobs/" + id + "/events"));
    case Kind::NoResult:
      return problem_response(make_problem(409, "no-result", "No result",
                                           "the job " + std::string(to_string(found.state)) + " without a result"));
    case Kind::Expired:
      return problem_response(make_problem(410, "result-expired", "Result expired",
                                           "the result of job " + id + " was deleted or passed its time-to-live"));
    case Kind::Ready: break;
  }
  OutputOptions out = found.output;
  if (const auto v = request.param("format")) {
    const auto f = output_format_from_string(*v);
    if (!f) return invalid_query("format", "format is glb, gltf or obj, not '" + *v + "'");
    out.format = *f;
  }
  if (const auto v = request.param("surface")) {
    const auto s = surface_kind_from_string(*v);
    if (!s) return invalid_query("surface", "surface is limit or control, not '" + *v + "'");
    out.surface = *s;
  }
  if (const auto v = request.param("level")) {
    const auto n = parse_number<int>(*v);
    if (!n || *n < 0 || *n > 6) return invalid_query("level", "level is a whole number from 0 to 6, not '" + *v + "'");
    out.level = *n;
  }
  if (out.surface == SurfaceKind::Control) out.level = 0;  // the control mesh has no level
  // Refused before anything is built: one level more is four times the bytes, and a rendering
  // beyond the budget would take memory from every other request.
  if (const std::size_t estimate = found.result->estimated_bytes(out.format, out.surface, out.level);
      estimate > settings_.max_render_bytes)
    return render_too_large(out.level, estimate, settings_.max_render_bytes);

  const auto respond = [id, out](std::shared_ptr<const std::string> bytes) {
    Response r;
    r.set_header("Content-Type", media_type(out.format));
    r.set_header("Content-Disposition", "attachment; filename=\"" + id + "." + extension(out.format) + "\"");
    r.shared_body = std::move(bytes);
    return r;
  };
  const std::shared_ptr<RenderCache> cache = settings_.render_cache;
  if (!cache) {
    const auto bytes = found.result->render(out.format, out.surface, out.level);
    Response r = text_response(media_type(out.format), *bytes);
    r.set_header("Content-Disposition", "attachment; filename=\"" + id + "." + extension(out.format) + "\"");
    return r;
  }
  if (auto kept = cache->find(*found.result, out.format, out.surface, out.level)) return respond(std::move(kept));
  auto render = [cache, result = found.result, out, respond]() -> Response {
    try {
      return respond(cache->get(*result, out.format, out.surface, out.level));
    } catch (const std::bad_alloc&) {
      return problem_response(make_problem(503, "out-of-memory", "Out of memory", "the rendering did not fit in memory; retry later"));
    } catch (const std::exception& e) {
      return problem_response(make_problem(500, "internal-error", "Internal error", e.what()));
    }
  };
  if (!settings_.defer_renders) return render();
  Response r;
  r.deferred = std::move(render);
  return r;
}

}  // namespace subflow
