#pragma once
// The threads that render results (issue 14: two level-6 renders on the request handlers made
// GET /v1/info wait 11.9 s). Renders run here, on threads of their own, so the handler pool
// stays free for cheap requests; the queue is bounded so that a burst of render requests is
// answered 503 + Retry-After instead of piling up memory and latency.

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace subflow {

class RenderPool {
 public:
  /// `threads` >= 1 render at once; `capacity` tasks may wait beyond them.
  RenderPool(std::size_t threads, std::size_t capacity);
  ~RenderPool();
  RenderPool(const RenderPool&) = delete;
  RenderPool& operator=(const RenderPool&) = delete;

  /// Queues `task`; false when every thread is busy and `capacity` tasks wait already or the pool stopped (the caller answers 503).
  bool try_post(std::function<void()> task);
  /// Drops the waiting tasks (destroying them, which closes their sessions), lets the running
  /// ones finish and joins the threads. Idempotent.
  void stop();
  std::size_t queued() const;

 private:
  void run();

  const std::size_t thread_count_, capacity_;
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<std::function<void()>> tasks_;
  bool stopping_ = false;
  std::size_t busy_ = 0;  // threads running a task
  std::vector<std::thread> threads_;
};

}  // namespace subflow
