#include "server/listener.h"

#include <algorithm>
#include <atomic>
#include <memory>
#include <stdexcept>

#include <boost/asio/post.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core/tcp_stream.hpp>
#include <boost/asio/write.hpp>

#include "api/problem.h"
#include "server/logging.h"

namespace subflow {

namespace asio = boost::asio;
namespace beast = boost::beast;
using tcp = asio::ip::tcp;

namespace {

constexpr std::chrono::milliseconds kFirstBackoff{50}, kMaxBackoff{1000};

/// The whole 503 a refused connection gets: written at once, without reading the request.
const std::string& over_capacity_response() {
  static const std::string text = [] {
    const std::string body =
        make_problem(503, "over-capacity", "Over capacity", "the server has too many open connections; retry later").to_json().dump();
    return "HTTP/1.1 503 Service Unavailable\r\nContent-Type: application/problem+json\r\nRetry-After: 1\r\n"
           "Connection: close\r\nContent-Length: " +
           std::to_string(body.size()) + "\r\n\r\n" + body;
  }();
  return text;
}

}  // namespace

Listener::Listener(asio::io_context& ioc, ServerContext& context, OnConnection on_connection)
    : ioc_(ioc), context_(context), on_connection_(std::move(on_connection)), acceptor_(asio::make_strand(ioc)),
      backoff_timer_(acceptor_.get_executor()) {}

unsigned short Listener::open(const std::string& host, unsigned short port) {
  boost::system::error_code ec;
  const auto address = asio::ip::make_address(host, ec);
  if (ec) throw std::runtime_error("bad --host '" + host + "': " + ec.message());
  const tcp::endpoint endpoint(address, port);
  acceptor_.open(endpoint.protocol(), ec);
  if (!ec) acceptor_.set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) acceptor_.bind(endpoint, ec);
  if (!ec) acceptor_.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) throw std::runtime_error("cannot listen on " + host + ":" + std::to_string(port) + ": " + ec.message());
  return acceptor_.local_endpoint().port();
}

void Listener::start() {
  asio::post(acceptor_.get_executor(), [this] { do_accept(); });
}

void Listener::close() {
  asio::post(acceptor_.get_executor(), [this] {
    boost::system::error_code ec;
    acceptor_.close(ec);
    backoff_timer_.cancel();
  });
}

void Listener::do_accept() {
  if (!acceptor_.is_open()) return;
  acceptor_.async_accept(asio::make_strand(ioc_), [this](boost::system::error_code ec, tcp::socket socket) {
    on_accept(ec, std::move(socket));
  });
}

void Listener::on_accept(boost::system::error_code ec, tcp::socket socket) {
  if (ec == asio::error::operation_aborted || !acceptor_.is_open()) return;
  if (ec == asio::error::connection_aborted) return do_accept();  // the client gave up; nothing is short
  if (ec) return back_off(ec);
  if (backoff_.count() > 0) {
    log_event(LogLevel::Info, "accepting again", {{"failed_accepts", failures_}});
    backoff_ = std::chrono::milliseconds(0);
    failures_ = 0;
  }
  if (context_.connections.load() >= context_.config.max_connections) refuse(std::move(socket));
  else on_connection_(std::move(socket));
  do_accept();
}

void Listener::back_off(const boost::system::error_code& ec) {
  ++failures_;
  if (backoff_.count() == 0) {
    // One line per episode: the error repeats for as long as descriptors are short.
    log_event(LogLevel::Warn, "accept failed", {{"error", ec.message()}, {"retry_ms", kFirstBackoff.count()}});
    backoff_ = kFirstBackoff;
  } else {
    backoff_ = std::min(backoff_ * 2, kMaxBackoff);
  }
  backoff_timer_.expires_after(backoff_);
  backoff_timer_.async_wait([this](boost::system::error_code wait_ec) {
    if (!wait_ec) do_accept();
  });
}

void Listener::refuse(tcp::socket socket) {
  // Written without reading the request; then a short lingering read so that the client's
  // unread request does not turn our close into a reset that loses the 503.
  struct Refused {
    explicit Refused(tcp::socket s) : stream(std::move(s)) {}
    beast::tcp_stream stream;
    char scratch[4096];
  };
  auto r = std::make_shared<Refused>(std::move(socket));
  r->stream.expires_after(std::chrono::seconds(2));
  asio::async_write(r->stream, asio::buffer(over_capacity_response()), [r](boost::system::error_code ec, std::size_t) {
    if (ec) return;
    boost::system::error_code ignored;
    r->stream.socket().shutdown(tcp::socket::shutdown_send, ignored);
    r->stream.async_read_some(asio::buffer(r->scratch), [r](boost::system::error_code, std::size_t) {
      // One read (the request, or EOF, or the timeout) is enough; the connection closes here.
    });
  });
  static std::atomic<std::uint64_t> refused{0};
  if ((refused++ & 1023) == 0)
    log_event(LogLevel::Warn, "connection refused: too many connections",
              {{"max_connections", context_.config.max_connections}, {"refused_total", refused.load()}});
}

}  // namespace subflow
