#pragma once
// Rendered results of every job under one byte budget (issue 14: one catenoid fetched at
// level 6 in three formats used to pin 1.1 GB for the result's lifetime). The server owns one
// instance and hands it to the result route (ServiceSettings::render_cache).
//
// Least recently used renderings are dropped first once the kept bytes exceed the limit; a
// rendering larger than the whole limit is returned but not kept. A dropped rendering stays
// alive while a download still holds it, and JobResult hands that same buffer to a request
// for it meanwhile (its weak memo), so eviction never makes two copies.

#include <cstddef>
#include <cstdint>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <tuple>

#include "api/job_result.h"

namespace subflow {

class RenderCache {
 public:
  struct Stats {
    std::uint64_t hits = 0, misses = 0, evictions = 0;
    std::size_t bytes = 0, entries = 0;
  };

  explicit RenderCache(std::size_t byte_limit) : byte_limit_(byte_limit) {}
  RenderCache(const RenderCache&) = delete;
  RenderCache& operator=(const RenderCache&) = delete;

  /// The kept rendering, or null (cheap: no rendering; the caller decides where to render).
  std::shared_ptr<const std::string> find(const JobResult& result, OutputFormat format, SurfaceKind surface, int level);
  /// The rendering, rendered now on the calling thread when it is not kept. \throws as JobResult::render.
  std::shared_ptr<const std::string> get(JobResult& result, OutputFormat format, SurfaceKind surface, int level);

  Stats stats() const;
  std::size_t byte_limit() const { return byte_limit_; }

 private:
  using Key = std::tuple<std::uint64_t, int, int, int>;  // JobResult::serial(), format, surface, level
  struct Entry {
    std::shared_ptr<const std::string> bytes;
    std::list<Key>::iterator lru;
  };
  static Key key_of(const JobResult& result, OutputFormat format, SurfaceKind surface, int level);

  const std::size_t byte_limit_;
  mutable std::mutex mutex_;
  std::map<Key, Entry> entries_;
  std::list<Key> lru_;  // most recently used first
  std::size_t bytes_ = 0;
  std::uint64_t hits_ = 0, misses_ = 0, evictions_ = 0;
};

}  // namespace subflow
