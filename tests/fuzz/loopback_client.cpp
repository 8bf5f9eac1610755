#include "tests/fuzz/loopback_client.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdint>

namespace subflow::fuzz {
namespace {

using Clock = std::chrono::steady_clock;

/// The socket, closed when it goes out of scope.
class Socket {
 public:
  explicit Socket(int fd) : fd_(fd) {}
  ~Socket() {
    if (fd_ >= 0) ::close(fd_);
  }
  Socket(const Socket&) = delete;
  Socket& operator=(const Socket&) = delete;
  int fd() const { return fd_; }

 private:
  int fd_;
};

int connect_loopback(unsigned short port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return -1;
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(port);
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  // At a few hundred connections a second, those in TIME_WAIT (a minute, at the server's end
  // when it closes first) would soon hold all 28k ephemeral ports of one address pair, and
  // connect() would fail with EADDRNOTAVAIL. So each connection comes from the next of the 16M
  // loopback addresses (127.0.0.2 ...: all of 127/8 is loopback; 65k were used up within a
  // minute at ~1000 connections a second), and closes with a reset where it can, which leaves
  // no TIME_WAIT at all.
  constexpr std::uint32_t kFirst = 0x7F000002u, kLast = 0x7FFFFFFEu;  // 127.0.0.2 .. 127.255.255.254
  static std::atomic<std::uint32_t> next_source{0};
  sockaddr_in source{};
  source.sin_family = AF_INET;
  source.sin_addr.s_addr = htonl(kFirst + next_source++ % (kLast - kFirst + 1));
  ::bind(fd, reinterpret_cast<const sockaddr*>(&source), sizeof source);  // if it fails: 127.0.0.1
  const linger reset_on_close{1, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_LINGER, &reset_on_close, sizeof reset_on_close);
  // Blocking connect: on loopback it completes at once or is refused, unless a signal
  // (libFuzzer's SIGALRM watchdog, each second) interrupts it; it then goes on by itself.
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
    int error = errno;
    if (error == EINTR) {
      pollfd p{fd, POLLOUT, 0};
      while (::poll(&p, 1, 5000) < 0 && errno == EINTR) {
      }
      socklen_t size = sizeof error;
      if (!(p.revents & POLLOUT) || ::getsockopt(fd, SOL_SOCKET, SO_ERROR, &error, &size) != 0) error = ETIMEDOUT;
    }
    if (error != 0) {
      ::close(fd);
      errno = error;
      return -1;
    }
  }
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
  return fd;
}

int milliseconds_until(Clock::time_point t) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(t - Clock::now()).count();
  return left < 0 ? 0 : static_cast<int>(left);
}

}  // namespace

std::optional<std::string> exchange(unsigned short port, std::string_view request, ExchangeLimits limits) {
  Socket socket(connect_loopback(port));
  if (socket.fd() < 0) return std::nullopt;
  const Clock::time_point end = Clock::now() + limits.total;
  std::string received;
  std::size_t sent = 0;
  bool write_open = true;
  const auto close_write = [&] {
    ::shutdown(socket.fd(), SHUT_WR);
    write_open = false;
  };
  if (request.empty()) close_write();

  Clock::time_point quiet_end = Clock::now() + limits.quiet;
  while (Clock::now() < end) {
    pollfd p{socket.fd(), static_cast<short>(POLLIN | (write_open ? POLLOUT : 0)), 0};
    // While writing, only the total limit applies: a server reading a large body slowly is
    // not quiet. Once the request is out, silence ends the exchange.
    const int wait = milliseconds_until(write_open ? end : std::min(end, quiet_end));
    const int ready = ::poll(&p, 1, wait);
    if (ready < 0 && errno == EINTR) continue;  // the watchdog's SIGALRM, not the server
    if (ready <= 0) break;
    if (p.revents & POLLIN) {
      char buffer[16384];
      const ssize_t n = ::recv(socket.fd(), buffer, sizeof buffer, 0);
      if (n == 0) break;                                    // the server closed
      if (n < 0 && errno != EAGAIN && errno != EINTR) break;  // reset
      if (n > 0) received.append(buffer, static_cast<std::size_t>(n));
      quiet_end = Clock::now() + limits.quiet;
    } else if (p.revents & (POLLERR | POLLHUP)) {
      break;
    }
    if (write_open && (p.revents & POLLOUT)) {
      const ssize_t n = ::send(socket.fd(), request.data() + sent, request.size() - sent, MSG_NOSIGNAL);
      if (n > 0) sent += static_cast<std::size_t>(n);
      // The server may answer and close before taking it all (413, a parse error): done.
      if (sent == request.size() || (n < 0 && errno != EAGAIN && errno != EINTR)) {
        close_write();
        quiet_end = Clock::now() + limits.quiet;
      }
    }
  }
  return received;
}


}  // namespace subflow::fuzz
