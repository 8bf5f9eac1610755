// What one request can make the server hold (issue 14, reproducer 2): documents built to cost
// memory out of proportion to their size are refused early, and the process's peak resident
// set, measured here, stays within a small multiple of the body size.

#include <gtest/gtest.h>
#include <sys/socket.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/read.hpp>
#include <boost/asio/write.hpp>
#include <fstream>
#include <string>

#include "server/embedded_documents.h"
#include "server/http_server.h"
#include "server/logging.h"
#include "tests/sanitizers.h"

namespace subflow {
namespace {

namespace asio = boost::asio;
using tcp = asio::ip::tcp;

/// A field of /proc/self/status in kB ("VmHWM", "VmRSS").
long proc_status_kb(const std::string& field) {
  std::ifstream in("/proc/self/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind(field + ":", 0) == 0) return std::stol(line.substr(field.size() + 1));
  return -1;
}

/// Resets the peak resident set (VmHWM) to the current one (Linux: clear_refs mode 5).
void reset_peak() { std::ofstream("/proc/self/clear_refs") << "5"; }

/// POSTs `body` as a job and returns the status code of the answer.
int post_job(unsigned short port, const std::string& body) {
  asio::io_context ioc;
  tcp::socket socket(ioc);
  socket.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
  timeval tv{30, 0};
  setsockopt(socket.native_handle(), SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  const std::string head = "POST /v1/jobs HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\nContent-Length: " +
                           std::to_string(body.size()) + "\r\nConnection: close\r\n\r\n";
  asio::write(socket, asio::buffer(head));
  asio::write(socket, asio::buffer(body));
  std::string answer;
  boost::system::error_code ec;
  asio::read(socket, asio::dynamic_buffer(answer), ec);  // until the server closes
  if (answer.size() < 12 || answer.rfind("HTTP/1.1 ", 0) != 0) return 0;
  return std::stoi(answer.substr(9, 3));
}

class RequestMemoryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ServerConfig c;
    c.port = 0;
    c.workers = 1;
    c.log_level = "error";
    setup_logging(c.log_level, c.log_format);
    server_ = std::make_unique<HttpServer>(c, embedded_documents(), "test");
    port_ = server_->start();
  }
  /// The peak resident set while the server answers `body`, above the resident set before, MB.
  double peak_growth_mb(const std::string& body, int expected_status) {
    reset_peak();
    const long before = proc_status_kb("VmRSS");
    EXPECT_EQ(post_job(port_, body), expected_status);
    return (proc_status_kb("VmHWM") - before) / 1024.0;
  }
  std::unique_ptr<HttpServer> server_;
  unsigned short port_ = 0;
};

TEST_F(RequestMemoryTest, DeeplyNestedDocumentsAreRefusedInLittleMemory) {
  SKIP_MEMORY_MEASUREMENT_UNDER_ASAN();
  if (proc_status_kb("VmHWM") < 0) GTEST_SKIP() << "no /proc/self/status";
  // 10⁵ levels of '[' (100 kB): 370 MB at 2·10⁴ levels and bad_alloc at 10⁵ before the limit.
  const double brackets = peak_growth_mb(std::string(100000, '['), 400);
  // ~1 MB of nested objects with 20 kB keys: 494 MB before (a pointer string per level).
  std::string keys;
  for (int i = 0; i < 50; ++i) keys += "{\"" + std::string(20000, 'k' ) + "\":";
  const double keyed = peak_growth_mb(keys, 400);
  RecordProperty("nested_brackets_peak_mb", std::to_string(brackets));
  RecordProperty("nested_keys_peak_mb", std::to_string(keyed));
  // The body is buffered once by the HTTP parser and once as the request; a few MB of slack
  // for the allocator and thread stacks.
  EXPECT_LT(brackets, 16.0);
  EXPECT_LT(keyed, 24.0);
  EXPECT_EQ(post_job(port_, "{}"), 400);  // and it is still serving
}

TEST_F(RequestMemoryTest, AMeshAboveTheLimitIsRefusedBeforeItIsBuilt) {
  SKIP_MEMORY_MEASUREMENT_UNDER_ASAN();
  if (proc_status_kb("VmHWM") < 0) GTEST_SKIP() << "no /proc/self/status";
  // 16 MB of vertex coordinates (under the body limit): 1.6 million vertices, 8x the limit.
  std::string body = "{\"mesh\":{\"faces\":[],\"vertices\":[";
  while (body.size() < (15u << 20)) body += "[0,0,0],";
  body += "[0,0,0]]}}";
  const double grown = peak_growth_mb(body, 422);
  RecordProperty("oversized_mesh_peak_mb", std::to_string(grown));
  // Reading stops when the document's estimated size passes 96 MiB (the DOM, not the mesh, is
  // what such a body costs: 330 MB before the budget); the body is held twice besides.
  EXPECT_LT(grown, 96.0 * 1.5 + 2 * 16);
}

}  // namespace
}  // namespace subflow
