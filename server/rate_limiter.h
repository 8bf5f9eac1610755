#pragma once
// Requests per second per client address (issue 14: no client may starve the others): a token
// bucket per remote IP. Each request takes a token; tokens refill at `rate` per second up to
// `burst`. An empty bucket answers 429 with Retry-After. rate 0 turns it off.

#include <chrono>
#include <cstddef>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>

namespace subflow {

class RateLimiter {
 public:
  using Clock = std::chrono::steady_clock;
  RateLimiter(double rate, double burst);

  /// nullopt: allowed (a token taken). Otherwise the whole seconds until a token is back.
  std::optional<int> take(const std::string& client, Clock::time_point now = Clock::now());
  bool enabled() const { return rate_ > 0; }

 private:
  struct Bucket {
    double tokens;
    Clock::time_point last;
  };
  void prune(Clock::time_point now);

  const double rate_, burst_;
  std::mutex mutex_;
  std::unordered_map<std::string, Bucket> buckets_;
  Clock::time_point last_prune_{};
};

}  // namespace subflow
