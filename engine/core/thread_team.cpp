#include "engine/core/thread_team.h"

namespace subflow {
namespace {

// Busy checks before sleeping: about 20–40 µs, longer than the serial work between two steps
// of a cycle (a restriction, a coarse solve) on the meshes measured.
constexpr int kSpins = 2000;

inline void relax_cpu() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

/// Waits until `value` differs from `old` (spinning first), and returns the new value.
std::uint32_t await_change(const std::atomic<std::uint32_t>& value, std::uint32_t old) {
  for (int i = 0; i < kSpins; ++i) {
    const std::uint32_t now = value.load(std::memory_order_acquire);
    if (now != old) return now;
    relax_cpu();
  }
  value.wait(old, std::memory_order_acquire);
  return value.load(std::memory_order_acquire);
}

}  // namespace

ThreadTeam::ThreadTeam() : helper_([this] { serve(); }) {}

ThreadTeam::~ThreadTeam() {
  stop_ = true;
  posted_.fetch_add(1, std::memory_order_release);
  posted_.notify_one();
  helper_.join();
}

void ThreadTeam::serve() {
  std::uint32_t seen = 0;
  while (true) {
    seen = await_change(posted_, seen);
    if (stop_) return;
    try {
      (*work_)(1);
    } catch (...) {
      helper_error_ = std::current_exception();
    }
    finished_.store(seen, std::memory_order_release);
    finished_.notify_one();
  }
}

void ThreadTeam::run(const std::function<void(int chunk)>& work) {
  work_ = &work;
  helper_error_ = nullptr;
  const std::uint32_t step = posted_.fetch_add(1, std::memory_order_release) + 1;
  posted_.notify_one();
  std::exception_ptr own_error;
  try {
    work(0);
  } catch (...) {
    own_error = std::current_exception();
  }
  std::uint32_t done = finished_.load(std::memory_order_acquire);
  while (done != step) done = await_change(finished_, done);
  if (own_error) std::rethrow_exception(own_error);
  if (helper_error_) std::rethrow_exception(helper_error_);
}

}  // namespace subflow
