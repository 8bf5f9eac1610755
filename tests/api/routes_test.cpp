#include "api/routes.h"

#include <gtest/gtest.h>

#include "api/job_runner.h"

namespace subflow {
namespace {

using nlohmann::json;

const std::string kQuad = R"({"name":"quad","mesh":{"vertices":[[0,0,0],[1,0,0],[1,1,0],[0,1,0]],"faces":[[0,1,2,3]]}})";

struct Service {
  JobRegistry registry{RegistryLimits{2, std::chrono::seconds(60), 100}};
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
  std::string post(const std::string& body = kQuad) {
    const Response r = call("POST", "/v1/jobs", body);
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
  settings.api_key = "s3cret";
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
  const std::string utf16 = std::string("\xff\xfe{\0\"\0m\0\"\0:\0{\0}\0}\0", 20);  // a UTF-16LE body with BOM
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

}  // namespace
}  // namespace subflow
