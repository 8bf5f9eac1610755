#pragma once
// The job workers: each takes the next job from the registry's queue and runs it, until the
// registry is closed and empty (JobRegistry::take_next returns nothing).

#include <cstddef>
#include <thread>
#include <vector>

#include "api/job_registry.h"
#include "engine/flow/basis_cache.h"
#include "server/server_config.h"

namespace subflow {

class JobWorkers {
 public:
  JobWorkers(JobRegistry& registry, BasisCache& cache, const ServerConfig& config)
      : registry_(registry), cache_(cache), config_(config) {}
  ~JobWorkers() { join(); }
  JobWorkers(const JobWorkers&) = delete;
  JobWorkers& operator=(const JobWorkers&) = delete;

  void start(std::size_t count);
  /// Waits for every worker (after registry.close(): once the running jobs end).
  void join();

 private:
  void loop(std::size_t index);

  JobRegistry& registry_;
  BasisCache& cache_;
  const ServerConfig& config_;
  std::vector<std::thread> threads_;
};

}  // namespace subflow
