// Integration tests: the real server in-process on an ephemeral loopback port, spoken to over
// HTTP by a Beast client (issue 5 "Tests").

#include "server/http_server.h"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/wait.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "api/job_registry.h"
#include "tests/server/hardening_fixture.h"
#include "engine/io/read_file.h"
#include "server/embedded_documents.h"
#include "server/logging.h"

namespace subflow {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using tcp = asio::ip::tcp;
using nlohmann::json;
using namespace std::chrono_literals;
using testing_support::catenoid;
using testing_support::http_request;
using testing_support::raw_exchange;
using testing_support::set_timeout;
using HttpResult = testing_support::HttpReply;



/// The catenoid flowing until cancelled (~8 ms per step at quadrature level 2).
const std::string& slow_job() {
  static const std::string text = [] {
    json j = json::parse(catenoid());
    j["name"] = "slow";
    j["flow"]["max_steps"] = 100000;
    j["flow"]["stop"] = "displacement";
    j["flow"]["tolerance"] = 1e-300;
    j["flow"]["quadrature_level"] = 2;
    return j.dump();
  }();
  return text;
}

struct SseEvent {
  std::uint64_t id = 0;
  std::string type;
  json data;
};

/// A Server-Sent Events reader over a chunked response.
class SseClient {
 public:
  SseClient(unsigned short port, const std::string& target, std::optional<std::uint64_t> last_event_id = {})
      : socket_(ioc_) {
    socket_.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
    set_timeout(socket_);
    http::request<http::empty_body> req(http::verb::get, target, 11);
    req.set(http::field::host, "127.0.0.1");
    req.set(http::field::accept, "text/event-stream");
    if (last_event_id) req.set("Last-Event-ID", std::to_string(*last_event_id));
    http::write(socket_, req);
    parser_.body_limit(std::numeric_limits<std::uint64_t>::max());
    on_chunk_ = [this](std::uint64_t, beast::string_view body, beast::error_code&) {
      raw_.append(body.data(), body.size());
      return body.size();
    };
    parser_.on_chunk_body(on_chunk_);
    http::read_header(socket_, buffer_, parser_);
  }
  int status() const { return parser_.get().result_int(); }
  std::string header(http::field f) const { return std::string(parser_.get()[f]); }
  const std::string& raw() const { return raw_; }

  /// Reads until `n` events have arrived in total (or the stream ends); returns all so far.
  const std::vector<SseEvent>& read(std::size_t n = SIZE_MAX) {
    while (events_.size() < n && !ended_) {
      beast::error_code ec;
      http::read_some(socket_, buffer_, parser_, ec);
      if (ec || parser_.is_done()) ended_ = true;
      parse();
    }
    return events_;
  }
  bool ended() const { return ended_; }

 private:
  void parse() {
    std::size_t end;
    while ((end = raw_.find("\n\n", consumed_)) != std::string::npos) {
      std::istringstream block(raw_.substr(consumed_, end - consumed_));
      consumed_ = end + 2;
      SseEvent e;
      bool any = false;
      for (std::string line; std::getline(block, line);) {
        if (line.rfind("id: ", 0) == 0) e.id = std::stoull(line.substr(4)), any = true;
        else if (line.rfind("event: ", 0) == 0) e.type = line.substr(7);
        else if (line.rfind("data: ", 0) == 0) e.data = json::parse(line.substr(6));
      }
      if (any) events_.push_back(std::move(e));
    }
  }
  asio::io_context ioc_;
  tcp::socket socket_;
  beast::flat_buffer buffer_;
  http::response_parser<http::empty_body> parser_;
  std::function<std::size_t(std::uint64_t, beast::string_view, beast::error_code&)> on_chunk_;
  std::string raw_;
  std::size_t consumed_ = 0;
  std::vector<SseEvent> events_;
  bool ended_ = false;
};

class ServerTest : public ::testing::Test {
 protected:
  static ServerConfig test_config() {
    ServerConfig c;
    c.port = 0;
    c.workers = 2;
    c.queue_capacity = 2;
    c.max_body_bytes = 256 * 1024;
    c.shutdown_grace = 0s;
    c.sse_keepalive = 200ms;
    c.log_level = "warn";
    c.rate_limit = 0;  // the helpers poll job status at 100 Hz
    return c;
  }
  void start(ServerConfig c = test_config()) {
    setup_logging(c.log_level, c.log_format);
    server_ = std::make_unique<HttpServer>(c, embedded_documents(), "test");
    port_ = server_->start();
  }
  void SetUp() override {
    if (!std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()).starts_with("ApiKey")) start();
  }
  void TearDown() override { server_.reset(); }

  HttpResult request(http::verb verb, const std::string& target, const std::string& body = "",
                     std::map<std::string, std::string> headers = {}) {
    return http_request(port_, verb, target, body, headers);
  }
  HttpResult get(const std::string& target, std::map<std::string, std::string> headers = {}) {
    return request(http::verb::get, target, "", std::move(headers));
  }
  std::string submit(const std::string& body) {
    const HttpResult r = request(http::verb::post, "/v1/jobs", body);
    EXPECT_EQ(r.status, 202) << r.body;
    EXPECT_EQ(r.headers.count("location"), 1u);
    return r.json_body().at("id");
  }
  json status(const std::string& id) { return get("/v1/jobs/" + id).json_body(); }
  json wait_for(const std::string& id, const std::function<bool(const json&)>& done, std::chrono::seconds timeout = 20s) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    json s = status(id);
    while (!done(s) && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(10ms);
      s = status(id);
    }
    return s;
  }
  json wait_state(const std::string& id, const std::string& state) {
    return wait_for(id, [&](const json& s) { return s.at("state") == state; });
  }
  /// Two slow jobs that both workers have taken: the queue is empty again (submitted back to
  /// back, a third could find the two queue places still taken and get 503).
  std::pair<std::string, std::string> two_running_jobs() {
    const std::string a = submit(slow_job()), b = submit(slow_job());
    wait_state(a, "running");
    wait_state(b, "running");
    return {a, b};
  }
  void expect_serving() { EXPECT_EQ(get("/healthz").status, 200); }

  std::unique_ptr<HttpServer> server_;
  unsigned short port_ = 0;
};

TEST_F(ServerTest, SubmitRunsToSuccessWithResultsInEveryFormat) {
  const HttpResult posted = request(http::verb::post, "/v1/jobs", catenoid());
  ASSERT_EQ(posted.status, 202) << posted.body;
  const std::string id = posted.json_body().at("id");
  EXPECT_EQ(posted.headers.at("location"), "/v1/jobs/" + id);
  EXPECT_FALSE(posted.headers.at("x-request-id").empty());
  const json done = wait_state(id, "succeeded");
  ASSERT_EQ(done.at("state"), "succeeded") << done.dump();
  EXPECT_EQ(done.at("stop_reason"), "converged");
  EXPECT_FALSE(done.at("started_at").is_null());
  EXPECT_FALSE(done.at("finished_at").is_null());
  EXPECT_GT(done.at("progress").at("step").get<int>(), 10);

  const HttpResult glb = get("/v1/jobs/" + id + "/result");
  ASSERT_EQ(glb.status, 200);
  EXPECT_EQ(glb.headers.at("content-type"), "model/gltf-binary");
  const HttpResult gltf = get("/v1/jobs/" + id + "/result?format=gltf&level=2");
  EXPECT_EQ(gltf.headers.at("content-type"), "model/gltf+json");
  const HttpResult obj = get("/v1/jobs/" + id + "/result?format=obj&surface=control");
  EXPECT_EQ(obj.headers.at("content-type"), "model/obj");
  EXPECT_NE(obj.body.find("\nf "), std::string::npos);
  const std::string dir = SUBFLOW_BINARY_DIR "/test-output/server";
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/catenoid.glb", std::ios::binary) << glb.body;
  std::ofstream(dir + "/catenoid.gltf", std::ios::binary) << gltf.body;
  ASSERT_TRUE(std::filesystem::exists(SUBFLOW_SOURCE_DIR "/scripts/node_modules/gltf-validator")) << "run scripts/setup";
  const std::string cmd = "node '" SUBFLOW_SOURCE_DIR "/scripts/validate-gltf.mjs' '" + dir + "/catenoid.glb' '" + dir +
                          "/catenoid.gltf' > '" + dir + "/validator.txt' 2>&1";
  const int rc = std::system(cmd.c_str());
  EXPECT_EQ(WEXITSTATUS(rc), 0) << (std::filesystem::exists(dir + "/validator.txt") ? read_file(dir + "/validator.txt") : "");

  const json history = get("/v1/jobs/" + id + "/metrics").json_body();
  EXPECT_EQ(history.size(), static_cast<std::size_t>(done.at("progress").at("step").get<int>() + 2));
  EXPECT_EQ(get("/v1/jobs/" + id + "/metrics?format=csv").headers.at("content-type"), "text/csv; charset=utf-8");
  const json list = get("/v1/jobs?state=succeeded&limit=5").json_body();
  ASSERT_EQ(list.at("jobs").size(), 1u);
  EXPECT_EQ(list.at("jobs")[0].at("id"), id);
}

TEST_F(ServerTest, ThreeJobsTwoRunOneQueuesAndCancelStopsWithinAnIteration) {
  const auto [a, b] = two_running_jobs();
  const std::string c = submit(slow_job());
  wait_for(b, [](const json& s) { return s.at("progress").at("step").get<int>() > 2; });
  EXPECT_EQ(status(a).at("state"), "running");
  EXPECT_EQ(status(b).at("state"), "running");
  EXPECT_EQ(status(c).at("state"), "queued");
  const std::string prom = get("/metrics").body;
  EXPECT_NE(prom.find("subflow_workers_busy 2"), std::string::npos) << prom;
  EXPECT_NE(prom.find("subflow_queue_depth 1"), std::string::npos);
  EXPECT_NE(prom.find("subflow_jobs{state=\"running\"} 2"), std::string::npos);
  EXPECT_EQ(prom.find(a), std::string::npos);  // no job ids as labels

  // /healthz stays fast while both workers are busy.
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(get("/healthz").status, 200);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 500ms);

  const int before = status(a).at("progress").at("step");
  const HttpResult del = request(http::verb::delete_, "/v1/jobs/" + a);
  EXPECT_EQ(del.status, 200) << del.body;
  const json cancelled = del.json_body();
  EXPECT_EQ(cancelled.at("state"), "cancelled");
  EXPECT_EQ(cancelled.at("stop_reason"), "cancelled");
  EXPECT_LE(cancelled.at("progress").at("step").get<int>(), before + 2);  // the iteration in flight at most
  EXPECT_EQ(get("/v1/jobs/" + a + "/result").status, 409);
  // The queued job takes the free worker.
  EXPECT_EQ(wait_state(c, "running").at("state"), "running");
  EXPECT_EQ(request(http::verb::delete_, "/v1/jobs/" + b).json_body().at("state"), "cancelled");
  EXPECT_EQ(request(http::verb::delete_, "/v1/jobs/" + c).json_body().at("state"), "cancelled");
}

TEST_F(ServerTest, EventStreamDeliversEveryMetricsEventInOrderThenDone) {
  const std::string id = submit(catenoid());
  SseClient sse(port_, "/v1/jobs/" + id + "/events");
  EXPECT_EQ(sse.status(), 200);
  EXPECT_EQ(sse.header(http::field::content_type), "text/event-stream");
  const auto& events = sse.read();
  EXPECT_TRUE(sse.ended());
  ASSERT_GT(events.size(), 5u);
  for (std::size_t i = 0; i < events.size(); ++i) EXPECT_EQ(events[i].id, i + 1);
  EXPECT_EQ(events.front().type, "state");
  EXPECT_EQ(events.front().data.at("state"), "queued");
  EXPECT_EQ(events.back().type, "done");
  EXPECT_EQ(events.back().data.at("state"), "succeeded");
  std::vector<int> steps;
  for (const auto& e : events)
    if (e.type == "metrics") steps.push_back(e.data.at("step"));
  const json history = get("/v1/jobs/" + id + "/metrics").json_body();
  ASSERT_EQ(steps.size(), history.size());
  for (std::size_t i = 0; i < steps.size(); ++i) EXPECT_EQ(steps[i], history[i].at("step"));
  for (std::size_t i = 1; i + 1 < steps.size(); ++i) EXPECT_EQ(steps[i], steps[i - 1] + 1);
}

TEST_F(ServerTest, LastEventIdResumeLosesAndDuplicatesNothing) {
  const std::string id = submit(slow_job());
  std::vector<SseEvent> seen;
  {
    SseClient first(port_, "/v1/jobs/" + id + "/events");
    seen = first.read(6);
    ASSERT_GE(seen.size(), 6u);
    seen.resize(6);
  }  // disconnect mid-stream
  {
    SseClient resumed(port_, "/v1/jobs/" + id + "/events", seen.back().id);
    const auto& more = resumed.read(4);
    ASSERT_GE(more.size(), 4u);
    EXPECT_EQ(more.front().id, seen.back().id + 1);
    seen.insert(seen.end(), more.begin(), more.begin() + 4);
    // A quiet stream gets keep-alive comments: wait for one between events is not guaranteed
    // on a busy job, so only check the framing here.
  }
  for (std::size_t i = 0; i < seen.size(); ++i) EXPECT_EQ(seen[i].id, i + 1);
  request(http::verb::delete_, "/v1/jobs/" + id);
  // After the end: resume from the middle gets exactly the rest, then the stream closes.
  SseClient all(port_, "/v1/jobs/" + id + "/events");
  const std::size_t n = all.read().size();
  SseClient rest(port_, "/v1/jobs/" + id + "/events", 5);
  const auto& tail = rest.read();
  EXPECT_TRUE(rest.ended());
  ASSERT_EQ(tail.size(), n - 5);
  EXPECT_EQ(tail.front().id, 6u);
  EXPECT_EQ(tail.back().type, "done");
  EXPECT_EQ(tail.back().data.at("state"), "cancelled");
}

TEST_F(ServerTest, QuietStreamsGetKeepAliveComments) {
  const auto [a, b] = two_running_jobs();
  const std::string queued = submit(catenoid());
  SseClient sse(port_, "/v1/jobs/" + queued + "/events");
  sse.read(1);                              // state: queued, then nothing while both workers are busy
  std::this_thread::sleep_for(700ms);        // keep-alive comments every 200 ms meanwhile
  request(http::verb::delete_, "/v1/jobs/" + a);
  const auto& events = sse.read();  // runs on the freed worker, to done
  EXPECT_EQ(events.back().type, "done");
  EXPECT_NE(sse.raw().find(": keep-alive\n\n"), std::string::npos);
  request(http::verb::delete_, "/v1/jobs/" + b);
}

TEST_F(ServerTest, SecondJobOfTheSameTopologyHitsTheCache) {
  const std::string first = submit(catenoid());
  const json s1 = wait_state(first, "succeeded");
  EXPECT_FALSE(s1.at("cache").at("hit"));
  const std::string second = submit(catenoid());
  const json s2 = wait_state(second, "succeeded");
  EXPECT_TRUE(s2.at("cache").at("hit"));
  EXPECT_EQ(s2.at("cache").at("key"), s1.at("cache").at("key"));
  EXPECT_NE(get("/metrics").body.find("subflow_basis_cache_hits_total 1"), std::string::npos);
}

TEST_F(ServerTest, FullQueueAnswers503WithRetryAfterAndLosesNothing) {
  const auto [a, b] = two_running_jobs();
  std::vector<std::string> ids{a, b};
  for (int i = 0; i < 2; ++i) ids.push_back(submit(slow_job()));
  const HttpResult full = request(http::verb::post, "/v1/jobs", slow_job());
  EXPECT_EQ(full.status, 503);
  EXPECT_EQ(full.headers.at("retry-after"), "5");
  EXPECT_EQ(full.headers.at("content-type"), "application/problem+json");
  const json list = get("/v1/jobs").json_body();
  EXPECT_EQ(list.at("jobs").size(), 4u);
  EXPECT_EQ(status(ids[2]).at("state"), "queued");
  EXPECT_EQ(status(ids[3]).at("state"), "queued");
  for (auto it = ids.rbegin(); it != ids.rend(); ++it) request(http::verb::delete_, "/v1/jobs/" + *it);
}

TEST_F(ServerTest, BadRequestsGetProblemsAndTheServerKeepsServing) {
  auto problem = [&](const HttpResult& r, int status, const std::string& slug, const std::string& pointer = "") {
    EXPECT_EQ(r.status, status) << r.body;
    EXPECT_EQ(r.headers.at("content-type"), "application/problem+json");
    const json p = r.json_body();
    EXPECT_EQ(p.at("type"), "https://subflow.dev/problems/" + slug);
    if (!pointer.empty()) {
      EXPECT_EQ(p.at("pointer"), pointer);
    }
    expect_serving();
  };
  problem(request(http::verb::post, "/v1/jobs", std::string(300 * 1024, ' ')), 413, "payload-too-large");
  problem(request(http::verb::post, "/v1/jobs", "{\"mesh\":"), 400, "malformed-json");
  problem(request(http::verb::post, "/v1/jobs", R"({"mesh":{"vertices":[],"faces":[]},"colour":"red"})"), 400, "invalid-job",
          "/colour");
  problem(request(http::verb::post, "/v1/jobs", R"({"mesh":{"vertices":[[0,0,0],[1,0,0],[0,1,0]],"faces":[[0,1,7]]}})"), 422,
          "unusable-geometry", "/mesh/faces/0");
  problem(request(http::verb::post, "/v1/jobs", R"({"mesh":{"vertices":[[0,0,0],[1,0,0],[0,1,0]],"faces":[[0,1,2]]},"flow":{"time_step":-1}})"),
          400, "invalid-job", "/flow/time_step");
  json willmore = json::parse(catenoid());
  willmore["flow"]["type"] = "willmore";
  const HttpResult w = request(http::verb::post, "/v1/jobs", willmore.dump());
  if (w.status != 202) problem(w, 422, "unsupported-option", "/flow/type");
  problem(request(http::verb::post, "/v1/jobs", catenoid(), {{"Content-Type", "text/plain"}}), 415, "unsupported-media-type");
  problem(get("/v1/jobs/0123456789abcdef"), 404, "not-found");
  problem(request(http::verb::put, "/v1/jobs"), 405, "method-not-allowed");
  // Still runs jobs.
  const std::string id = submit(catenoid());
  EXPECT_EQ(wait_state(id, "succeeded").at("state"), "succeeded");
}

// Issue 14, reproducer 1 over the wire: one request with a non-UTF-8 byte used to abort the
// whole process. Each is answered with a problem, and the server keeps serving.
TEST_F(ServerTest, BytesThatAreNotUtf8GetProblemsAndTheServerStaysUp) {
  auto post = [](const std::string& body) {
    return "POST /v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: " +
           std::to_string(body.size()) + "\r\nConnection: close\r\n\r\n" + body;
  };
  for (const std::string& body : {std::string("{\"name\":\"\xff\"}"), std::string("\xc3\xa9"),
                                  std::string("\xff\xfe{\0\"\0}\0", 8)}) {
    const std::string answer = raw_exchange(port_, post(body));
    EXPECT_EQ(answer.rfind("HTTP/1.1 400", 0), 0u) << answer;
    EXPECT_NE(answer.find("malformed-json"), std::string::npos) << answer;
    expect_serving();
  }
  const std::string path = raw_exchange(port_, "GET /%ff HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(path.rfind("HTTP/1.1 404", 0), 0u) << path;
  expect_serving();
}

TEST_F(ServerTest, OperationsAndDocuments) {
  EXPECT_EQ(get("/healthz").json_body().at("status"), "ok");
  EXPECT_EQ(get("/readyz").status, 200);
  const json info = get("/v1/info").json_body();
  EXPECT_EQ(info.at("workers"), 2);
  EXPECT_EQ(info.at("limits").at("max_body_bytes"), 256 * 1024);
  const HttpResult openapi = get("/openapi.yaml");
  EXPECT_EQ(openapi.status, 200);
  EXPECT_NE(openapi.body.find("openapi: 3.1"), std::string::npos);
  const HttpResult schema = get("/v1/schemas/job.schema.json");
  EXPECT_EQ(schema.status, 200);
  EXPECT_EQ(json::parse(schema.body).at("$id"), "https://subflow.dev/schemas/job.schema.json");
  EXPECT_EQ(get("/v1/schemas/job-status").status, 200);
  EXPECT_EQ(get("/v1/schemas/metrics-event").status, 200);
  EXPECT_EQ(get("/").headers.at("content-type"), "text/html; charset=utf-8");
}

TEST_F(ServerTest, KeepAliveServesSeveralRequestsOnOneConnection) {
  asio::io_context ioc;
  tcp::socket socket(ioc);
  socket.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port_));
  set_timeout(socket);
  beast::flat_buffer buffer;
  for (int i = 0; i < 3; ++i) {
    http::request<http::empty_body> req(http::verb::get, "/healthz", 11);
    req.set(http::field::host, "127.0.0.1");
    http::write(socket, req);
    http::response<http::string_body> res;
    http::read(socket, buffer, res);
    EXPECT_EQ(res.result_int(), 200);
    EXPECT_TRUE(res.keep_alive());
  }
}

TEST_F(ServerTest, HeadAnswersLikeGetWithoutTheBodyAndKeepsTheConnection) {
  const HttpResult full = get("/openapi.yaml");
  asio::io_context ioc;
  tcp::socket socket(ioc);
  socket.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port_));
  set_timeout(socket);
  beast::flat_buffer buffer;
  http::request<http::empty_body> head(http::verb::head, "/openapi.yaml", 11);
  head.set(http::field::host, "127.0.0.1");
  http::write(socket, head);
  http::response_parser<http::string_body> parser;
  parser.skip(true);  // a HEAD response has a Content-Length but no body
  http::read(socket, buffer, parser);
  EXPECT_EQ(parser.get().result_int(), 200);
  EXPECT_EQ(parser.get()[http::field::content_length], std::to_string(full.body.size()));
  EXPECT_EQ(parser.get()[http::field::content_type], "application/yaml");
  EXPECT_TRUE(parser.get().body().empty());
  // The next request on the same connection is read correctly (no stray body bytes).
  http::request<http::empty_body> next(http::verb::get, "/healthz", 11);
  next.set(http::field::host, "127.0.0.1");
  http::write(socket, next);
  http::response<http::string_body> res;
  http::read(socket, buffer, res);
  EXPECT_EQ(res.result_int(), 200);
  EXPECT_EQ(json::parse(res.body()).at("status"), "ok");
  // An unknown job is 404 for HEAD as for GET; a PUT lists HEAD among the allowed methods.
  EXPECT_EQ(request(http::verb::head, "/v1/jobs/0123456789abcdef").status, 404);
  EXPECT_EQ(request(http::verb::put, "/healthz").headers.at("allow"), "GET, HEAD");
}

TEST_F(ServerTest, ApiKeyIsEnforcedOnV1) {
  ServerConfig c = test_config();
  c.api_keys = {"k3y"};
  c.cors_origins = {"https://app.example"};
  start(c);
  EXPECT_EQ(get("/v1/jobs").status, 401);
  EXPECT_EQ(get("/v1/jobs", {{"Authorization", "Bearer nope"}}).status, 401);
  EXPECT_EQ(get("/v1/jobs", {{"Authorization", "Bearer k3y"}}).status, 200);
  EXPECT_EQ(request(http::verb::post, "/v1/jobs", catenoid()).status, 401);
  EXPECT_EQ(get("/healthz").status, 200);
  EXPECT_EQ(get("/metrics").status, 200);
  const HttpResult cors = get("/v1/info", {{"Authorization", "Bearer k3y"}, {"Origin", "https://app.example"}});
  EXPECT_EQ(cors.headers.at("access-control-allow-origin"), "https://app.example");
}

TEST_F(ServerTest, StopCancelsRunningJobsAfterTheGraceAndEndsStreams) {
  const std::string a = two_running_jobs().first, queued_id = submit(slow_job());
  SseClient sse(port_, "/v1/jobs/" + a + "/events");
  sse.read(3);
  std::thread stopper([&] { server_->stop(); });
  const auto& events = sse.read();
  stopper.join();
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.back().type, "done");
  EXPECT_EQ(events.back().data.at("state"), "cancelled");
  EXPECT_EQ(server_->registry().status(queued_id)->at("state"), "cancelled");
}

}  // namespace
}  // namespace subflow
