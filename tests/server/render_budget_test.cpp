// Renderings of results (issue 14): a byte budget across jobs, a cap per rendering, renders off
// the request threads, downloads cut only when the client stalls.

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <vector>

#include "tests/server/hardening_fixture.h"
#include "tests/sanitizers.h"

namespace subflow {
namespace {

using namespace testing_support;

int env_level(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v ? std::atoi(v) : fallback;
}

TEST_F(HardeningTest, RenderLargerThanTheCapIsRefusedWith422NamingLevel) {
  ServerConfig c = base_config();
  c.max_render_bytes = 1u << 20;
  start(c);
  const std::string id = submit(catenoid_job(2));
  ASSERT_EQ(wait_state(id, "succeeded").at("state"), "succeeded");
  const HttpReply big = get("/v1/jobs/" + id + "/result?level=6&format=obj");
  EXPECT_EQ(big.status, 422) << big.body;
  EXPECT_EQ(big.headers.at("content-type"), "application/problem+json");
  EXPECT_EQ(big.json_body().at("parameter"), "level");
  EXPECT_EQ(get("/v1/jobs/" + id + "/result?level=1").status, 200);
}

TEST_F(HardeningTest, SizeEstimateIsAnUpperBoundWithinAFactorOfTwo) {
  start(base_config());
  const std::string id = submit(catenoid_job(2));
  ASSERT_EQ(wait_state(id, "succeeded").at("state"), "succeeded");
  const auto result = server_->registry().result(id).result;
  ASSERT_TRUE(result);
  for (int level : {2, 4})
    for (OutputFormat f : {OutputFormat::Glb, OutputFormat::Gltf, OutputFormat::Obj}) {
      const std::size_t actual = result->render(f, SurfaceKind::Limit, level)->size();
      const std::size_t estimate = result->estimated_bytes(f, SurfaceKind::Limit, level);
      EXPECT_LE(actual, estimate) << extension(f) << " level " << level;
      EXPECT_GE(2 * actual, estimate) << extension(f) << " level " << level;
      std::printf("%s level %d: %zu bytes, estimate %zu\n", extension(f), level, actual, estimate);
    }
}

/// A figure of /proc/PID/status in bytes ("VmRSS", "VmHWM").
std::size_t status_bytes(pid_t pid, const std::string& key) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind(key + ":", 0) == 0) return std::stoull(line.substr(key.size() + 1)) * 1024;
  return 0;
}

TEST_F(HardeningTest, MemoryStaysWithinTheRenderBudgetAcrossJobsAndFormats) {
  SKIP_MEMORY_MEASUREMENT_UNDER_ASAN();
  // The server runs in a child process, so that its resident memory is not mixed with the
  // client's (which holds every body it reads).
  const int level = env_level("SUBFLOW_TEST_RENDER_LEVEL", 4);  // 5 or 6 for a measurement
  ServerConfig c = base_config();
  c.render_cache_bytes = level >= 5 ? 32u << 20 : 8u << 20;
  int pipe_fds[2];
  ASSERT_EQ(pipe(pipe_fds), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    setup_logging(c.log_level, c.log_format);
    HttpServer server(c, embedded_documents(), "test");
    const unsigned short port = server.start();
    if (write(pipe_fds[1], &port, sizeof port) != sizeof port) _exit(3);
    pause();
    _exit(0);
  }
  ASSERT_EQ(read(pipe_fds[0], &port_, sizeof port_), static_cast<ssize_t>(sizeof port_));
  std::vector<std::string> ids;
  for (int i = 0; i < 4; ++i) ids.push_back(submit(catenoid_job(2, "j" + std::to_string(i))));
  for (const auto& id : ids) EXPECT_EQ(wait_state(id, "succeeded").at("state"), "succeeded");
  get("/v1/jobs/" + ids[0] + "/result?level=1");  // warm up the paths once
  const std::size_t before = status_bytes(child, "VmRSS");
  std::size_t fetched = 0, largest = 0;
  for (const auto& id : ids)
    for (const char* format : {"glb", "gltf", "obj"}) {
      const HttpReply r = get("/v1/jobs/" + id + "/result?level=" + std::to_string(level) + "&format=" + format);
      EXPECT_EQ(r.status, 200) << r.body.substr(0, 200);
      fetched += r.body.size();
      largest = std::max(largest, r.body.size());
    }
  const std::size_t after = status_bytes(child, "VmRSS"), peak = status_bytes(child, "VmHWM");
  kill(child, SIGKILL);
  waitpid(child, nullptr, 0);
  const std::size_t growth = after > before ? after - before : 0;
  std::printf("fetched %zu MiB at level %d; server RSS %zu -> %zu MiB (growth %zu MiB, budget %zu MiB, peak %zu MiB)\n",
              fetched >> 20, level, before >> 20, after >> 20, growth >> 20, c.render_cache_bytes >> 20, peak >> 20);
  // The budget is what bounds, not the sizes: keeping every rendering (as before) would grow
  // by `fetched`, more than the budget plus the margin. The margin is what one render holds
  // besides the kept ones (the body in flight and the tessellation it came from, about twice
  // the largest body) plus the allocator's slack: a fixed 24 MiB was missed by 1 MiB at level 4
  // in a parallel test run.
  const std::size_t margin = 2 * largest + (8u << 20);
  EXPECT_GT(fetched, c.render_cache_bytes + margin);
  EXPECT_LT(growth, c.render_cache_bytes + margin);
}

/// Latencies of GET /v1/info (ms) while `busy` holds.
std::vector<double> info_latencies(HardeningTest* t, const std::function<HttpReply(const std::string&)>& get,
                                   const std::atomic<bool>& busy) {
  std::vector<double> ms;
  while (busy) {
    const auto t0 = std::chrono::steady_clock::now();
    EXPECT_EQ(get("/v1/info").status, 200);
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    std::this_thread::sleep_for(5ms);
  }
  (void)t;
  return ms;
}

TEST_F(HardeningTest, RendersDoNotStarveCheapRequests) {
  const int level = env_level("SUBFLOW_TEST_RENDER_LEVEL", 4);  // 5 or 6 for a measurement
  start(base_config());
  const std::string a = submit(catenoid_job(2, "a")), b = submit(catenoid_job(2, "b"));
  ASSERT_EQ(wait_state(a, "succeeded").at("state"), "succeeded");
  ASSERT_EQ(wait_state(b, "succeeded").at("state"), "succeeded");
  std::atomic<int> left{2};
  std::atomic<bool> busy{true};
  std::vector<int> statuses(2);
  auto render = [&](int i, const std::string& id) {
    statuses[i] = get("/v1/jobs/" + id + "/result?format=obj&level=" + std::to_string(level)).status;
    if (--left == 0) busy = false;
  };
  const auto t0 = std::chrono::steady_clock::now();
  std::thread ra(render, 0, a), rb(render, 1, b);
  std::this_thread::sleep_for(20ms);
  std::vector<double> ms = info_latencies(this, [&](const std::string& t) { return get(t); }, busy);
  ra.join();
  rb.join();
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(statuses[0], 200);
  EXPECT_EQ(statuses[1], 200);
  ASSERT_FALSE(ms.empty());
  std::sort(ms.begin(), ms.end());
  const double p99 = ms[std::min(ms.size() - 1, ms.size() * 99 / 100)];
  std::printf("two level-%d renders took %.2f s; GET /v1/info: %zu requests, p50 %.2f ms, p99 %.2f ms, max %.2f ms\n", level, total,
              ms.size(), ms[ms.size() / 2], p99, ms.back());
  EXPECT_LT(p99, 250.0);
}

TEST_F(HardeningTest, FullRenderQueueAnswers503WithRetryAfter) {
  ServerConfig c = base_config();
  c.render_threads = 1;
  c.render_queue_capacity = 0;
  start(c);
  const std::string a = submit(catenoid_job(2, "a")), b = submit(catenoid_job(2, "b"));
  ASSERT_EQ(wait_state(a, "succeeded").at("state"), "succeeded");
  ASSERT_EQ(wait_state(b, "succeeded").at("state"), "succeeded");
  int first = 0;
  std::thread slow([&] { first = get("/v1/jobs/" + a + "/result?format=obj&level=5").status; });  // ~2 s
  std::this_thread::sleep_for(300ms);
  const HttpReply busy = get("/v1/jobs/" + b + "/result?format=glb&level=4");
  const int info = get("/v1/info").status;
  slow.join();
  EXPECT_EQ(busy.status, 503);
  EXPECT_EQ(busy.headers.count("retry-after"), 1u);
  EXPECT_NE(busy.body.find("render-queue-full"), std::string::npos);
  EXPECT_EQ(info, 200);
  EXPECT_EQ(first, 200);
  EXPECT_EQ(get("/v1/jobs/" + a + "/result?format=obj&level=5").status, 200);  // now kept: no render needed
}

TEST_F(HardeningTest, SlowReaderGetsTheWholeDownloadPastTheIdleTimeout) {
  ServerConfig c = base_config();
  c.idle_timeout = 1s;
  start(c);
  const std::string id = submit(catenoid_job(2));
  ASSERT_EQ(wait_state(id, "succeeded").at("state"), "succeeded");
  asio::io_context ioc;
  tcp::socket socket(ioc);
  socket.open(tcp::v4());
  socket.set_option(asio::socket_base::receive_buffer_size(32 * 1024));  // the kernel must not absorb the body
  socket.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port_));
  set_timeout(socket, 30);
  const std::string target = "/v1/jobs/" + id + "/result?format=glb&level=4";  // 2.6 MB
  asio::write(socket, asio::buffer("GET " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n"));
  // Under 1 MB/s: at most 64 KiB (in practice the 32 KiB receive buffer) every 32 ms.
  std::string raw;
  char buf[65536];
  const auto t0 = std::chrono::steady_clock::now();
  for (;;) {
    beast::error_code ec;
    const std::size_t n = socket.read_some(asio::buffer(buf), ec);
    raw.append(buf, n);
    if (ec) {
      std::printf("read ended: %s after %zu bytes\n", ec.message().c_str(), raw.size());
      break;
    }
    std::this_thread::sleep_for(32ms);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::size_t header_end = raw.find("\r\n\r\n");
  ASSERT_NE(header_end, std::string::npos);
  EXPECT_EQ(status_of(raw), 200);
  const std::string head = raw.substr(0, header_end);
  const std::size_t cl = head.find("Content-Length: ");
  ASSERT_NE(cl, std::string::npos);
  const std::size_t length = std::stoull(head.substr(cl + 16));
  std::printf("%zu bytes in %.2f s with a 1 s idle timeout\n", length, seconds);
  EXPECT_GT(seconds, 2.0);  // longer than the idle timeout, or the test proves nothing
  EXPECT_EQ(raw.size() - header_end - 4, length);
}

}  // namespace
}  // namespace subflow

namespace subflow {
namespace {

using namespace testing_support;

TEST_F(HardeningTest, DeferredRenderAnswersHeadAndKeepsCorsHeaders) {
  ServerConfig c = base_config();
  c.cors_origins = {"https://app.example"};
  start(c);
  const std::string id = submit(catenoid_job(2));
  ASSERT_EQ(wait_state(id, "succeeded").at("state"), "succeeded");
  const std::string target = "/v1/jobs/" + id + "/result?format=gltf&level=2";
  // HEAD first: the rendering is made on the render pool only to learn its length.
  const HttpReply head = request(http::verb::head, target, "", {{"Origin", "https://app.example"}});
  EXPECT_EQ(head.status, 200);
  EXPECT_TRUE(head.body.empty());
  const HttpReply got = request(http::verb::get, target, "", {{"Origin", "https://app.example"}});
  EXPECT_EQ(got.status, 200);
  EXPECT_EQ(head.headers.at("content-length"), std::to_string(got.body.size()));
  EXPECT_EQ(got.headers.at("access-control-allow-origin"), "https://app.example");
  EXPECT_EQ(head.headers.at("access-control-allow-origin"), "https://app.example");
  EXPECT_EQ(got.headers.at("content-type"), head.headers.at("content-type"));
  EXPECT_NE(got.headers.at("content-disposition").find(id + ".gltf"), std::string::npos);
}

}  // namespace
}  // namespace subflow
