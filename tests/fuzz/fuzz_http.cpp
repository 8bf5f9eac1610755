// libFuzzer target: bytes as they arrive on a connection to the real service. One HttpServer
// (server/http_server.h) runs in this process for the whole fuzzing session, as `subflow serve`
// does, with small limits so inputs stay cheap; each input is written raw to a fresh loopback
// connection (tests/fuzz/loopback_client.h). A bug is then:
//  - a sanitizer report or an uncaught exception anywhere in the process (the server's I/O,
//    handler and job threads included): libFuzzer records the input as a crash;
//  - a 500 answer: the session boundary caught an exception a route handler let escape
//    (server/http_server.cpp handle_guarded), which ApiService::handle promises never happens;
//  - the server no longer answering GET /healthz after the input: it is wedged or gone.
// The last two abort() so libFuzzer records them like a crash.
//
// A fuzz input cannot guess a job id, so the routes of an existing job would stay out of
// reach: a small job is run to completion at start, and every "@ID@" in an input is replaced
// by its id before sending (the seeds and the dictionary use it).

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <string_view>
#include <thread>

#include "server/embedded_documents.h"
#include "server/http_server.h"
#include "server/logging.h"
#include "tests/fuzz/loopback_client.h"

namespace {

using namespace std::chrono_literals;

/// A two-file site for the static routes (api/static_site.h) to serve and to guard.
std::filesystem::path make_web_root() {
  const std::filesystem::path root =
      std::filesystem::temp_directory_path() / ("subflow-fuzz-web-" + std::to_string(::getpid()));
  std::filesystem::create_directories(root / "assets");
  std::ofstream(root / "index.html") << "<!doctype html><title>fuzz</title>\n";
  std::ofstream(root / "assets" / "app.js") << "console.log('fuzz');\n";
  return root;
}

subflow::ServerConfig fuzz_config(const std::filesystem::path& web_root) {
  subflow::ServerConfig c;
  c.port = 0;
  c.workers = 1;             // a valid job in an input runs, but one at a time,
  c.queue_capacity = 1;      // and the next ones get 503 queue-full
  c.job_time_limit = 5s;     // and none runs long (the start job takes ~1 s under ASan)
  // result_ttl stays at its hour: the start job (below) must keep its result.
  c.max_body_bytes = 64 * 1024;
  c.shutdown_grace = 0s;
  c.idle_timeout = 1s;
  c.sse_keepalive = 50ms;
  c.web_root = web_root.string();
  // Info, so every request's log line is formatted (client bytes escaped, logging.cpp);
  // scripts/fuzz closes stdout (-close_fd_mask=1) to keep the fuzzer's output readable.
  c.log_level = "info";
  c.cors_origins = {"https://ui.example"};
  return c;
}

[[noreturn]] void fail(const char* what, std::string_view reply) {
  std::fprintf(stderr, "fuzz_http: %s\n%.*s\n", what, static_cast<int>(std::min<std::size_t>(reply.size(), 2000)),
               reply.data());
  std::abort();
}

/// A small job that finishes in a few steps, with every kind of result to ask for.
constexpr std::string_view kFinishedJob =
    R"({"name":"fuzz","mesh":{"vertices":[[0,0,0],[1,0,0],[1,1,0],[0,1,0],[2,0,0],[2,1,0]],)"
    R"("faces":[[0,1,2,3],[1,4,5],[1,5,2]]},"curves":[{"vertices":[0,1,4]}],"corners":[0],)"
    R"("flow":{"type":"mean_curvature","max_steps":3}})";

/// Submits kFinishedJob and waits until it has finished; returns its id.
std::string run_finished_job(unsigned short port) {
  using subflow::fuzz::exchange;
  const std::string post = "POST /v1/jobs HTTP/1.1\r\nHost: fuzz\r\nConnection: close\r\n"
                           "Content-Type: application/json\r\nContent-Length: " +
                           std::to_string(kFinishedJob.size()) + "\r\n\r\n" + std::string(kFinishedJob);
  const std::string reply = exchange(port, post, {5000ms, 10000ms}).value_or("");
  const std::size_t at = reply.find("\"id\":\"");
  if (!reply.starts_with("HTTP/1.1 202 ") || at == std::string::npos) fail("the start job was refused", reply);
  const std::string id = reply.substr(at + 6, reply.find('"', at + 6) - (at + 6));
  const std::string get = "GET /v1/jobs/" + id + " HTTP/1.1\r\nHost: fuzz\r\nConnection: close\r\n\r\n";
  for (int attempt = 0; attempt < 600; ++attempt) {
    const std::string status = exchange(port, get, {5000ms, 10000ms}).value_or("");
    if (status.find("\"state\":\"succeeded\"") != std::string::npos) return id;
    if (status.find("\"state\":\"failed\"") != std::string::npos ||
        status.find("\"state\":\"cancelled\"") != std::string::npos)
      fail("the start job did not succeed", status);
    std::this_thread::sleep_for(50ms);
  }
  fail("the start job did not finish in 30 s", "");
}

/// The server of this process, started on first use and stopped at exit (before the logger
/// it logs to, which was made first and so is destroyed last).
struct FuzzServer {
  std::filesystem::path web_root = make_web_root();
  subflow::ServerConfig config = fuzz_config(web_root);
  std::unique_ptr<subflow::HttpServer> server;
  unsigned short port = 0;
  std::string job_id;

  FuzzServer() {
    subflow::setup_logging(config.log_level, config.log_format);
    server = std::make_unique<subflow::HttpServer>(config, subflow::embedded_documents(), "fuzz");
    port = server->start();
    job_id = run_finished_job(port);
  }
  ~FuzzServer() {
    server.reset();
    std::error_code ignored;
    std::filesystem::remove_all(web_root, ignored);
  }
};

FuzzServer& fuzz_server() {
  static FuzzServer s;
  return s;
}

/// `input` with every "@ID@" replaced by `id`.
std::string with_job_id(std::string_view input, const std::string& id) {
  constexpr std::string_view kMarker = "@ID@";
  std::string out;
  out.reserve(input.size());
  for (std::size_t at; (at = input.find(kMarker)) != std::string_view::npos; input.remove_prefix(at + kMarker.size()))
    out.append(input.substr(0, at)).append(id);
  return out.append(input);
}

/// Aborts unless GET /healthz on a fresh connection answers 200 within a few seconds (generous:
/// the machine may be busy with the sanitizers, other processes, a running job).
/// Three tries, 100 ms apart: a server that is wedged or gone fails them all, while a single
/// empty answer at once (seen after ~77k inputs, and not again for the same input alone) is
/// taken for the loopback client's own trouble and only reported.
void check_healthz(unsigned short port, std::string_view after) {
  for (int attempt = 1;; ++attempt) {
    const auto start = std::chrono::steady_clock::now();
    const auto reply = subflow::fuzz::exchange(
        port, "GET /healthz HTTP/1.1\r\nHost: fuzz\r\nConnection: close\r\n\r\n", {3000ms, 5000ms});
    if (reply && reply->starts_with("HTTP/1.1 200 ")) return;
    const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - start);
    std::fprintf(stderr, "fuzz_http: GET /healthz try %d: %s, %zu bytes in %lld ms\n%s\n", attempt,
                 reply ? "answered" : std::strerror(errno), reply ? reply->size() : 0,
                 static_cast<long long>(ms.count()), reply ? reply->c_str() : "");
    if (attempt == 3) fail("the server no longer answers GET /healthz; the input's reply was", after);
    std::this_thread::sleep_for(100ms);
  }
}

/// Whether a status line of `reply` (several when requests were pipelined) says 500.
bool has_internal_error(std::string_view reply) {
  for (std::size_t at = 0; (at = reply.find("HTTP/1.", at)) != std::string_view::npos; ++at)
    if ((at == 0 || reply[at - 1] == '\n') && reply.substr(at + 8, 5) == " 500 ") return true;
  return false;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  (void)fuzz_server();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const FuzzServer& s = fuzz_server();
  const std::string request = with_job_id({reinterpret_cast<const char*>(data), size}, s.job_id);
  const auto reply = subflow::fuzz::exchange(s.port, request);
  if (!reply) fail("no connection", std::strerror(errno));
  if (has_internal_error(*reply)) fail("a request got 500 (an exception escaped a route handler)", *reply);
  check_healthz(s.port, *reply);
  return 0;
}
