#pragma once
// What every connection of the server shares (server/http_session.h, server/listener.h): the
// settings, the API, the pools, the limits and the counters. Owned by HttpServer::Impl.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <string>

#include <boost/asio/thread_pool.hpp>

#include "api/job_registry.h"
#include "api/routes.h"
#include "server/rate_limiter.h"
#include "server/render_pool.h"
#include "server/server_config.h"

namespace subflow {

struct ServerContext {
  const ServerConfig& config;
  const std::string& version;
  const ApiService& api;
  JobRegistry& registry;
  boost::asio::thread_pool& handlers;  // ApiService::handle off the I/O threads
  RenderPool& renders;                 // Response::deferred, off the handler threads
  RateLimiter& rate_limiter;

  std::atomic<bool> stopping{false};          // SIGTERM: one request per connection, then close
  std::atomic<std::size_t> connections{0};    // live sessions (the --max-connections count)
  std::atomic<std::size_t> live_streams{0};   // event streams not yet ended
  std::atomic<std::size_t> in_flight{0};      // requests read but not yet fully answered
  std::atomic<std::uint64_t> next_request{1}; // generated request ids
};

}  // namespace subflow
