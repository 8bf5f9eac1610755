#include "server/render_pool.h"

#include <algorithm>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "server/logging.h"

namespace subflow {

RenderPool::RenderPool(std::size_t threads, std::size_t capacity)
    : thread_count_(std::max<std::size_t>(threads, 1)), capacity_(capacity) {
  for (std::size_t i = 0; i < thread_count_; ++i) threads_.emplace_back([this] { run(); });
}

RenderPool::~RenderPool() { stop(); }

bool RenderPool::try_post(std::function<void()> task) {
  std::lock_guard lock(mutex_);
  // Idle threads take a task at once; beyond them `capacity_` may wait.
  if (stopping_ || tasks_.size() + busy_ >= thread_count_ + capacity_) return false;
  tasks_.push_back(std::move(task));
  ready_.notify_one();
  return true;
}

void RenderPool::stop() {
  std::deque<std::function<void()>> dropped;  // destroyed unlocked
  {
    std::lock_guard lock(mutex_);
    if (stopping_ && threads_.empty()) return;
    stopping_ = true;
    dropped.swap(tasks_);
    ready_.notify_all();
  }
  for (auto& t : threads_)
    if (t.joinable()) t.join();
  threads_.clear();
}

std::size_t RenderPool::queued() const {
  std::lock_guard lock(mutex_);
  return tasks_.size();
}

void RenderPool::run() {
  for (;;) {
    std::function<void()> task;
    {
      std::unique_lock lock(mutex_);
      ready_.wait(lock, [&] { return stopping_ || !tasks_.empty(); });
      if (tasks_.empty()) return;  // stopping
      task = std::move(tasks_.front());
      tasks_.pop_front();
      ++busy_;
    }
    // A task never throws by contract (the session wraps it); an escape must not end the process.
    try {
      task();
    } catch (const std::exception& e) {
      log_event(LogLevel::Error, "render task threw", {{"error", e.what()}});
    } catch (...) {
      log_event(LogLevel::Error, "render task threw");
    }
    task = nullptr;  // its captures (the session, the rendering) go before the next task
#if defined(__GLIBC__)
    // A render's scratch (tessellation arrays, stream buffers) is freed here but
    // glibc keeps such memory in this thread's arena: measured, three level-6 renders left
    // 900 MB resident with 256 MB kept. Returning it costs a few ms per render.
    malloc_trim(0);
#endif
    std::lock_guard lock(mutex_);
    --busy_;
  }
}

}  // namespace subflow
