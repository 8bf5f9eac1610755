#pragma once
// A job's cancel flag and deadline, seen from inside the long phases of a run (basis-table
// builds, assembly, solves), which otherwise would only notice them between time steps: a
// quadrature level 4 step or table build takes seconds, and the server waits for a cancelled
// job about one (issue 14).
//
// Phases call check() at chunk granularity (an element, a solver iteration), never per
// quadrature point: it costs one relaxed atomic load and, with a deadline, one clock read
// (~20 ns), which beside an element's microseconds of work is not measurable. A fired check
// throws InterruptedError, which unwinds the phase (it leaves nothing half-built behind: see
// LruCache for shared entries) and which run_flow turns into StopReason::Cancelled or TimeLimit.

#include <atomic>
#include <chrono>
#include <optional>
#include <stdexcept>
#include <string>

namespace subflow {

enum class InterruptCause { Cancelled, Deadline };

/// Thrown at an interruption point once the cancel flag is set or the deadline has passed.
/// Not a failure of the computation: the caller asked it to stop.
class InterruptedError : public std::runtime_error {
 public:
  explicit InterruptedError(InterruptCause cause)
      : std::runtime_error(cause == InterruptCause::Cancelled ? "cancelled" : "time limit reached"), cause_(cause) {}
  InterruptCause cause() const { return cause_; }

 private:
  InterruptCause cause_;
};

/// The cancel flag and deadline of one job. Default-constructed: never fires. Cheap to copy;
/// the flag must outlive every copy.
class Interruption {
 public:
  using Clock = std::chrono::steady_clock;
  Interruption() = default;
  Interruption(const std::atomic<bool>* cancel, std::optional<Clock::time_point> deadline)
      : cancel_(cancel), deadline_(deadline) {}

  bool cancelled() const { return cancel_ && cancel_->load(std::memory_order_relaxed); }
  bool expired() const { return deadline_ && Clock::now() > *deadline_; }
  /// The cause if the job should stop now (the cancel flag first), else nothing.
  std::optional<InterruptCause> fired() const {
    if (cancelled()) return InterruptCause::Cancelled;
    if (expired()) return InterruptCause::Deadline;
    return std::nullopt;
  }
  /// \throws InterruptedError if the cancel flag is set or the deadline has passed.
  void check() const {
    if (const auto cause = fired()) throw InterruptedError(*cause);
  }
  /// True if this can ever fire (a flag or a deadline was given).
  bool active() const { return cancel_ || deadline_; }

 private:
  const std::atomic<bool>* cancel_ = nullptr;
  std::optional<Clock::time_point> deadline_;
};

/// Elements of an assembly loop between checks: an element takes microseconds (k = 1) to a
/// millisecond (k = 4), so 16 of them cost far less than the 0.2 s a cancel may wait.
inline constexpr int kElementsPerCheck = 16;

/// Calls check() once every `period` calls of tick(): for loops whose iterations take well
/// under a microsecond each.
class InterruptionTicker {
 public:
  InterruptionTicker(const Interruption& interruption, int period) : interruption_(interruption), period_(period) {}
  void tick() {
    if (++count_ >= period_) {
      count_ = 0;
      interruption_.check();
    }
  }

 private:
  const Interruption& interruption_;
  int period_, count_ = 0;
};

}  // namespace subflow
