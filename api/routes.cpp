#include "api/routes.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <sstream>

#include "api/job_runner.h"
#include "api/query_params.h"
#include "api/static_site.h"
#include "engine/core/text.h"
#include "engine/flow/metrics_csv.h"
#include "engine/io/gltf.h"

namespace subflow {
namespace {

using nlohmann::json;

Response not_found(const std::string& what) { return problem_response(make_problem(404, "not-found", "Not found", what)); }

Response method_not_allowed(const Request& request, std::string allow) {
  // Every GET resource also answers HEAD (ApiService::handle).
  if (allow.rfind("GET", 0) == 0) allow.insert(3, ", HEAD");
  Response r = problem_response(make_problem(405, "method-not-allowed", "Method not allowed",
                                             request.method + " is not allowed on " + request.path + " (allowed: " + allow + ")"));
  r.set_header("Allow", allow);
  return r;
}

Response text_response(std::string content_type, std::string body) {
  Response r;
  r.set_header("Content-Type", std::move(content_type));
  r.body = std::move(body);
  return r;
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

/// The media type without parameters, lower case: "application/json; charset=utf-8" → "application/json".
std::string media_type_of(const std::string& content_type) {
  std::string t = lower(content_type.substr(0, content_type.find(';')));
  const auto b = t.find_first_not_of(" \t"), e = t.find_last_not_of(" \t");
  return b == std::string::npos ? std::string() : t.substr(b, e - b + 1);
}

std::vector<std::string> all_keys(const ServiceSettings& s) {
  std::vector<std::string> keys;
  for (const std::string& k : s.api_keys)
    if (!k.empty()) keys.push_back(k);
  return keys;
}

/// Constant-time comparison of the API key (no early exit on the first differing byte).
bool same_secret(const std::string& a, const std::string& b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ (i < b.size() ? b[i] : 0));
  return diff == 0;
}

constexpr std::string_view kIndexHtml = R"(<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>Subflow</title></head>
<body><h1>Subflow</h1>
<p>Freeform surface design with geometric PDEs on hybrid subdivision surfaces, as an HTTP service.</p>
<ul>
<li><a href="/openapi.yaml">OpenAPI 3.1 description</a></li>
<li><a href="/v1/info">/v1/info</a> (version, workers, limits)</li>
<li><a href="/v1/schemas/job.schema.json">Job request schema</a></li>
<li><a href="/v1/jobs">Recent jobs</a></li>
<li><a href="/metrics">Prometheus metrics</a>, <a href="/healthz">/healthz</a>, <a href="/readyz">/readyz</a></li>
</ul>
<p>Submit a job: <code>curl -H 'Content-Type: application/json' --data @examples/catenoid.json http://HOST/v1/jobs</code></p>
<p>The web front-end is not built, or this server was not pointed at it: run
<code>scripts/setup &amp;&amp; scripts/build</code> (or <code>npm ci &amp;&amp; npm run build</code> in <code>web/</code>),
then start <code>subflow serve --web-root web/dist</code> (also <code>SUBFLOW_WEB_ROOT</code>).</p>
</body></html>
)";

}  // namespace

ApiService::ApiService(JobRegistry& registry, BasisCache& cache, ServiceSettings settings)
    : registry_(registry), cache_(cache), settings_(std::move(settings)), keys_(all_keys(settings_)) {}

std::string ApiService::sse_frame(const JobEvent& event) {
  return "id: " + std::to_string(event.id) + "\nevent: " + event.type + "\ndata: " + event.data + "\n\n";
}

std::optional<std::string> ApiService::caller(const Request& request) const {
  if (keys_.empty()) return "";
  const std::string auth = request.header("authorization");
  constexpr std::string_view kBearer = "bearer ";
  if (auth.size() <= kBearer.size() || lower(auth.substr(0, kBearer.size())) != kBearer) return std::nullopt;
  const std::string presented = auth.substr(kBearer.size());
  // Every key is compared, whichever matches, so the time says nothing about which or how many.
  std::size_t match = keys_.size();
  for (std::size_t i = 0; i < keys_.size(); ++i)
    if (same_secret(presented, keys_[i])) match = i;
  if (match == keys_.size()) return std::nullopt;
  return "key-" + std::to_string(match);  // the job's owner: an index, never the key itself
}

void ApiService::add_cors(const Request& request, Response& response) const {
  const std::string origin = request.header("origin");
  if (origin.empty() || settings_.cors_origins.empty()) return;
  const bool any = std::find(settings_.cors_origins.begin(), settings_.cors_origins.end(), "*") != settings_.cors_origins.end();
  if (!any && std::find(settings_.cors_origins.begin(), settings_.cors_origins.end(), origin) == settings_.cors_origins.end()) return;
  response.set_header("Access-Control-Allow-Origin", any ? "*" : origin);
  if (!any) response.set_header("Vary", "Origin");
  response.set_header("Access-Control-Expose-Headers", "Location, Retry-After, X-Request-Id");
}

Response ApiService::handle(const Request& request) const {
  Response response;
  try {
    if (request.method == "OPTIONS") {
      response.status = 204;
      response.set_header("Access-Control-Allow-Methods", "GET, HEAD, POST, DELETE, OPTIONS");
      response.set_header("Access-Control-Allow-Headers", "Authorization, Content-Type, Last-Event-ID");
      response.set_header("Access-Control-Max-Age", "600");
      response.set_header("Allow", "GET, HEAD, POST, DELETE, OPTIONS");
    } else if ((request.path == "/v1" || request.path.rfind("/v1/", 0) == 0) && !caller(request)) {
      response = problem_response(make_problem(401, "unauthorized", "Unauthorized",
                                               "this server needs an API key: send Authorization: Bearer KEY"));
      response.set_header("WWW-Authenticate", "Bearer realm=\"subflow\"");
    } else if (request.method == "HEAD") {
      // HEAD is GET without the body (RFC 9110 §9.3.2): the same status and headers, and the
      // length the body would have had; an event stream is answered with its headers only.
      Request get = request;
      get.method = "GET";
      response = route(get);
      response.set_header("Content-Length", std::to_string(response.body.size()));
      response.body.clear();
      if (response.stream) {
        response.stream.reset();
        response.set_header("Content-Length", "0");
      }
    } else {
      response = route(request);
    }
  } catch (const ProblemError& e) {
    response = problem_response(e.problem());
  } catch (const std::exception& e) {
    response = problem_response(make_problem(500, "internal-error", "Internal error", e.what()));
  }
  add_cors(request, response);
  return response;
}

Response ApiService::route(const Request& request) const {
  const std::string& path = request.path;
  const std::string& method = request.method;
  auto only_get = [&](auto&& f) -> Response { return method == "GET" ? f() : method_not_allowed(request, "GET"); };

  if (path == "/")
    return only_get([&] {
      if (auto page = serve_site_file(settings_.web_root, path)) return std::move(*page);
      Response r = text_response("text/html; charset=utf-8", std::string(kIndexHtml));
      r.set_header("Cache-Control", "no-cache");  // a front-end built later is seen on reload
      return r;
    });
  if (path == "/healthz") return only_get([] { return json_response(200, R"({"status":"ok"})"); });
  if (path == "/readyz")
    return only_get([&] {
      if (registry_.closed())
        return problem_response(make_problem(503, "shutting-down", "Shutting down", "the server is not accepting jobs"));
      return json_response(200, R"({"status":"ready"})");
    });
  if (path == "/metrics")
    return only_get([&] { return text_response("text/plain; version=0.0.4; charset=utf-8", prometheus_text()); });
  if (path == "/openapi.yaml")
    return only_get([&] {
      const auto it = settings_.documents.find("openapi.yaml");
      if (it == settings_.documents.end()) return not_found("no OpenAPI document in this build");
      return text_response("application/yaml", it->second);
    });
  if (path == "/v1/info") return only_get([&] { return info(); });
  if (path == "/v1/schemas")
    return only_get([&] {
      json names = json::array();
      for (const auto& [name, text] : settings_.documents) names.push_back(name);
      return json_response(200, json{{"schemas", names}}.dump());
    });
  if (path.rfind("/v1/schemas/", 0) == 0)
    return only_get([&] {
      std::string name = path.substr(12);
      if (!settings_.documents.count(name) && settings_.documents.count(name + ".schema.json")) name += ".schema.json";
      const auto it = settings_.documents.find(name);
      if (it == settings_.documents.end()) return not_found("no schema named '" + path.substr(12) + "'");
      const bool yaml = name.size() > 5 && name.substr(name.size() - 5) == ".yaml";
      return text_response(yaml ? "application/yaml" : "application/schema+json", it->second);
    });
  if (path == "/v1/jobs" || path == "/v1/jobs/") {
    if (method == "POST") return submit(request);
    if (method == "GET") return list(request);
    return method_not_allowed(request, "GET, POST");
  }
  if (path.rfind("/v1/jobs/", 0) == 0) {
    const std::string rest = path.substr(9);
    const std::size_t slash = rest.find('/');
    const std::string id = rest.substr(0, slash);
    const std::string tail = slash == std::string::npos ? "" : rest.substr(slash + 1);
    return job_route(request, id, tail);
  }
  // Everything else outside /v1 may be a file of the web front-end (its scripts and styles).
  if (method == "GET" && path != "/v1" && path.rfind("/v1/", 0) != 0)
    if (auto file = serve_site_file(settings_.web_root, path)) return std::move(*file);
  return not_found("no resource at " + path);
}

Response ApiService::submit(const Request& request) const {
  const std::string type = media_type_of(request.header("content-type"));
  if (type != "application/json" && !(type.size() > 5 && type.substr(type.size() - 5) == "+json"))
    return problem_response(make_problem(415, "unsupported-media-type", "Unsupported media type",
                                         "a job is sent as application/json, not '" + request.header("content-type") + "'"));
  if (request.body.size() > settings_.max_body_bytes)
    return problem_response(make_problem(413, "payload-too-large", "Payload too large",
                                         "the body has " + std::to_string(request.body.size()) + " bytes; the limit is " +
                                             std::to_string(settings_.max_body_bytes)));
  Job job = parse_job_text(request.body, settings_.job_limits);  // ProblemError → 400 / 422
  check_flow_available(job);                                     // 422 at /flow/type for flows this build lacks
  if (job.flow.type != FlowType::None && job.flow.max_steps > settings_.max_steps)
    return problem_response(limit_exceeded("/flow/max_steps", "max_steps is at most " + std::to_string(settings_.max_steps) +
                                                                  " on this server, not " + std::to_string(job.flow.max_steps)));
  if (auto refused = check_job_memory(job, settings_.max_job_bytes)) return problem_response(*refused);
  const auto id = registry_.submit(std::move(job), caller(request).value_or(""));
  if (!id) {
    if (registry_.closed())
      return problem_response(make_problem(503, "shutting-down", "Shutting down", "the server is not accepting jobs"));
    Response r = problem_response(make_problem(
        503, "queue-full", "Queue full",
        "all " + std::to_string(registry_.limits().queue_capacity) + " queue places are taken; retry later"));
    r.set_header("Retry-After", std::to_string(settings_.retry_after_seconds));
    return r;
  }
  Response r = json_response(202, registry_.status(*id).value_or(json::object()).dump());
  r.set_header("Location", "/v1/jobs/" + *id);
  return r;
}

Response ApiService::list(const Request& request) const {
  if (auto unknown = reject_unknown_params(request, {"limit", "state"})) return std::move(*unknown);
  std::size_t limit = 50;
  if (const auto v = request.param("limit")) {
    const auto n = parse_number<std::size_t>(*v);
    if (!n || *n < 1 || *n > 1000) return invalid_query("limit", "limit is a whole number from 1 to 1000, not '" + *v + "'");
    limit = *n;
  }
  std::optional<JobState> state;
  if (const auto v = request.param("state")) {
    state = job_state_from_string(*v);
    if (!state) return invalid_query("state", "state is queued, running, succeeded, failed or cancelled, not '" + *v + "'");
  }
  // With API keys a caller lists only its own jobs; without, owner "" is everyone's.
  return json_response(200, json{{"jobs", registry_.list(limit, state, caller(request).value_or(""))}}.dump());
}

Response ApiService::job_route(const Request& request, const std::string& id, const std::string& tail) const {
  const std::string& method = request.method;
  // Another key's job is answered exactly like an unknown id (404, not 403): a caller learns
  // nothing of jobs that are not its own. The owner never changes, so one check here covers
  // every route below, result() included.
  if (registry_.owner(id) != caller(request)) return not_found("no job " + id);
  if (tail.empty()) {
    if (method == "GET") {
      const auto status = registry_.status(id);
      return status ? json_response(200, status->dump()) : not_found("no job " + id);
    }
    if (method == "DELETE") {
      const auto state = registry_.cancel(id);
      if (!state) return not_found("no job " + id);
      bool final = is_final(*state);
      if (!final) final = is_final(registry_.wait_final(id, settings_.cancel_wait).value_or(JobState::Cancelled));
      const auto status = registry_.status(id);
      if (!status) return not_found("no job " + id);
      return json_response(final ? 200 : 202, status->dump());
    }
    return method_not_allowed(request, "GET, DELETE");
  }
  if (method != "GET") return method_not_allowed(request, "GET");
  if (tail == "events") {
    if (auto unknown = reject_unknown_params(request, {"last_event_id"})) return std::move(*unknown);
    std::uint64_t after = 0;
    std::string last = request.header("last-event-id");
    if (last.empty()) last = request.param("last_event_id").value_or("");
    if (const auto n = parse_number<std::uint64_t>(last)) after = *n;
    Response r;
    r.set_header("Content-Type", "text/event-stream");
    r.set_header("Cache-Control", "no-cache");
    r.set_header("X-Accel-Buffering", "no");
    r.stream = EventStream{id, after};
    return r;
  }
  if (tail == "metrics") {
    if (auto unknown = reject_unknown_params(request, {"format"})) return std::move(*unknown);
    const std::string format = request.param("format").value_or("json");
    if (format != "json" && format != "csv") return invalid_query("format", "format is json or csv, not '" + quote_excerpt(format) + "'");
    const auto view = registry_.metrics(id);
    if (!view) return not_found("no job " + id);
    // Row by row from memory and the spill file: a long history is never copied whole.
    std::string body;
    if (format == "csv") {
      body = metrics_csv_header() + "\n";
      view->log->for_each(0, view->rows, [&](const StepMetrics& m) { body += metrics_csv_row(m) + "\n"; });
      return text_response("text/csv; charset=utf-8", std::move(body));
    }
    body = "[";
    view->log->for_each(0, view->rows, [&](const StepMetrics& m) {
      if (body.size() > 1) body += ',';
      body += metrics_event_json(m).dump();
    });
    body += ']';
    return json_response(200, std::move(body));
  }
  if (tail == "result") return result(request, id);
  return not_found("no resource at " + request.path);
}

Response ApiService::info() const {
  json flows = json::array();
  for (FlowType t : {FlowType::None, FlowType::MeanCurvature, FlowType::Willmore}) {
    Job probe;
    probe.flow.type = t;
    try {
      check_flow_available(probe);
      flows.push_back(to_string(t));
    } catch (const ProblemError&) {
    }
  }
  json body = {{"name", "subflow"},
                     {"version", settings_.version},
                     {"api_version", "v1"},
                     {"workers", settings_.workers},
                     {"job_threads", settings_.job_threads},
                     {"flows", flows},
                     {"formats", {"glb", "gltf", "obj"}},
                     {"auth_required", !keys_.empty()},
                     {"limits",
                      {{"queue_capacity", registry_.limits().queue_capacity},
                       {"max_body_bytes", settings_.max_body_bytes},
                       {"job_time_limit_seconds", settings_.job_time_limit.count()},
                       {"result_ttl_seconds", registry_.limits().result_ttl.count()},
                       {"basis_cache_bytes", cache_.byte_limit()},
                       {"finished_jobs_bytes", registry_.limits().finished_jobs_bytes},
                       {"finished_jobs_spill_bytes", registry_.limits().finished_jobs_spill_bytes},
                       {"job_metrics_memory_bytes", registry_.limits().job_metrics_memory_bytes},
                       {"max_steps", settings_.max_steps},
                       {"max_json_depth", settings_.job_limits.max_depth},
                       {"max_vertices", settings_.job_limits.max_vertices},
                       {"max_faces", settings_.job_limits.max_faces},
                       {"max_curves", settings_.job_limits.max_curves},
                       {"max_document_bytes", settings_.job_limits.max_document_bytes},
                       {"max_job_bytes", settings_.max_job_bytes},
                       {"max_render_bytes", settings_.max_render_bytes},
                       // "api-keys": jobs are visible to the key that made them only.
                       {"auth", keys_.empty() ? "none" : "api-keys"},
                       {"max_level", 6}}}};
  if (settings_.server_limits.is_object())
    for (const auto& [name, value] : settings_.server_limits.items()) body["limits"][name] = value;
  return json_response(200, body.dump());
}

std::string ApiService::prometheus_text() const {
  const RegistrySnapshot s = registry_.snapshot();
  const BasisCache::Stats c = cache_.stats();
  std::ostringstream o;
  o.precision(17);
  auto family = [&](const char* name, const char* type, const char* help) {
    o << "# HELP " << name << ' ' << help << "\n# TYPE " << name << ' ' << type << '\n';
  };
  auto label = [](double v) {
    std::ostringstream l;  // default precision: "0.0025", not "0.0025000000000000001"
    l << v;
    return l.str();
  };
  family("subflow_jobs", "gauge", "Jobs the registry holds, by state.");
  for (const auto& [state, n] : s.jobs_by_state) o << "subflow_jobs{state=\"" << to_string(state) << "\"} " << n << '\n';
  family("subflow_jobs_submitted_total", "counter", "Jobs accepted since start.");
  o << "subflow_jobs_submitted_total " << s.submitted << '\n';
  family("subflow_jobs_rejected_total", "counter", "Submissions refused because the queue was full or closed.");
  o << "subflow_jobs_rejected_total " << s.rejected << '\n';
  family("subflow_results_expired_total", "counter", "Results dropped after their time-to-live.");
  o << "subflow_results_expired_total " << s.expired << '\n';
  family("subflow_jobs_forgotten_total", "counter", "Finished jobs forgotten to keep the registry within its byte budgets.");
  o << "subflow_jobs_forgotten_total " << s.forgotten << '\n';
  family("subflow_finished_jobs_bytes", "gauge", "Memory held by the finished jobs' records (status, events, metrics, results).");
  o << "subflow_finished_jobs_bytes " << s.finished_bytes << '\n';
  family("subflow_finished_jobs_spill_bytes", "gauge", "Bytes of the finished jobs' metrics spill files.");
  o << "subflow_finished_jobs_spill_bytes " << s.finished_spill_bytes << '\n';
  family("subflow_queue_depth", "gauge", "Jobs waiting for a worker.");
  o << "subflow_queue_depth " << s.queue_depth << '\n';
  family("subflow_queue_capacity", "gauge", "Queue places.");
  o << "subflow_queue_capacity " << s.queue_capacity << '\n';
  family("subflow_workers", "gauge", "Worker threads.");
  o << "subflow_workers " << settings_.workers << '\n';
  family("subflow_workers_busy", "gauge", "Workers running a job.");
  o << "subflow_workers_busy " << s.running << '\n';
  family("subflow_basis_cache_hits_total", "counter", "Basis cache lookups served without building.");
  o << "subflow_basis_cache_hits_total " << c.hits << '\n';
  family("subflow_basis_cache_misses_total", "counter", "Basis cache lookups that built the entry.");
  o << "subflow_basis_cache_misses_total " << c.misses << '\n';
  family("subflow_basis_cache_evictions_total", "counter", "Basis cache entries evicted to respect the byte limit.");
  o << "subflow_basis_cache_evictions_total " << c.evictions << '\n';
  family("subflow_basis_cache_bytes", "gauge", "Bytes of the kept basis cache entries.");
  o << "subflow_basis_cache_bytes " << c.bytes << '\n';
  family("subflow_basis_cache_entries", "gauge", "Kept basis cache entries.");
  o << "subflow_basis_cache_entries " << c.entries << '\n';
  family("subflow_basis_cache_build_seconds_total", "counter", "Time spent building basis cache entries.");
  o << "subflow_basis_cache_build_seconds_total " << c.build_seconds << '\n';
  family("subflow_flow_step_seconds", "histogram", "Duration of one flow iteration (assemble, solve, regularise, metrics).");
  for (std::size_t b = 0; b < kStepSecondsBuckets.size(); ++b)
    o << "subflow_flow_step_seconds_bucket{le=\"" << label(kStepSecondsBuckets[b]) << "\"} " << s.step_buckets[b] << '\n';
  o << "subflow_flow_step_seconds_bucket{le=\"+Inf\"} " << s.step_count << '\n';
  o << "subflow_flow_step_seconds_sum " << s.step_seconds_sum << '\n';
  o << "subflow_flow_step_seconds_count " << s.step_count << '\n';
  return o.str();
}

}  // namespace subflow
