#pragma once
// The accept loop (Beast http_server_async's listener) with two guards (issue 14):
//  - out of file descriptors (EMFILE/ENFILE) or memory, accept fails at once, again and again:
//    retrying at once spun a core and logged a million lines in 4 s. A failure starts a
//    back-off episode instead: retry after 50 ms, doubling to 1 s, one log line when it starts
//    and one when accepting works again;
//  - beyond --max-connections live connections a new one is answered 503 and closed, so that
//    idle keep-alive clients cannot hold every descriptor.

#include <chrono>
#include <cstddef>
#include <functional>
#include <string>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>

#include "server/server_context.h"

namespace subflow {

class Listener {
 public:
  using OnConnection = std::function<void(boost::asio::ip::tcp::socket)>;
  Listener(boost::asio::io_context& ioc, ServerContext& context, OnConnection on_connection);

  /// Binds and listens; returns the bound port. \throws std::runtime_error.
  unsigned short open(const std::string& host, unsigned short port);
  void start();
  /// Stops accepting (from any thread).
  void close();

 private:
  void do_accept();
  void on_accept(boost::system::error_code ec, boost::asio::ip::tcp::socket socket);
  void back_off(const boost::system::error_code& ec);
  void refuse(boost::asio::ip::tcp::socket socket);

  boost::asio::io_context& ioc_;
  ServerContext& context_;
  OnConnection on_connection_;
  boost::asio::ip::tcp::acceptor acceptor_;
  boost::asio::steady_timer backoff_timer_;
  std::chrono::milliseconds backoff_{0};  // 0: not in a back-off episode
  std::size_t failures_ = 0;              // failed accepts in this episode
};

}  // namespace subflow
