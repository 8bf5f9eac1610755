#include "api/render_cache.h"

#include <vector>

namespace subflow {

RenderCache::Key RenderCache::key_of(const JobResult& result, OutputFormat format, SurfaceKind surface, int level) {
  if (surface == SurfaceKind::Control) level = 0;  // the control mesh has no level
  return {result.serial(), static_cast<int>(format), static_cast<int>(surface), level};
}

std::shared_ptr<const std::string> RenderCache::find(const JobResult& result, OutputFormat format, SurfaceKind surface,
                                                     int level) {
  std::lock_guard lock(mutex_);
  const auto it = entries_.find(key_of(result, format, surface, level));
  if (it == entries_.end()) return nullptr;
  lru_.splice(lru_.begin(), lru_, it->second.lru);
  ++hits_;
  return it->second.bytes;
}

std::shared_ptr<const std::string> RenderCache::get(JobResult& result, OutputFormat format, SurfaceKind surface, int level) {
  if (auto hit = find(result, format, surface, level)) return hit;
  // Rendered unlocked: other renderings are served meanwhile; two requests for this one meet
  // in JobResult::render, which builds it once.
  auto bytes = result.render(format, surface, level);
  const Key key = key_of(result, format, surface, level);
  std::vector<std::shared_ptr<const std::string>> dropped;  // released after the lock
  std::lock_guard lock(mutex_);
  ++misses_;
  if (bytes->size() > byte_limit_ || entries_.count(key)) return bytes;
  lru_.push_front(key);
  entries_.emplace(key, Entry{bytes, lru_.begin()});
  bytes_ += bytes->size();
  while (bytes_ > byte_limit_ && lru_.size() > 1) {
    const auto it = entries_.find(lru_.back());
    bytes_ -= it->second.bytes->size();
    dropped.push_back(std::move(it->second.bytes));
    entries_.erase(it);
    lru_.pop_back();
    ++evictions_;
  }
  return bytes;
}

RenderCache::Stats RenderCache::stats() const {
  std::lock_guard lock(mutex_);
  return {hits_, misses_, evictions_, bytes_, entries_.size()};
}

}  // namespace subflow
