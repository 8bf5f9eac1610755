#include "api/routes.h"

#include <gtest/gtest.h>

#include "api/job_runner.h"
#include "api/query_params.h"

namespace subflow {
namespace {

using nlohmann::json;

const std::string kQuad = R"({"name":"quad","mesh":{"vertices":[[0,0,0],[1,0,0],[1,1,0],[0,1,0]],"faces":[[0,1,2,3]]}})";

struct Service {
  JobRegistry registry{RegistryLimits(2, std::chrono::seconds(60))};
  BasisCache cache{64u << 20};
  ApiService api;
  explicit Service(ServiceSettings s = {}) : api(registry, cache, with_docs(std::move(s))) {}
  static ServiceSettings with_docs(ServiceSettings s) {
    s.documents["openapi.yaml"] = "openapi: 3.1.0\n";
    s.documents["job.schema.json"] = "{}";
    s.cancel_wait = std::chrono::milliseconds(10);
    return s;
  }
  Response call(std::string method, std::string target, std::string body = "", std::map<std::string, std::string> headers = {}) {
    Request r;
    r.method = std::move(method);
    std::tie(r.path, r.query) = split_target(target);
    r.headers = std::move(headers);
    if (!r.body.empty() || !body.empty()) r.headers.emplace("content-type", "application/json");
    r.body = std::move(body);
    return api.handle(r);
  }
  std::string post(const std::string& body = kQuad, std::map<std::string, std::string> headers = {}) {
    const Response r = call("POST", "/v1/jobs", body, std::move(headers));
    EXPECT_EQ(r.status, 202) << r.body;
    return json::parse(r.body).at("id");
  }
  void run_one() { run_job(registry, *registry.take_next(), cache, {}); }
};

json body_of(const Response& r) { return json::parse(r.body); }

TEST(SplitTarget, DecodesPathAndQuery) {
  const auto [path, query] = split_target("/v1/jobs%2Fx?format=glb&level=2&name=a+b%21&flag");
  EXPECT_EQ(path, "/v1/jobs/x");
  EXPECT_EQ(query.at("format"), "glb");
  EXPECT_EQ(query.at("level"), "2");
  EXPECT_EQ(query.at("name"), "a b!");
  EXPECT_EQ(query.at("flag"), "");
  EXPECT_EQ(percent_decode("%zz%4", false), "%zz%4");
}

TEST(Routes, SubmitAnswers202WithLocationAndStatus) {
  Service s;
  const Response r = s.call("POST", "/v1/jobs", kQuad);
  ASSERT_EQ(r.status, 202) << r.body;
  const json status = body_of(r);
  EXPECT_EQ(r.header("location"), "/v1/jobs/" + status.at("id").get<std::string>());
  EXPECT_EQ(status.at("state"), "queued");
  EXPECT_EQ(r.header("Content-Type"), "application/json");
  const Response got = s.call("GET", r.header("Location"));
  EXPECT_EQ(got.status, 200);
  EXPECT_EQ(body_of(got).at("id"), status.at("id"));
}

TEST(Routes, ProblemsForBadRequests) {
  Service s;
  auto expect_problem = [](const Response& r, int status, const std::string& slug, const std::string& pointer = "") {
    EXPECT_EQ(r.status, status) << r.body;
    EXPECT_EQ(r.header("Content-Type"), "application/problem+json");
    const json p = json::parse(r.body);
    EXPECT_EQ(p.at("status"), status);
    EXPECT_EQ(p.at("type"), "https://subflow.dev/problems/" + slug);
    if (!pointer.empty()) {
      EXPECT_EQ(p.at("pointer"), pointer);
    }
  };
  expect_problem(s.call("POST", "/v1/jobs", "{nope"), 400, "malformed-json");
  expect_problem(s.call("POST", "/v1/jobs", R"({"mesh":{"vertices":[],"faces":[]},"colour":1})"), 400, "invalid-job", "/colour");
  expect_problem(s.call("POST", "/v1/jobs", R"({"mesh":{"vertices":[[0,0,0],[1,0,0],[0,1,0]],"faces":[[0,1,7]]}})"), 422,
                 "unusable-geometry", "/mesh/faces/0");
  Request plain;
  plain.method = "POST";
  plain.path = "/v1/jobs";
  plain.headers["content-type"] = "text/plain";
  plain.body = kQuad;
  expect_problem(s.api.handle(plain), 415, "unsupported-media-type");
  expect_problem(s.call("GET", "/v1/jobs/unknown"), 404, "not-found");
  expect_problem(s.call("GET", "/v1/jobs/unknown/result"), 404, "not-found");
  expect_problem(s.call("GET", "/nowhere"), 404, "not-found");
  const Response put = s.call("PUT", "/v1/jobs");
  expect_problem(put, 405, "method-not-allowed");
  EXPECT_EQ(put.header("Allow"), "GET, HEAD, POST");
  expect_problem(s.call("GET", "/v1/jobs?limit=0"), 400, "invalid-query");
  expect_problem(s.call("GET", "/v1/jobs?state=sleeping"), 400, "invalid-query");
  json willmore = json::parse(kQuad);
  willmore["flow"] = {{"type", "willmore"}};
  const Response w = s.call("POST", "/v1/jobs", willmore.dump());
  if (w.status != 202) expect_problem(w, 422, "unsupported-option", "/flow/type");
}

TEST(Routes, ResultLifecycle) {
  Service s;
  const std::string id = s.post();
  const std::string base = "/v1/jobs/" + id;
  EXPECT_EQ(s.call("GET", base + "/result").status, 409);
  s.run_one();
  const Response glb = s.call("GET", base + "/result?level=1");
  ASSERT_EQ(glb.status, 200) << glb.body;
  EXPECT_EQ(glb.header("Content-Type"), "model/gltf-binary");
  EXPECT_EQ(glb.body.substr(0, 4), "glTF");
  const Response gltf = s.call("GET", base + "/result?format=gltf&level=1");
  EXPECT_EQ(gltf.header("Content-Type"), "model/gltf+json");
  EXPECT_EQ(body_of(gltf).at("asset").at("version"), "2.0");
  const Response obj = s.call("GET", base + "/result?format=obj&surface=control");
  EXPECT_EQ(obj.header("Content-Type"), "model/obj");
  EXPECT_NE(obj.body.find("\nf "), std::string::npos);
  EXPECT_EQ(s.call("GET", base + "/result?level=7").status, 400);
  EXPECT_EQ(s.call("GET", base + "/result?format=stl").status, 400);
  const Response metrics = s.call("GET", base + "/metrics");
  EXPECT_EQ(body_of(metrics).size(), 2u);  // step 0 and the final row
  const Response csv = s.call("GET", base + "/metrics?format=csv");
  EXPECT_EQ(csv.body.rfind("step,time,", 0), 0u);
  const Response del = s.call("DELETE", base);
  EXPECT_EQ(del.status, 200);
  EXPECT_EQ(body_of(del).at("state"), "succeeded");
  EXPECT_EQ(s.call("GET", base + "/result").status, 410);
}

TEST(Routes, DeleteQueuedCancelsAndRunningWaits) {
  Service s;
  const std::string a = s.post(), b = s.post();
  const Response del = s.call("DELETE", "/v1/jobs/" + b);
  EXPECT_EQ(del.status, 200);
  EXPECT_EQ(body_of(del).at("state"), "cancelled");
  auto ticket = s.registry.take_next();
  const Response running = s.call("DELETE", "/v1/jobs/" + a);
  EXPECT_EQ(running.status, 202);  // cancel requested; the worker has not stopped yet
  EXPECT_TRUE(ticket->cancel->load());
  EXPECT_EQ(s.call("GET", "/v1/jobs/" + b + "/result").status, 409);
}

TEST(Routes, QueueFullIs503WithRetryAfter) {
  Service s;
  s.post();
  s.post();
  const Response r = s.call("POST", "/v1/jobs", kQuad);
  EXPECT_EQ(r.status, 503);
  EXPECT_EQ(r.header("Retry-After"), "5");
  EXPECT_EQ(body_of(r).at("type"), "https://subflow.dev/problems/queue-full");
  EXPECT_EQ(body_of(s.call("GET", "/v1/jobs")).at("jobs").size(), 2u);
}

TEST(Routes, EventsRouteAsksForAStreamFromLastEventId) {
  Service s;
  const std::string id = s.post();
  const Response r = s.call("GET", "/v1/jobs/" + id + "/events", "", {{"last-event-id", "7"}});
  ASSERT_TRUE(r.stream);
  EXPECT_EQ(r.stream->job_id, id);
  EXPECT_EQ(r.stream->after_event_id, 7u);
  EXPECT_EQ(r.header("Content-Type"), "text/event-stream");
  EXPECT_FALSE(s.call("GET", "/v1/jobs/nope/events").stream);
  EXPECT_EQ(ApiService::sse_frame({3, "state", R"({"state":"running"})"}), "id: 3\nevent: state\ndata: {\"state\":\"running\"}\n\n");
}

TEST(Routes, ApiKeyGuardsV1Only) {
  ServiceSettings settings;
  settings.api_keys = {"s3cret"};
  Service s(settings);
  EXPECT_EQ(s.call("GET", "/v1/jobs").status, 401);
  EXPECT_EQ(s.call("GET", "/v1/jobs", "", {{"authorization", "Bearer wrong"}}).status, 401);
  EXPECT_EQ(s.call("GET", "/v1/jobs", "", {{"authorization", "Bearer s3cret"}}).status, 200);
  EXPECT_EQ(s.call("GET", "/healthz").status, 200);
  EXPECT_EQ(s.call("GET", "/metrics").status, 200);
  EXPECT_EQ(s.call("GET", "/openapi.yaml").status, 200);
}

TEST(Routes, CorsForAllowedOrigins) {
  ServiceSettings settings;
  settings.cors_origins = {"https://app.example"};
  Service s(settings);
  const Response ok = s.call("GET", "/healthz", "", {{"origin", "https://app.example"}});
  EXPECT_EQ(ok.header("Access-Control-Allow-Origin"), "https://app.example");
  const Response other = s.call("GET", "/healthz", "", {{"origin", "https://evil.example"}});
  EXPECT_EQ(other.header("Access-Control-Allow-Origin"), "");
  const Response preflight = s.call("OPTIONS", "/v1/jobs", "", {{"origin", "https://app.example"}});
  EXPECT_EQ(preflight.status, 204);
  EXPECT_NE(preflight.header("Access-Control-Allow-Headers").find("Last-Event-ID"), std::string::npos);
}

TEST(Routes, OperationsEndpoints) {
  Service s;
  s.post();
  EXPECT_EQ(body_of(s.call("GET", "/healthz")).at("status"), "ok");
  EXPECT_EQ(s.call("GET", "/readyz").status, 200);
  const json info = body_of(s.call("GET", "/v1/info"));
  EXPECT_EQ(info.at("workers"), 2);
  EXPECT_EQ(info.at("job_threads"), 1);
  EXPECT_EQ(info.at("limits").at("queue_capacity"), 2);
  EXPECT_NE(std::find(info.at("flows").begin(), info.at("flows").end(), "mean_curvature"), info.at("flows").end());
  EXPECT_EQ(s.call("GET", "/v1/schemas/job").body, "{}");
  EXPECT_EQ(s.call("GET", "/v1/schemas/job.schema.json").header("Content-Type"), "application/schema+json");
  EXPECT_EQ(s.call("GET", "/v1/schemas/nope").status, 404);
  const std::string prom = s.call("GET", "/metrics").body;
  for (const char* line : {"subflow_jobs{state=\"queued\"} 1", "subflow_queue_depth 1", "subflow_workers_busy 0",
                           "subflow_basis_cache_hits_total 0", "subflow_flow_step_seconds_bucket{le=\"+Inf\"} 0",
                           "subflow_flow_step_seconds_bucket{le=\"0.0025\"} 0"})
    EXPECT_NE(prom.find(line), std::string::npos) << line << "\n" << prom;
  EXPECT_EQ(prom.find(s.registry.list(1, std::nullopt)[0].at("id").get<std::string>()), std::string::npos);
  s.registry.close();
  EXPECT_EQ(s.call("GET", "/readyz").status, 503);
  EXPECT_EQ(s.call("POST", "/v1/jobs", kQuad).status, 503);
  EXPECT_EQ(s.call("GET", "/").header("Content-Type"), "text/html; charset=utf-8");
}


// Issue 14, reproducer 1: a byte that is not UTF-8 where the JSON parser reports it was echoed
// into the problem's detail, serialising it threw, and the throw ended the process. Every such
// request must get a parseable problem that names the byte instead.
TEST(Routes, BytesThatAreNotUtf8AreEscapedInProblemsNotThrown) {
  Service s;
  const std::string utf16 = std::string("\xff\xfe{\0\"\0m\0\"\0:\0{\0}\0}\0", 18);  // a UTF-16LE body with BOM
  for (const std::string& body : {std::string("{\"name\":\"\xff\"}"), std::string("{\"name\":1}\xc3\xa9"),
                                  std::string("\xc3\xa9"), std::string("{\"n\xc0\xafme\":2}"), utf16}) {
    const Response r = s.call("POST", "/v1/jobs", body);
    EXPECT_EQ(r.status, 400) << r.body;
    ASSERT_TRUE(json::accept(r.body)) << r.body;
    EXPECT_EQ(body_of(r).at("type"), "https://subflow.dev/problems/malformed-json") << r.body;
  }
  const Response bad = s.call("POST", "/v1/jobs", "{\"name\":\"\xff\"}");
  EXPECT_NE(body_of(bad).at("detail").get<std::string>().find("\\xFF"), std::string::npos) << bad.body;

  // The same bytes in a path, a query value, a query name and a header that is echoed.
  for (const char* target : {"/%ff", "/v1/jobs/%ff%fe", "/v1/jobs?state=%ff", "/v1/jobs?limit=%c3"}) {
    const Response r = s.call("GET", target);
    EXPECT_GE(r.status, 400) << target;
    EXPECT_LT(r.status, 500) << target << ": " << r.body;
    ASSERT_TRUE(json::accept(r.body)) << target << ": " << r.body;
  }
  const Response media = s.call("POST", "/v1/jobs", kQuad, {{"content-type", "text/\xff"}});
  EXPECT_EQ(media.status, 415);
  EXPECT_TRUE(json::accept(media.body)) << media.body;
}

// --- Issue 14: ownership, query parameters, limits -------------------------------------------

std::map<std::string, std::string> bearer(const std::string& key) { return {{"authorization", "Bearer " + key}}; }

// Issue 14, reproducer: GET /v1/jobs listed every client's jobs, and any client could read or
// delete a job whose id it knew. With keys, a job belongs to the key that made it.
TEST(Routes, AJobBelongsToTheKeyThatMadeIt) {
  ServiceSettings settings;
  settings.api_keys = {"alice-key", "bob-key"};
  Service s(settings);
  const auto alice = bearer("alice-key"), bob = bearer("bob-key");
  const std::string id = s.post(kQuad, alice);
  const std::string base = "/v1/jobs/" + id;
  const Response unknown = s.call("GET", "/v1/jobs/00000000000000000000000000000000", "", bob);
  // Another key's job is exactly an unknown one: 404 with the same problem, on every route.
  for (const auto& [method, tail] : std::vector<std::pair<std::string, std::string>>{
           {"GET", ""}, {"DELETE", ""}, {"GET", "/events"}, {"GET", "/metrics"}, {"GET", "/metrics?format=csv"},
           {"GET", "/result"}, {"HEAD", ""}, {"PUT", ""}, {"GET", "/nothing"}}) {
    const Response r = s.call(method, base + tail, "", bob);
    EXPECT_EQ(r.status, 404) << method << " " << tail << ": " << r.body;
    EXPECT_FALSE(r.stream) << tail;
    if (method != "HEAD") {
      json p = body_of(r), q = body_of(unknown);
      p.erase("detail");  // names the id asked for
      q.erase("detail");
      EXPECT_EQ(p, q) << tail;
      EXPECT_EQ(body_of(r).at("detail"), "no job " + id);
    }
  }
  EXPECT_EQ(s.registry.status(id)->at("state"), "queued");  // bob's DELETE did nothing
  EXPECT_TRUE(body_of(s.call("GET", "/v1/jobs", "", bob)).at("jobs").empty());
  const json mine = body_of(s.call("GET", "/v1/jobs", "", alice)).at("jobs");
  ASSERT_EQ(mine.size(), 1u);
  EXPECT_EQ(mine[0].at("id"), id);
  EXPECT_EQ(s.call("GET", base, "", alice).status, 200);
  EXPECT_TRUE(s.call("GET", base + "/events", "", alice).stream);
  const std::string bobs = s.post(kQuad, bob);
  EXPECT_EQ(body_of(s.call("GET", "/v1/jobs", "", bob)).at("jobs").size(), 1u);
  EXPECT_EQ(s.call("GET", "/v1/jobs/" + bobs, "", alice).status, 404);
  // The status never carries the key (nor anything else that names it).
  const std::string status = s.call("GET", base, "", alice).body;
  EXPECT_EQ(status.find("alice-key"), std::string::npos);
  EXPECT_EQ(status.find("owner"), std::string::npos);
  s.run_one();
  EXPECT_EQ(s.call("GET", base + "/result", "", bob).status, 404);
  EXPECT_EQ(s.call("GET", base + "/result", "", alice).status, 200);
  EXPECT_EQ(s.call("DELETE", base, "", alice).status, 200);
  EXPECT_EQ(s.call("GET", base + "/result", "", alice).status, 410);
}

TEST(Routes, WithoutKeysEveryCallerSeesEveryJobAndKeysAreMatchedWhole) {
  Service open;
  const std::string id = open.post();
  EXPECT_EQ(open.call("GET", "/v1/jobs/" + id, "", bearer("anything")).status, 200);
  EXPECT_EQ(body_of(open.call("GET", "/v1/jobs")).at("jobs").size(), 1u);
  ServiceSettings keyed;
  keyed.api_keys = {"one", "two"};
  Service s(keyed);
  const std::string a = s.post(kQuad, bearer("one"));
  EXPECT_EQ(s.call("GET", "/v1/jobs/" + a, "", bearer("one")).status, 200);
  EXPECT_EQ(s.call("GET", "/v1/jobs/" + a, "", bearer("two")).status, 404);
  EXPECT_EQ(s.call("GET", "/v1/jobs", "", bearer("three")).status, 401);
  EXPECT_EQ(s.call("GET", "/v1/jobs", "", bearer("on")).status, 401);
  EXPECT_EQ(s.call("GET", "/v1/jobs", "", bearer("onex")).status, 401);
}

// Issue 14, reproducer: ?fromat=obj returned glb; unknown parameters were ignored.
TEST(Routes, UnknownQueryParametersAreRefusedWithASuggestion) {
  Service s;
  const std::string id = s.post();
  const std::string base = "/v1/jobs/" + id;
  auto expect_unknown = [&](const std::string& target, const std::string& parameter, const std::string& suggestion) {
    const Response r = s.call("GET", target);
    ASSERT_EQ(r.status, 400) << target << ": " << r.body;
    const json p = body_of(r);
    EXPECT_EQ(p.at("type"), "https://subflow.dev/problems/invalid-query");
    EXPECT_EQ(p.at("parameter"), parameter) << target;
    const std::string detail = p.at("detail");
    EXPECT_NE(detail.find("'" + parameter + "'"), std::string::npos) << detail;
    if (suggestion.empty()) EXPECT_EQ(detail.find("did you mean"), std::string::npos) << detail;
    else EXPECT_NE(detail.find("did you mean '" + suggestion + "'"), std::string::npos) << detail;
  };
  expect_unknown("/v1/jobs?limt=5", "limt", "limit");
  expect_unknown("/v1/jobs?limit=5&sate=queued", "sate", "state");
  expect_unknown("/v1/jobs?colour=red", "colour", "");
  expect_unknown(base + "/metrics?fromat=csv", "fromat", "format");
  expect_unknown(base + "/metrics?formats=csv", "formats", "format");
  expect_unknown(base + "/events?last_event=3", "last_event", "last_event_id");
  expect_unknown(base + "/events?x=1", "x", "");
  s.run_one();  // the issue's own case: ?fromat=obj on the result returned glb
  expect_unknown(base + "/result?fromat=obj", "fromat", "format");
  expect_unknown(base + "/result?format=obj&levle=2", "levle", "level");
  EXPECT_EQ(s.call("GET", base + "/result?format=obj&level=1&surface=limit").status, 200);
  EXPECT_EQ(s.call("GET", "/v1/jobs?limit=5&state=succeeded").status, 200);
  EXPECT_EQ(s.call("GET", base + "/metrics?format=csv").status, 200);
  EXPECT_EQ(s.call("GET", base + "/metrics?format=xml").status, 400);
  EXPECT_TRUE(s.call("GET", base + "/events?last_event_id=1").stream);
  // A name that is not UTF-8 is escaped, not thrown.
  const Response bad = s.call("GET", "/v1/jobs?%ff=1");
  EXPECT_EQ(bad.status, 400);
  EXPECT_TRUE(json::accept(bad.body)) << bad.body;
}

TEST(QueryParams, HelperForOtherRoutes) {
  Request r;
  r.query = {{"fromat", "obj"}, {"level", "2"}};
  const auto refused = reject_unknown_params(r, {"format", "surface", "level"});
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->status, 400);
  EXPECT_EQ(body_of(*refused).at("parameter"), "fromat");
  EXPECT_NE(body_of(*refused).at("detail").get<std::string>().find("did you mean 'format'"), std::string::npos);
  r.query = {{"format", "obj"}, {"level", "2"}};
  EXPECT_FALSE(reject_unknown_params(r, {"format", "surface", "level"}));
  EXPECT_EQ(closest_name("levle", {"format", "surface", "level"}), "level");
  EXPECT_EQ(closest_name("surfaces", {"format", "surface", "level"}), "surface");
  EXPECT_FALSE(closest_name("colour", {"format", "surface", "level"}));
  EXPECT_FALSE(closest_name("l", {"format", "surface", "level"}));
  EXPECT_FALSE(closest_name(std::string(1000, 'a'), {"format"}));
  r.query = {{"anything", ""}};
  EXPECT_NE(body_of(*reject_unknown_params(r, {})).at("detail").get<std::string>().find("takes no query parameters"),
            std::string::npos);
}

TEST(Routes, MaxStepsAboveTheServerLimitIsRefused) {
  ServiceSettings settings;
  settings.max_steps = 1000;
  Service s(settings);
  json job = json::parse(kQuad);
  job["flow"] = {{"type", "mean_curvature"}, {"max_steps", 1001}};
  const Response r = s.call("POST", "/v1/jobs", job.dump());
  ASSERT_EQ(r.status, 422) << r.body;
  EXPECT_EQ(body_of(r).at("pointer"), "/flow/max_steps");
  EXPECT_NE(body_of(r).at("detail").get<std::string>().find("1000"), std::string::npos);
  job["flow"]["max_steps"] = 1000;
  EXPECT_EQ(s.call("POST", "/v1/jobs", job.dump()).status, 202);
  job["flow"] = {{"type", "mean_curvature"}, {"max_steps", 2147483647}, {"tolerance", 1e-300}};
  EXPECT_EQ(Service().call("POST", "/v1/jobs", job.dump()).status, 422);  // the default limit, 100,000
}

// Issue 14, reproducer 4 (the job part): 400 quads at quadrature level 4 peaked at 2.75 GB and
// 1600 quads hit bad_alloc. A job whose estimated peak is above the per-job limit is refused at
// submit, naming what to lower.
TEST(Routes, AJobAboveThePerJobMemoryLimitIsRefusedAtSubmit) {
  json job;
  job["mesh"]["vertices"] = json::array();
  job["mesh"]["faces"] = json::array();
  const int n = 20;  // a 20 x 20 quad sheet
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) job["mesh"]["vertices"].push_back({i, j, 0});
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i;
      job["mesh"]["faces"].push_back({a, a + 1, a + n + 2, a + n + 1});
    }
  job["flow"] = {{"type", "mean_curvature"}, {"quadrature_level", 4}};
  ServiceSettings settings;
  settings.max_job_bytes = 256u << 20;  // the level-4 job needs ~0.7 GB, level 1 a few MB
  Service s(settings);
  const Response refused = s.call("POST", "/v1/jobs", job.dump());
  ASSERT_EQ(refused.status, 422) << refused.body;
  EXPECT_EQ(body_of(refused).at("type"), "https://subflow.dev/problems/limit-exceeded");
  EXPECT_EQ(body_of(refused).at("pointer"), "/flow/quadrature_level");
  job["flow"]["quadrature_level"] = 1;
  EXPECT_EQ(s.call("POST", "/v1/jobs", job.dump()).status, 202);
  settings.max_job_bytes = 1u << 20;  // nothing fits: the mesh is too large
  job["flow"]["quadrature_level"] = 4;
  EXPECT_EQ(body_of(Service(settings).call("POST", "/v1/jobs", job.dump())).at("pointer"), "/mesh");
}

TEST(Routes, InfoReportsEveryLimit) {
  ServiceSettings settings;
  settings.api_keys = {"k"};
  Service keyed(settings);
  const json limits = body_of(keyed.call("GET", "/v1/info", "", bearer("k"))).at("limits");
  EXPECT_EQ(limits.at("finished_jobs_bytes"), keyed.registry.limits().finished_jobs_bytes);
  EXPECT_EQ(limits.at("finished_jobs_spill_bytes"), keyed.registry.limits().finished_jobs_spill_bytes);
  EXPECT_EQ(limits.at("job_metrics_memory_bytes"), 4u << 20);
  EXPECT_EQ(limits.at("max_steps"), 100000);
  EXPECT_EQ(limits.at("auth"), "api-keys");
  EXPECT_EQ(limits.at("max_json_depth"), JobLimits{}.max_depth);
  EXPECT_EQ(limits.at("max_vertices"), JobLimits{}.max_vertices);
  EXPECT_EQ(limits.at("max_faces"), JobLimits{}.max_faces);
  EXPECT_EQ(limits.at("max_document_bytes"), JobLimits{}.max_document_bytes);
  EXPECT_EQ(limits.at("max_job_bytes"), settings.max_job_bytes);
  EXPECT_EQ(body_of(Service().call("GET", "/v1/info")).at("limits").at("auth"), "none");
  const std::string prom = keyed.call("GET", "/metrics").body;
  for (const char* family : {"subflow_finished_jobs_bytes ", "subflow_finished_jobs_spill_bytes ", "subflow_jobs_forgotten_total "})
    EXPECT_NE(prom.find(family), std::string::npos) << family;
}

// Issue 14, reproducer 3 through the routes: a 200k-step history (synthetic rows) holds at most
// the per-job budget in memory and the CSV and JSON still have every row.
TEST(Routes, LongHistoryIsServedWholeFromMemoryAndSpill) {
  Service s;
  const std::string id = s.post();
  s.registry.take_next();
  const int n = 200'000;
  for (int i = 0; i < n; ++i) {
    StepMetrics m;
    m.step = i;
    m.time = 1e-3 * i;
    s.registry.on_metrics(id, m);
  }
  const auto view = *s.registry.metrics(id);
  EXPECT_LE(view.log->memory_bytes(), s.registry.limits().job_metrics_memory_bytes);
  EXPECT_GT(view.log->spilled_bytes(), 0u);
  const Response csv = s.call("GET", "/v1/jobs/" + id + "/metrics?format=csv");
  ASSERT_EQ(csv.status, 200);
  EXPECT_EQ(static_cast<int>(std::count(csv.body.begin(), csv.body.end(), '\n')), n + 1);
  EXPECT_NE(csv.body.find("\n199999,"), std::string::npos);
  const json rows = body_of(s.call("GET", "/v1/jobs/" + id + "/metrics"));
  ASSERT_EQ(rows.size(), static_cast<std::size_t>(n));
  for (int i : {0, 1, 65535, 123456, n - 1}) EXPECT_EQ(rows[i].at("step"), i);
}

}  // namespace
}  // namespace subflow
