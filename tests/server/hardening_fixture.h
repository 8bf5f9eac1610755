#pragma once
// Helpers of the hardening tests (issue 14): the real server on an ephemeral loopback port,
// raw and Beast clients, and the process's memory figures.

#include <gtest/gtest.h>
#include <sys/socket.h>

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <chrono>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "api/job_registry.h"
#include "engine/io/read_file.h"
#include "server/embedded_documents.h"
#include "server/http_server.h"
#include "server/logging.h"

namespace subflow::testing_support {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using tcp = asio::ip::tcp;
using nlohmann::json;
using namespace std::chrono_literals;

inline const std::string& catenoid() {
  static const std::string text = read_file(SUBFLOW_SOURCE_DIR "/examples/catenoid.json");
  return text;
}

/// The catenoid with `steps` iterations (~8 ms each at quadrature level 2); 0: until cancelled.
inline std::string catenoid_job(int steps, const std::string& name = "c") {
  json j = json::parse(catenoid());
  j["name"] = name;
  j["flow"]["max_steps"] = steps > 0 ? steps : 100000;
  j["flow"]["stop"] = "displacement";
  j["flow"]["tolerance"] = 1e-300;
  j["flow"]["quadrature_level"] = 2;
  return j.dump();
}

struct HttpReply {
  int status = 0;
  std::map<std::string, std::string> headers;  // lower-case names
  std::string body;
  json json_body() const { return json::parse(body); }
};

inline void set_timeout(tcp::socket& socket, int seconds = 20) {
  timeval tv{seconds, 0};
  setsockopt(socket.native_handle(), SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  setsockopt(socket.native_handle(), SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
}

inline HttpReply to_reply(const http::response<http::string_body>& res) {
  HttpReply r;
  r.status = res.result_int();
  for (const auto& f : res) {
    std::string name(f.name_string());
    for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    r.headers[name] = std::string(f.value());
  }
  r.body = res.body();
  return r;
}

/// One HTTP/1.1 request to the server on `port` (a JSON body gets its Content-Type), the
/// whole answer read back.
inline HttpReply http_request(unsigned short port, http::verb verb, const std::string& target, const std::string& body = "",
                              const std::map<std::string, std::string>& headers = {}, int timeout_seconds = 20) {
  asio::io_context ioc;
  tcp::socket socket(ioc);
  socket.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
  set_timeout(socket, timeout_seconds);
  http::request<http::string_body> req(verb, target, 11);
  req.set(http::field::host, "127.0.0.1");
  if (!body.empty()) req.set(http::field::content_type, "application/json");
  for (const auto& [k, v] : headers) req.set(k, v);
  req.body() = body;
  req.prepare_payload();
  http::write(socket, req);
  beast::flat_buffer buffer;
  http::response_parser<http::string_body> parser;
  parser.body_limit(std::numeric_limits<std::uint64_t>::max());  // not none: Boost 1.74 compares none as the smallest limit
  parser.skip(verb == http::verb::head);
  http::read(socket, buffer, parser);
  beast::error_code ec;
  socket.shutdown(tcp::socket::shutdown_both, ec);
  return to_reply(parser.get());
}

/// Sends `raw` bytes as they are and reads until the server closes (or 10 s pass).
inline std::string raw_exchange(unsigned short port, const std::string& raw) {
  asio::io_context ioc;
  tcp::socket socket(ioc);
  socket.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
  set_timeout(socket, 10);
  asio::write(socket, asio::buffer(raw));
  std::string out;
  char buf[65536];
  for (;;) {
    beast::error_code ec;
    const std::size_t n = socket.read_some(asio::buffer(buf), ec);
    out.append(buf, n);
    if (ec) break;
  }
  return out;
}

inline int status_of(const std::string& raw_response) {
  if (raw_response.size() < 12) return 0;
  return std::stoi(raw_response.substr(9, 3));
}

/// A figure of /proc/self/status in bytes ("VmRSS", "VmHWM").
inline std::size_t proc_status_bytes(const std::string& key) {
  std::ifstream in("/proc/self/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind(key + ":", 0) == 0) return std::stoull(line.substr(key.size() + 1)) * 1024;
  return 0;
}

class HardeningTest : public ::testing::Test {
 protected:
  static ServerConfig base_config() {
    ServerConfig c;
    c.port = 0;
    c.workers = 2;
    c.queue_capacity = 4;
    c.max_body_bytes = 256 * 1024;
    c.shutdown_grace = 0s;
    c.sse_keepalive = 200ms;
    c.log_level = "warn";
    c.cache_bytes = 64u << 20;
    c.rate_limit = 0;  // the helpers poll job status at 100 Hz
    return c;
  }
  void start(const ServerConfig& c) {
    setup_logging(c.log_level, c.log_format);
    server_ = std::make_unique<HttpServer>(c, embedded_documents(), "test");
    port_ = server_->start();
  }
  void TearDown() override { server_.reset(); }

  HttpReply request(http::verb verb, const std::string& target, const std::string& body = "",
                    std::map<std::string, std::string> headers = {}) {
    return http_request(port_, verb, target, body, std::move(headers), 60);
  }
  HttpReply get(const std::string& target) { return request(http::verb::get, target); }
  std::string submit(const std::string& body) {
    const HttpReply r = request(http::verb::post, "/v1/jobs", body);
    EXPECT_EQ(r.status, 202) << r.body;
    return r.status == 202 ? r.json_body().at("id").get<std::string>() : std::string();
  }
  json wait_state(const std::string& id, const std::string& state, std::chrono::seconds timeout = 60s) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    json s = get("/v1/jobs/" + id).json_body();
    while (s.at("state") != state && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(10ms);
      s = get("/v1/jobs/" + id).json_body();
    }
    return s;
  }

  std::unique_ptr<HttpServer> server_;
  unsigned short port_ = 0;
};

}  // namespace subflow::testing_support
