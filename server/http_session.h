#pragma once
// One connection (Beast http_server_async's session), on its own strand: read a request,
// check its framing, hand it to a handler thread (or, for a deferred rendering, the render
// pool), write the response in pieces, repeat while keep-alive; or run an event stream.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include "api/http_types.h"
#include "server/server_context.h"

namespace subflow {

class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(boost::asio::ip::tcp::socket&& socket, ServerContext& context);
  ~HttpSession();
  HttpSession(const HttpSession&) = delete;
  HttpSession& operator=(const HttpSession&) = delete;

  void run();
  /// Closes the connection from any thread (server stop).
  void close();

 private:
  using Clock = std::chrono::steady_clock;
  using Body = std::shared_ptr<const std::string>;

  void do_read();
  void on_header(boost::beast::error_code ec, std::size_t);
  void read_body();
  void on_read_error(boost::beast::error_code ec);
  void reply_early(Response r);
  void on_read(boost::beast::error_code ec, std::size_t);
  void dispatch(Request r);
  void run_deferred(Response outer);
  Response handle_guarded(const Request& r);
  void on_response(Response r);
  void send(Response r);
  void write_body(Body body, std::size_t offset, std::size_t sent, bool keep, unsigned status);
  void log_access(unsigned status, std::size_t bytes);
  /// The in-flight count that shutdown waits for (one per request, from header to last byte).
  void begin_request();
  void end_request();

  // Server-Sent Events (chunked on HTTP/1.1; raw text closed by the end of the connection on 1.0)
  void start_stream(Response r);
  void pump();
  void write_events(std::function<void()> next);
  void arm_keepalive();
  void end_stream();
  void write_end();

  void drain_and_close();
  void drain(std::shared_ptr<std::array<char, 16384>> scratch);
  void do_close();

  boost::beast::tcp_stream stream_;
  boost::beast::flat_buffer buffer_;
  ServerContext& context_;
  std::string client_;  // the remote address (rate limit key)
  std::optional<boost::beast::http::request_parser<boost::beast::http::string_body>> parser_;
  std::string request_id_, method_, target_;
  unsigned version_ = 11;
  bool keep_alive_ = true, closed_ = false, drain_on_close_ = false, send_buffer_capped_ = false, in_flight_ = false;
  Clock::time_point start_{};
  // SSE state (touched on the strand only)
  bool streaming_ = false, chunked_ = true, writing_ = false, ending_ = false;
  std::string job_id_, out_;
  std::uint64_t last_event_ = 0, token_ = 0;
  std::size_t stream_bytes_ = 0;
  boost::asio::steady_timer keepalive_timer_;
};

}  // namespace subflow
