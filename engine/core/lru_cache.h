#pragma once
// A thread-safe, byte-bounded, least-recently-used cache of immutable entries with
// single-flight builds (STYLE.md, OpenSubdiv: "caches are injected, not global"). The server
// owns one instance (the basis cache, keyed by TopologyKey) and hands it to its workers; the
// engine never reaches for a global one.
//
// Entries are built from their key alone, handed out as std::shared_ptr<const Value> and never
// modified afterwards, so any number of threads may read one entry at once without locking.
// `Value` must provide `std::size_t bytes() const`, its memory footprint; the sum over the kept
// entries is held at or below the byte limit. The key's own storage is not counted.
//
// Why one std::mutex is enough: the lock guards only the index (hash map, recency list,
// counters) and is held for O(1) map operations plus the evictions an insertion causes; the
// expensive part, `build`, always runs with the lock released, and reading an entry needs no
// lock at all (immutable value; shared_ptr reference counts are atomic). Contention is
// therefore a few hundred nanoseconds per lookup, against builds of milliseconds to seconds
// and lookups once per job, so finer-grained locking (sharding, reader-writer locks) would buy
// nothing measurable. The lock is never held while running user code: `build` runs unlocked,
// and values dropped by eviction or clear() are released after the lock is.
//
// Semantics:
//  * get_or_build(key, build): a kept entry is returned as a hit (build_seconds 0) and becomes
//    the most recently used. Otherwise the calling thread builds the value outside the lock
//    (a miss, reporting its build time). Single flight: threads asking for a key that is being
//    built wait for that build and receive its result, counted as a hit (never a second build;
//    a waiter whose build failed counts as neither hit nor miss).
//  * If build throws, the exception propagates to the builder and to every thread waiting for
//    that build; nothing is cached, so the next request builds again. As with
//    std::shared_future, the waiters receive the same exception object: catch it by const
//    reference. Except InterruptedError (interruption.h): a build abandoned because its
//    caller's job was cancelled or hit its deadline says nothing about the key, so it reaches
//    the builder alone, and its waiters ask again (one of them builds). Either way no
//    half-built entry is ever kept.
//  * After an insertion, least-recently-used entries are evicted until the total is within the
//    limit; the entry just inserted is never evicted. An entry larger than the whole limit is
//    returned to its caller (and to the threads waiting for it) but not kept, and it evicts
//    nothing: a later request builds it again.
//  * Evicted entries stay alive as long as someone holds their shared_ptr.
//  * clear() drops every kept entry (not counted as evictions); builds in flight complete
//    normally and insert their result. Counters are lifetime totals and are not reset.
//  * `build` must not call get_or_build for the same key on the same cache (it would wait for
//    itself).

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <future>
#include <list>
#include <memory>
#include <mutex>
#include <unordered_map>
#include <utility>
#include <vector>

#include "engine/core/interruption.h"

namespace subflow {

template <class Key, class Value, class Hash = std::hash<Key>>
class LruCache {
 public:
  struct Lookup {
    std::shared_ptr<const Value> value;
    bool hit = false;            // served from the cache or from another thread's build
    double build_seconds = 0.0;  // time this call spent building (0 on a hit)
  };

  struct Stats {
    std::uint64_t hits = 0;       // lookups served without building, including waits
    std::uint64_t misses = 0;     // lookups that built (successfully or not)
    std::uint64_t evictions = 0;  // entries dropped to respect the byte limit
    std::size_t bytes = 0;        // sum of bytes() over the kept entries
    std::size_t entries = 0;      // kept entries
    double build_seconds = 0.0;   // total time spent in successful builds
  };

  explicit LruCache(std::size_t byte_limit) : byte_limit_(byte_limit) {}

  LruCache(const LruCache&) = delete;
  LruCache& operator=(const LruCache&) = delete;

  /// Returns the entry for `key`, building it with `build` if it is neither kept nor being
  /// built by another thread. Rethrows whatever `build` throws (see the header comment).
  Lookup get_or_build(const Key& key, const std::function<Value()>& build) {
    std::unique_lock lock(mutex_);
    auto it = slots_.find(key);
    if (it != slots_.end()) {
      Slot& slot = it->second;
      if (slot.value) {
        lru_.splice(lru_.begin(), lru_, slot.lru);
        ++hits_;
        return {slot.value, true, 0.0};
      }
      // Being built by another thread: wait for it without holding the lock.
      std::shared_future<std::shared_ptr<const Value>> pending = slot.pending;
      lock.unlock();
      std::shared_ptr<const Value> value;
      try {
        value = pending.get();  // rethrows the builder's exception
      } catch (const InterruptedError&) {
        // The builder's own job was cancelled or ran out of time: nothing wrong with the key,
        // and this caller still wants it. Ask again (the builder has erased its slot, so
        // this thread or another waiter builds it afresh).
        return get_or_build(key, build);
      }
      lock.lock();
      ++hits_;
      return {std::move(value), true, 0.0};
    }

    // Miss: register the build so that concurrent requests wait for it.
    std::promise<std::shared_ptr<const Value>> promise;
    it = slots_.emplace(key, Slot{}).first;
    it->second.pending = promise.get_future().share();
    ++misses_;
    lock.unlock();

    const auto start = std::chrono::steady_clock::now();
    std::shared_ptr<const Value> value;
    std::size_t bytes = 0;
    try {
      value = std::make_shared<const Value>(build());
      bytes = value->bytes();
    } catch (...) {
      lock.lock();
      slots_.erase(key);
      lock.unlock();
      promise.set_exception(std::current_exception());
      throw;
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    // Entries evicted here are destroyed after the lock is released (if nobody holds them).
    std::vector<std::shared_ptr<const Value>> evicted;
    lock.lock();
    build_seconds_ += seconds;
    // The slot is still ours: only the builder erases an unfinished slot, and clear() keeps them.
    it = slots_.find(key);
    if (bytes > byte_limit_) {
      slots_.erase(it);  // oversize: returned but not kept
    } else {
      Slot& slot = it->second;
      slot.value = value;
      slot.bytes = bytes;
      slot.pending = {};
      lru_.push_front(&it->first);
      slot.lru = lru_.begin();
      bytes_ += bytes;
      while (bytes_ > byte_limit_ && lru_.size() > 1) evicted.push_back(evict_oldest());
    }
    lock.unlock();
    promise.set_value(value);
    return {std::move(value), false, seconds};
  }

  Stats stats() const {
    std::lock_guard lock(mutex_);
    return {hits_, misses_, evictions_, bytes_, lru_.size(), build_seconds_};
  }

  /// Drops every kept entry; handed-out entries stay alive through their holders.
  void clear() {
    std::vector<std::shared_ptr<const Value>> dropped;
    std::lock_guard lock(mutex_);
    dropped.reserve(lru_.size());
    for (auto it = slots_.begin(); it != slots_.end();) {
      if (it->second.value) {
        dropped.push_back(std::move(it->second.value));
        it = slots_.erase(it);
      } else {
        ++it;  // a build in flight: its builder finishes and inserts it
      }
    }
    lru_.clear();
    bytes_ = 0;
    // `dropped` is destroyed after the lock guard (declared before it).
  }

  std::size_t byte_limit() const { return byte_limit_; }

 private:
  struct Slot {
    std::shared_ptr<const Value> value;                         // null while being built
    std::shared_future<std::shared_ptr<const Value>> pending;  // valid while being built
    std::size_t bytes = 0;
    typename std::list<const Key*>::iterator lru{};  // position in lru_ once kept
  };

  // Removes the least recently used entry and returns its value (to be released unlocked).
  std::shared_ptr<const Value> evict_oldest() {
    const Key* key = lru_.back();
    lru_.pop_back();
    auto it = slots_.find(*key);
    std::shared_ptr<const Value> value = std::move(it->second.value);
    bytes_ -= it->second.bytes;
    slots_.erase(it);
    ++evictions_;
    return value;
  }

  const std::size_t byte_limit_;
  mutable std::mutex mutex_;
  // Keys are stored once, in the map; the recency list points at them (element references of
  // an unordered_map stay valid across rehashing).
  std::unordered_map<Key, Slot, Hash> slots_;
  std::list<const Key*> lru_;  // kept entries, most recently used first
  std::uint64_t hits_ = 0, misses_ = 0, evictions_ = 0;
  std::size_t bytes_ = 0;
  double build_seconds_ = 0.0;
};

}  // namespace subflow
