#pragma once
// A caller and one helper thread kept for a run of many short fork–join steps: the sweeps
// and products of a multigrid cycle take microseconds on its coarse levels and a few
// milliseconds on the finest, where starting a thread per step (run_chunks, about 50 µs on
// the 2-core machine here) costs as much as the work. Between steps the helper spins for a
// few microseconds, then sleeps on the atomic (a futex), so an idle team costs no CPU.

#include <atomic>
#include <cstdint>
#include <exception>
#include <functional>
#include <thread>

namespace subflow {

class ThreadTeam {
 public:
  ThreadTeam();
  ~ThreadTeam();
  ThreadTeam(const ThreadTeam&) = delete;
  ThreadTeam& operator=(const ThreadTeam&) = delete;

  /// Runs work(0) on the calling thread and work(1) on the helper, and waits for both. If
  /// they throw, rethrows chunk 0's exception, else chunk 1's (as run_chunks does). Not
  /// reentrant: one caller at a time.
  void run(const std::function<void(int chunk)>& work);

 private:
  void serve();

  std::atomic<std::uint32_t> posted_{0};    // steps handed to the helper (and its stop signal)
  std::atomic<std::uint32_t> finished_{0};  // steps it has finished
  const std::function<void(int)>* work_ = nullptr;  // written before posted_ is raised
  std::exception_ptr helper_error_;                  // read after finished_ is seen
  bool stop_ = false;
  std::thread helper_;
};

}  // namespace subflow
