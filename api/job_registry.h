#pragma once
// The service's jobs (API.md "Job status", "Live progress", "Result", "Cancel / delete"):
// their states, progress, metrics history, per-job event log for Server-Sent Events, results
// with a time-to-live, and the bounded FIFO queue the workers take jobs from.
//
// Thread-safe, HTTP-agnostic and thread-free: request handlers, SSE sessions and workers (all
// in server/) call in from their own threads. One mutex guards every record; it is held for
// bookkeeping only, never while running the engine, rendering results or touching a spill file,
// and subscriber notifications run after it is released. A worker only appends to a job's log;
// each SSE subscriber pulls from it at its own pace (events_after), so a slow client never
// blocks a worker and costs no memory beyond the log itself.
//
// Memory is bounded: a job's metrics rows live in a MetricsLog (api/metrics_log.h; its own lock,
// taken after the registry's, never the other way round) that keeps at most
// job_metrics_memory_bytes of them in memory and spills the rest to a file; the log holds only
// the state/done texts, and a `metrics` event's text is made from its row when read. When a job
// finishes, a history that has spilled goes wholly to its file. Finished records are forgotten,
// oldest first, beyond finished_jobs_bytes (their memory) or finished_jobs_spill_bytes (their
// spill files); the byte counts are running totals, updated as records finish or lose their
// result. Renderings are not counted: the server's RenderCache bounds them by its own budget.

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "api/job.h"
#include "api/job_result.h"
#include "api/metrics_log.h"
#include "api/problem.h"
#include "engine/flow/basis_cache.h"
#include "engine/flow/flow_run.h"

namespace subflow {

enum class JobState { Queued, Running, Succeeded, Failed, Cancelled };
std::string_view to_string(JobState state);
std::optional<JobState> job_state_from_string(std::string_view name);
inline bool is_final(JobState s) { return s == JobState::Succeeded || s == JobState::Failed || s == JobState::Cancelled; }

/// The `metrics` event's data (API.md "Live progress"): {step, time, time_step, area,
/// willmore_energy, max_abs_mean_curvature, volume (closed surfaces only), max_displacement,
/// solver: {iterations, residual}, seconds: {assemble, solve, regularize, step},
/// quadrature_level} (the keys of the --metrics CSV header).
nlohmann::json metrics_event_json(const StepMetrics& m);

/// RFC 3339 UTC time with milliseconds: "2024-05-01T12:00:00.123Z".
std::string format_timestamp(std::chrono::system_clock::time_point t);

/// One entry of a job's event log. `data` is the JSON text of the SSE `data:` line.
struct JobEvent {
  std::uint64_t id = 0;  // 1, 2, 3, ... per job
  std::string type;      // "state" | "metrics" | "done"
  std::string data;
};

/// What events_after() found.
struct EventBatch {
  bool found = false;          // the job exists
  std::vector<JobEvent> events;
  bool complete = false;       // the log is closed (`done` written) and `events` reaches its end
};

/// Upper bounds of the iteration-duration histogram (seconds); +Inf is implicit.
inline constexpr std::array<double, 12> kStepSecondsBuckets{0.001, 0.0025, 0.005, 0.01, 0.025, 0.05,
                                                            0.1,   0.25,   0.5,   1.0,  2.5,   10.0};

/// Counters for /metrics (api/routes.cpp renders them in Prometheus text).
struct RegistrySnapshot {
  std::map<JobState, std::size_t> jobs_by_state;  // every state present, possibly 0
  std::size_t queue_depth = 0, queue_capacity = 0, running = 0;
  std::uint64_t submitted = 0, rejected = 0, expired = 0, forgotten = 0;
  std::size_t finished_bytes = 0, finished_spill_bytes = 0;  // what the finished records hold
  std::array<std::uint64_t, kStepSecondsBuckets.size()> step_buckets{};  // cumulative counts
  std::uint64_t step_count = 0;
  double step_seconds_sum = 0;
};

struct RegistryLimits {
  std::size_t queue_capacity = 16;                    // queued jobs beyond the running ones
  std::chrono::seconds result_ttl{3600};              // results dropped this long after finishing
  /// Memory of the finished records kept (status, event texts, metrics rows in memory, result
  /// surface); the oldest finished records are forgotten beyond it.
  std::size_t finished_jobs_bytes = std::size_t{512} << 20;
  /// Bytes of the finished records' metrics spill files; the oldest are forgotten beyond it.
  std::size_t finished_jobs_spill_bytes = std::size_t{1} << 30;
  /// Metrics rows of one job kept in memory (MetricsRecord, 112 bytes each); older rows spill.
  std::size_t job_metrics_memory_bytes = std::size_t{4} << 20;
  /// Where metrics spill files go; empty: a private mkdtemp directory under $TMPDIR, removed
  /// with the registry. Should be on disk, not tmpfs (there a spill file is memory again).
  std::string spill_directory;

  RegistryLimits() = default;
  RegistryLimits(std::size_t queue, std::chrono::seconds ttl) : queue_capacity(queue), result_ttl(ttl) {}
  /// The former {queue_capacity, result_ttl, max_finished_jobs}: finished records are bounded
  /// by bytes now, so the count is ignored (kept so that older callers build and keep working).
  [[deprecated("max_finished_jobs is gone: finished records are bounded by finished_jobs_bytes")]]
  RegistryLimits(std::size_t queue, std::chrono::seconds ttl, std::size_t /*max_finished_jobs*/)
      : RegistryLimits(queue, ttl) {}
};

/// What a worker gets from take_next(): the job to run, its cancel flag and id.
struct RunTicket {
  std::string id;
  std::shared_ptr<const Job> job;
  std::shared_ptr<const std::atomic<bool>> cancel;
};

/// How a run ended (JobRegistry::finish).
struct RunOutcome {
  JobState state = JobState::Succeeded;      // Succeeded, Failed or Cancelled
  std::optional<StopReason> stop;            // absent when the run failed before the flow
  std::string message;
  std::optional<Problem> error;              // for Failed
  std::shared_ptr<JobResult> result;         // for Succeeded
  std::size_t result_bytes = 0;              // memory of `result` (counted in finished_jobs_bytes)
};

/// A job's metrics rows, read without the registry's lock: rows [0, rows) of `log` have events.
struct MetricsView {
  std::shared_ptr<const MetricsLog> log;
  std::size_t rows = 0;
};

/// What result() found.
struct ResultLookup {
  enum class Kind { NotFound, NotReady, NoResult, Expired, Ready } kind = Kind::NotFound;
  JobState state = JobState::Queued;
  std::shared_ptr<JobResult> result;
  OutputOptions output;  // the job's defaults
};

class JobRegistry {
 public:
  using Clock = std::chrono::system_clock;
  explicit JobRegistry(RegistryLimits limits = {});
  JobRegistry(const JobRegistry&) = delete;
  JobRegistry& operator=(const JobRegistry&) = delete;

  // --- Clients ---------------------------------------------------------------------------

  /// Queues a job for `owner` (an opaque identity of the caller, "" without API keys) and
  /// returns its id (api/random_id.h), or nullopt when the queue is full or closed (nothing
  /// queued is touched). Logs `state: queued`.
  std::optional<std::string> submit(Job job, std::string owner = {});
  /// The owner given at submit, or nullopt for an unknown id.
  std::optional<std::string> owner(const std::string& id) const;
  /// The status resource (API.md "Job status"), or nullopt for an unknown id.
  std::optional<nlohmann::json> status(const std::string& id) const;
  /// Status resources, newest first, at most `limit`, only `state` and only `owner`'s if given.
  nlohmann::json list(std::size_t limit, std::optional<JobState> state,
                      const std::optional<std::string>& owner = std::nullopt) const;
  /// The metrics history (step 0, iterations, and after the run the final row), or nullopt.
  /// A copy of every row: for long histories read metrics() piecewise instead.
  std::optional<std::vector<StepMetrics>> history(const std::string& id) const;
  /// The metrics rows to read without the registry's lock (MetricsLog::for_each), or nullopt.
  std::optional<MetricsView> metrics(const std::string& id) const;
  /// Cancel / delete (API.md): a queued job is removed from the queue and cancelled; a running
  /// job's cancel flag is set (the worker stops at the next iteration boundary); a finished
  /// job's result is deleted. Returns the state after the call, nullopt for an unknown id.
  std::optional<JobState> cancel(const std::string& id);
  /// Blocks until the job is in a final state or `timeout` passes; returns its state then.
  std::optional<JobState> wait_final(const std::string& id, std::chrono::milliseconds timeout) const;
  ResultLookup result(const std::string& id) const;

  /// Events with id > after (at most max_count), oldest first. `metrics` events' texts are made
  /// from their rows here; a spill file that cannot be read ends the batch as if the job were gone.
  EventBatch events_after(const std::string& id, std::uint64_t after, std::size_t max_count = 512) const;
  /// Blocks until an event with id > after exists, the log is complete, or timeout.
  EventBatch wait_events(const std::string& id, std::uint64_t after, std::chrono::milliseconds timeout,
                         std::size_t max_count = 512) const;
  /// Calls `notify` (from the appending thread, after the lock is released) whenever the job's
  /// log grows. Returns a token for unsubscribe, 0 for an unknown id. `notify` must be cheap
  /// and must not call back into the registry synchronously (post it elsewhere).
  std::uint64_t subscribe(const std::string& id, std::function<void()> notify);
  void unsubscribe(const std::string& id, std::uint64_t token);

  // --- Workers ---------------------------------------------------------------------------

  /// Blocks until a job is queued (then marks it running, logs `state: running` and returns
  /// it) or the queue is closed (nullopt).
  std::optional<RunTicket> take_next();
  /// The run's cache use (status `cache`), as soon as the flow has its topology.
  void on_cache(const std::string& id, const CacheUse& use);
  /// One metrics row: history, last_metrics, progress, the step-time histogram, a `metrics` event.
  /// Ignored once the job is final. Throws std::system_error when the row cannot be spilled
  /// (the run then fails; nothing is lost or kept beyond the budget).
  void on_metrics(const std::string& id, const StepMetrics& m);
  /// Final state, `state` and `done` events; the log is complete afterwards. The record now
  /// counts against the finished budgets: older finished records beyond them are forgotten.
  void finish(const std::string& id, RunOutcome outcome);

  // --- Server ----------------------------------------------------------------------------

  /// Stops take_next() for good and cancels every queued job ("the server is shutting down").
  void close();
  bool closed() const;
  /// Sets the cancel flag of every running job.
  void cancel_running();
  /// Drops results older than the TTL (410 afterwards) and
  /// forgets the oldest finished jobs (by submission) beyond the byte budgets, never the one
  /// that finished last (finish() does the same as each job ends). Returns the number of results dropped.
  std::size_t sweep(Clock::time_point now = Clock::now());
  RegistrySnapshot snapshot() const;
  std::size_t running() const;
  std::size_t queue_depth() const;
  const RegistryLimits& limits() const { return limits_; }

 private:
  struct Record;
  nlohmann::json status_locked(const Record& r) const;
  void append_locked(Record& r, std::string type, std::string data);
  void set_state_locked(Record& r, JobState s);
  void notify(const std::string& id);
  std::string new_id_locked();
  /// Adds a record that became final to the finished totals.
  void count_finished_locked(Record& r);
  /// Changes a finished record's counted bytes by `delta` (its result dropped).
  void recount_locked(Record& r, std::ptrdiff_t delta);
  /// Uncounts the result's bytes before it is dropped.
  void drop_result_locked(Record& r);
  /// Forgets the oldest finished records while a budget is exceeded, never `keep`; they are
  /// moved to `forgotten` so that they are destroyed (files removed) after the lock is released.
  void evict_locked(const Record* keep, std::vector<std::shared_ptr<Record>>& forgotten);

  const RegistryLimits limits_;
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;   // any log append, state change, queue change
  std::map<std::string, std::shared_ptr<Record>> jobs_;
  std::deque<std::string> order_;             // ids, oldest first (for list and eviction)
  std::deque<std::string> queue_;             // queued ids, FIFO
  bool closed_ = false;
  std::uint64_t submitted_ = 0, rejected_ = 0, expired_ = 0, forgotten_ = 0, next_token_ = 1;
  std::size_t finished_bytes_ = 0, finished_spill_bytes_ = 0;  // running totals of final records
  const std::shared_ptr<SpillDirectory> spill_directory_;
  std::array<std::uint64_t, kStepSecondsBuckets.size()> step_buckets_{};
  std::uint64_t step_count_ = 0;
  double step_seconds_sum_ = 0;
};

}  // namespace subflow
