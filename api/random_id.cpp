#include "api/random_id.h"

#include <sys/random.h>

#include <array>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <system_error>

namespace subflow {
namespace {

/// Fills `bytes` from getrandom(2), falling back to /dev/urandom on kernels without it.
void os_random(std::uint8_t* bytes, std::size_t size) {
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = getrandom(bytes + done, size - done, 0);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != ENOSYS) throw std::system_error(errno, std::generic_category(), "getrandom");
    break;
  }
  if (done == size) return;
  std::FILE* urandom = std::fopen("/dev/urandom", "rb");
  if (!urandom) throw std::system_error(errno, std::generic_category(), "/dev/urandom");
  const std::size_t n = std::fread(bytes + done, 1, size - done, urandom);
  std::fclose(urandom);
  if (n != size - done) throw std::system_error(std::make_error_code(std::errc::io_error), "/dev/urandom is short");
}

}  // namespace

std::string random_id() {
  static constexpr char kHex[] = "0123456789abcdef";
  std::array<std::uint8_t, 16> bits{};
  os_random(bits.data(), bits.size());
  std::string id;
  id.reserve(2 * bits.size());
  for (const std::uint8_t b : bits) {
    id += kHex[b >> 4];
    id += kHex[b & 15];
  }
  return id;
}

}  // namespace subflow
