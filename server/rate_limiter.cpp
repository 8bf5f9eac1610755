#include "server/rate_limiter.h"

#include <algorithm>
#include <cmath>

namespace subflow {

RateLimiter::RateLimiter(double rate, double burst) : rate_(rate), burst_(std::max(burst, 1.0)) {}

std::optional<int> RateLimiter::take(const std::string& client, Clock::time_point now) {
  if (!enabled()) return std::nullopt;
  std::lock_guard lock(mutex_);
  prune(now);
  auto [it, fresh] = buckets_.try_emplace(client, Bucket{burst_, now});
  Bucket& b = it->second;
  if (!fresh) {
    const double elapsed = std::chrono::duration<double>(now - b.last).count();
    b.tokens = std::min(burst_, b.tokens + elapsed * rate_);
    b.last = now;
  }
  if (b.tokens >= 1.0) {
    b.tokens -= 1.0;
    return std::nullopt;
  }
  return std::max(1, static_cast<int>(std::ceil((1.0 - b.tokens) / rate_)));
}

void RateLimiter::prune(Clock::time_point now) {
  // A bucket that has refilled is the same as no bucket: forget it, so that the map holds only
  // clients active in the last burst/rate seconds (bounded memory under many addresses).
  if (now - last_prune_ < std::chrono::seconds(10)) return;
  last_prune_ = now;
  const auto full_after = std::chrono::duration<double>(burst_ / rate_);
  std::erase_if(buckets_, [&](const auto& kv) { return now - kv.second.last > full_after; });
}

}  // namespace subflow
