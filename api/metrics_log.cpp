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
    : memory_rows_limit_(std::max<std::size_t>(2, memory_budget / sizeof(MetricsRecord))), directory_(std::move(directory)) {}

MetricsLog::~MetricsLog() {
  if (fd_ < 0) return;
  ::close(fd_);
  ::unlink(file_.c_str());
}

void MetricsLog::append(const StepMetrics& m) {
  std::lock_guard lock(mutex_);
  if (memory_.size() >= memory_rows_limit_) spill_locked(memory_rows_limit_ / 2);
  // Grow by doubling, but never beyond the limit: the allocation is what memory_bytes() reports.
  if (memory_.size() == memory_.capacity())
    memory_.reserve(std::min(memory_rows_limit_, std::max<std::size_t>(16, 2 * memory_.capacity())));
  memory_.push_back(MetricsRecord::from(m));
}

void MetricsLog::spill_locked(std::size_t rows) {
  if (fd_ < 0) std::tie(fd_, file_) = directory_->create_file();
  const char* bytes = reinterpret_cast<const char*>(memory_.data());
  std::size_t left = rows * sizeof(MetricsRecord);
  // The file ends at exactly spilled_ rows (a failed write is retried from there: pwrite, not write).
  off_t at = static_cast<off_t>(spilled_ * sizeof(MetricsRecord));
  while (left > 0) {
    const ssize_t n = ::pwrite(fd_, bytes, left, at);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw_errno("cannot write the metrics spill file " + file_);
    bytes += n;
    at += n;
    left -= static_cast<std::size_t>(n);
  }
  memory_.erase(memory_.begin(), memory_.begin() + static_cast<std::ptrdiff_t>(rows));
  spilled_ += rows;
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
  std::size_t end = 0, spilled = 0;
  {
    std::lock_guard lock(mutex_);
    end = std::min(first + count, spilled_ + memory_.size());
    spilled = spilled_;
  }
  std::size_t i = first;
  // Spilled rows, a chunk at a time and without the lock.
  while (i < std::min(end, spilled)) {
    const std::size_t n = std::min(kReadChunkRows, std::min(end, spilled) - i);
    chunk.resize(n);
    read_file(i, n, chunk.data());
    for (const MetricsRecord& r : chunk) f(r.to_metrics());
    i += n;
  }
  // Rows in memory when we looked may have been spilled since: copy under the lock what is
  // still in memory, read the rest from the file (the file only grows).
  while (i < end) {
    std::size_t in_file_until;
    {
      std::lock_guard lock(mutex_);
      in_file_until = spilled_;
      if (i >= spilled_) {
        const std::size_t from = i - spilled_, n = std::min(kReadChunkRows, end - i);
        chunk.assign(memory_.begin() + static_cast<std::ptrdiff_t>(from),
                     memory_.begin() + static_cast<std::ptrdiff_t>(from + n));
      }
    }
    if (i < in_file_until) {
      const std::size_t n = std::min(kReadChunkRows, std::min(end, in_file_until) - i);
      chunk.resize(n);
      read_file(i, n, chunk.data());
    }
    for (const MetricsRecord& r : chunk) f(r.to_metrics());
    i += chunk.size();
  }
}

std::vector<StepMetrics> MetricsLog::read(std::size_t first, std::size_t count) const {
  std::vector<StepMetrics> rows;
  for_each(first, count, [&](const StepMetrics& m) { rows.push_back(m); });
  return rows;
}

std::size_t MetricsLog::size() const {
  std::lock_guard lock(mutex_);
  return spilled_ + memory_.size();
}

std::size_t MetricsLog::memory_bytes() const {
  std::lock_guard lock(mutex_);
  return memory_.capacity() * sizeof(MetricsRecord);
}

std::size_t MetricsLog::spilled_bytes() const {
  std::lock_guard lock(mutex_);
  return spilled_ * sizeof(MetricsRecord);
}

}  // namespace subflow
