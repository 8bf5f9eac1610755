#include "api/metrics_log.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <system_error>
#include <tuple>
#include <type_traits>

namespace subflow {
namespace {

static_assert(std::is_trivially_copyable_v<MetricsRecord>, "rows are written and read as raw bytes");
static_assert(sizeof(MetricsRecord) == 112, "12 doubles and 4 32-bit fields, no padding");

/// Rows read from the file per pread in for_each (448 KiB): few system calls, little memory.
constexpr std::size_t kReadChunkRows = 4096;
/// Rows of one memory chunk at most (56 KiB: below glibc's mmap threshold, so a chunk freed by
/// a spill is reused by the next one instead of being mapped and unmapped).
constexpr std::size_t kMaxChunkRows = 512;

/// Memory rows a budget allows, at least 2.
std::size_t budget_rows(std::size_t budget) { return std::max<std::size_t>(2, budget / sizeof(MetricsRecord)); }

[[noreturn]] void throw_errno(const std::string& what) { throw std::system_error(errno, std::generic_category(), what); }

}  // namespace

MetricsRecord MetricsRecord::from(const StepMetrics& m) {
  return {m.time,
          m.time_step,
          m.area,
          m.willmore_energy,
          m.max_abs_mean_curvature,
          m.volume.value_or(0.0),
          m.max_displacement,
          m.solver_residual,
          m.seconds_assemble,
          m.seconds_solve,
          m.seconds_regularize,
          m.seconds_step,
          m.step,
          m.solver_iterations,
          m.quadrature_level,
          m.volume ? kHasVolume : 0u};
}

StepMetrics MetricsRecord::to_metrics() const {
  StepMetrics m;
  m.step = step;
  m.time = time;
  m.time_step = time_step;
  m.area = area;
  m.willmore_energy = willmore_energy;
  m.max_abs_mean_curvature = max_abs_mean_curvature;
  if (flags & kHasVolume) m.volume = volume;
  m.max_displacement = max_displacement;
  m.solver_iterations = solver_iterations;
  m.solver_residual = solver_residual;
  m.seconds_assemble = seconds_assemble;
  m.seconds_solve = seconds_solve;
  m.seconds_regularize = seconds_regularize;
  m.seconds_step = seconds_step;
  m.quadrature_level = quadrature_level;
  return m;
}

// --- SpillDirectory ------------------------------------------------------------------------

SpillDirectory::SpillDirectory(std::string path) : path_(std::move(path)) {}

SpillDirectory::~SpillDirectory() {
  if (!made_) return;
  std::error_code ignored;  // a destructor must not throw; leftovers are in a private temp dir
  std::filesystem::remove_all(path_, ignored);
}

std::string SpillDirectory::path() const {
  std::lock_guard lock(mutex_);
  return path_;
}

std::pair<int, std::string> SpillDirectory::create_file() {
  std::string dir;
  {
    std::lock_guard lock(mutex_);
    if (path_.empty()) {
      const char* tmp = std::getenv("TMPDIR");
      std::string pattern = std::string(tmp && *tmp ? tmp : "/tmp") + "/subflow-metrics-XXXXXX";
      if (!mkdtemp(pattern.data())) throw_errno("cannot make a metrics spill directory from " + pattern);
      path_ = pattern;
      made_ = true;
    } else if (!made_) {
      std::error_code ec;
      std::filesystem::create_directories(path_, ec);  // an existing directory is fine
    }
    dir = path_;
  }
  std::string name = dir + "/metrics-XXXXXX";
  const int fd = mkstemp(name.data());
  if (fd < 0) throw_errno("cannot make a metrics spill file in " + dir);
  return {fd, name};
}

// --- MetricsLog ----------------------------------------------------------------------------

MetricsLog::MetricsLog(std::size_t memory_budget, std::shared_ptr<SpillDirectory> directory)
    : chunk_rows_(std::clamp<std::size_t>(budget_rows(memory_budget) / 2, 1, kMaxChunkRows)),
      max_chunks_(budget_rows(memory_budget) / chunk_rows_),
      directory_(std::move(directory)) {}

MetricsLog::~MetricsLog() {
  if (fd_ < 0) return;
  ::close(fd_);
  ::unlink(file_.c_str());
}

void MetricsLog::append(const StepMetrics& m) {
  std::lock_guard lock(mutex_);
  if (chunks_.empty() || chunks_.back().size() == chunk_rows_) {
    // The last chunk is full (or there is none): a new one, after a spill if at the limit.
    if (chunks_.size() == max_chunks_) spill_locked(std::max<std::size_t>(1, max_chunks_ / 2));
    chunks_.emplace_back().reserve(std::min<std::size_t>(16, chunk_rows_));
  }
  Chunk& last = chunks_.back();
  if (last.size() == last.capacity()) last.reserve(std::min(chunk_rows_, 2 * last.capacity()));
  last.push_back(MetricsRecord::from(m));
  ++size_;
}

void MetricsLog::spill_locked(std::size_t chunks) {
  if (fd_ < 0) std::tie(fd_, file_) = directory_->create_file();
  // The file ends at exactly spilled_ rows (a failed write is retried from there: pwrite, not write).
  off_t at = static_cast<off_t>(spilled_ * sizeof(MetricsRecord));
  for (std::size_t c = 0; c < chunks; ++c) {
    const char* bytes = reinterpret_cast<const char*>(chunks_[c].data());
    std::size_t left = chunks_[c].size() * sizeof(MetricsRecord);
    while (left > 0) {
      const ssize_t n = ::pwrite(fd_, bytes, left, at);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) throw_errno("cannot write the metrics spill file " + file_);
      bytes += n;
      at += n;
      left -= static_cast<std::size_t>(n);
    }
  }
  for (std::size_t c = 0; c < chunks; ++c) spilled_ += chunks_[c].size();
  chunks_.erase(chunks_.begin(), chunks_.begin() + static_cast<std::ptrdiff_t>(chunks));
}

void MetricsLog::release_memory() {
  std::lock_guard lock(mutex_);
  if (fd_ >= 0 && !chunks_.empty()) spill_locked(chunks_.size());
}

void MetricsLog::copy_memory_locked(std::size_t first, std::size_t count, MetricsRecord* out) const {
  for (std::size_t i = first - spilled_, end = i + count; i < end;) {
    const MetricsRecord* chunk = chunks_[i / chunk_rows_].data();
    const std::size_t slot = i % chunk_rows_, n = std::min(chunk_rows_ - slot, end - i);
    std::copy(chunk + slot, chunk + slot + n, out);
    out += n;
    i += n;
  }
}

void MetricsLog::read_file(std::size_t first, std::size_t count, MetricsRecord* out) const {
  // fd_ is set before spilled_ ever grows and closed only by the destructor, so it is stable
  // for the rows [0, spilled_) a reader saw under the lock.
  char* bytes = reinterpret_cast<char*>(out);
  std::size_t left = count * sizeof(MetricsRecord);
  off_t at = static_cast<off_t>(first * sizeof(MetricsRecord));
  while (left > 0) {
    const ssize_t n = ::pread(fd_, bytes, left, at);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw_errno("cannot read the metrics spill file " + file_);
    if (n == 0) throw std::system_error(std::make_error_code(std::errc::io_error), "the metrics spill file " + file_ + " is short");
    bytes += n;
    at += n;
    left -= static_cast<std::size_t>(n);
  }
}

void MetricsLog::for_each(std::size_t first, std::size_t count, const std::function<void(const StepMetrics&)>& f) const {
  std::vector<MetricsRecord> chunk;
  std::size_t end = 0;
  {
    std::lock_guard lock(mutex_);
    end = first + std::min(count, size_ - std::min(first, size_));
  }
  // A piece at a time: rows still in memory are copied under the lock, rows in the file are
  // read without it. Rows seen in memory may be spilled before the next piece; the file only
  // grows and never changes, so either source gives the same row.
  for (std::size_t i = first; i < end; i += chunk.size()) {
    const std::size_t n = std::min(kReadChunkRows, end - i);
    std::size_t in_file = 0;
    {
      std::lock_guard lock(mutex_);
      if (i >= spilled_) {
        chunk.resize(n);
        copy_memory_locked(i, n, chunk.data());
      } else {
        in_file = std::min(n, spilled_ - i);
      }
    }
    if (in_file > 0) {
      chunk.resize(in_file);
      read_file(i, in_file, chunk.data());
    }
    for (const MetricsRecord& r : chunk) f(r.to_metrics());
  }
}

std::vector<StepMetrics> MetricsLog::read(std::size_t first, std::size_t count) const {
  std::vector<StepMetrics> rows;
  for_each(first, count, [&](const StepMetrics& m) { rows.push_back(m); });
  return rows;
}

std::size_t MetricsLog::size() const {
  std::lock_guard lock(mutex_);
  return size_;
}

std::size_t MetricsLog::memory_bytes() const {
  std::lock_guard lock(mutex_);
  std::size_t rows = 0;
  for (const Chunk& c : chunks_) rows += c.capacity();
  return rows * sizeof(MetricsRecord);
}

std::size_t MetricsLog::spilled_bytes() const {
  std::lock_guard lock(mutex_);
  return spilled_ * sizeof(MetricsRecord);
}

}  // namespace subflow
