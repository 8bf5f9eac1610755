#pragma once
// One job's metrics history (API.md "Live progress" `metrics` events, GET /v1/jobs/{id}/metrics)
// with bounded memory: rows are fixed binary records, the newest kept in memory up to a byte
// budget, older ones spilled to an append-only file, so a run of millions of steps costs a few
// MiB of memory and its whole history stays readable (CSV, JSON, SSE resume).
//
// Thread-safe: one appender (the job's worker) and any number of readers. Rows never change once
// appended, and the spilled prefix of the file never changes once written, so readers copy the
// memory rows they need under the log's own lock and read the file without it.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "engine/flow/flow_run.h"

namespace subflow {

/// A StepMetrics as a fixed 112-byte record: the in-memory and the on-disk form of a row (the
/// file is private to this process, so native byte order and layout).
struct MetricsRecord {
  double time, time_step, area, willmore_energy, max_abs_mean_curvature, volume, max_displacement, solver_residual;
  double seconds_assemble, seconds_solve, seconds_regularize, seconds_step;
  std::int32_t step, solver_iterations, quadrature_level;
  std::uint32_t flags;  // kHasVolume: `volume` is set (closed surfaces)

  static constexpr std::uint32_t kHasVolume = 1;
  static MetricsRecord from(const StepMetrics& m);
  StepMetrics to_metrics() const;
};

/// \brief Where spill files go. With a path: that directory (made if missing, kept afterwards).
/// Without: a private directory (mkdtemp, mode 0700) under $TMPDIR or /tmp, made on first use
/// and removed with this object. Thread-safe.
class SpillDirectory {
 public:
  explicit SpillDirectory(std::string path = {});
  ~SpillDirectory();
  SpillDirectory(const SpillDirectory&) = delete;
  SpillDirectory& operator=(const SpillDirectory&) = delete;

  /// A new empty file (mkstemp, mode 0600): its descriptor and path. Throws std::system_error.
  std::pair<int, std::string> create_file();
  /// The directory, once made (empty before the first create_file of a private directory).
  std::string path() const;

 private:
  mutable std::mutex mutex_;
  std::string path_;
  bool made_ = false;  // we made it, so we remove it
};

/// \brief The rows of one job: memory up to a budget, the rest in a spill file (removed with the log).
class MetricsLog {
 public:
  /// `memory_budget`: bytes of rows kept in memory (at least two rows are); the spill file is
  /// made in `directory` when the budget is first exceeded.
  MetricsLog(std::size_t memory_budget, std::shared_ptr<SpillDirectory> directory);
  ~MetricsLog();
  MetricsLog(const MetricsLog&) = delete;
  MetricsLog& operator=(const MetricsLog&) = delete;

  /// Appends a row. When the memory rows fill the budget, the older half is written to the
  /// spill file first (in whole chunks, so memory never grows by copying). Throws std::system_error when the file cannot be made or written (the
  /// row is then not appended): a run must fail rather than lose rows or outgrow the budget.
  void append(const StepMetrics& m);
  /// When the log has spilled already (a long history), writes the rows still in memory to the
  /// file too and frees their memory: what a finished job calls, so that its record costs
  /// (almost) no memory for metrics. A short history stays in memory, without a file. Appending
  /// afterwards works as before. Throws as append() (the rows then stay in memory).
  void release_memory();
  /// Rows [first, first + count) clipped to the rows appended, oldest first. Throws
  /// std::system_error if the spill file cannot be read.
  std::vector<StepMetrics> read(std::size_t first, std::size_t count) const;
  /// Calls `f` on rows [first, first + count) in order, reading the file in pieces, so even a
  /// long history is never copied whole. Throws as read().
  void for_each(std::size_t first, std::size_t count, const std::function<void(const StepMetrics&)>& f) const;

  std::size_t size() const;
  /// Heap bytes of the rows held in memory (allocated capacity): at most the budget.
  std::size_t memory_bytes() const;
  /// Bytes written to the spill file.
  std::size_t spilled_bytes() const;
  /// Rows the memory holds at most (within the budget, at least 2).
  std::size_t memory_rows_limit() const { return chunk_rows_ * max_chunks_; }

 private:
  using Chunk = std::vector<MetricsRecord>;
  /// Writes the oldest `chunks` chunks (each full but possibly the last) to the file and frees them.
  void spill_locked(std::size_t chunks);
  void copy_memory_locked(std::size_t first, std::size_t count, MetricsRecord* out) const;
  void read_file(std::size_t first, std::size_t count, MetricsRecord* out) const;

  // Memory rows live in chunks of chunk_rows_ (at most 512 rows, 56 KiB): growing allocates a
  // chunk, never a copy of everything, so the process holds about what memory_bytes() says.
  // Only the last chunk fills up, by doubling from 16 rows, so a short history stays small.
  const std::size_t chunk_rows_, max_chunks_;
  const std::shared_ptr<SpillDirectory> directory_;
  mutable std::mutex mutex_;
  std::deque<Chunk> chunks_;  // rows [spilled_, size_), chunk_rows_ a chunk but the last
  std::size_t spilled_ = 0;   // rows in the file, which are rows [0, spilled_)
  std::size_t size_ = 0;
  int fd_ = -1;
  std::string file_;
};

}  // namespace subflow
