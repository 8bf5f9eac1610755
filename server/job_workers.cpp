#include "server/job_workers.h"

#include <chrono>

#include "api/job_runner.h"
#include "server/logging.h"

namespace subflow {

void JobWorkers::start(std::size_t count) {
  for (std::size_t i = 0; i < count; ++i) threads_.emplace_back([this, i] { loop(i); });
}

void JobWorkers::join() {
  for (auto& t : threads_)
    if (t.joinable()) t.join();
  threads_.clear();
}

void JobWorkers::loop(std::size_t index) {
  using Clock = std::chrono::steady_clock;
  RunSettings settings;
  if (config_.job_time_limit.count() > 0) settings.time_limit = config_.job_time_limit;
  settings.threads = static_cast<int>(config_.job_threads);
  while (auto ticket = registry_.take_next()) {
    const auto start = Clock::now();
    log_event(LogLevel::Info, "job started", {{"job", ticket->id}, {"worker", index}});
    run_job(registry_, *ticket, cache_, settings);
    const auto status = registry_.status(ticket->id).value_or(nlohmann::json::object());
    log_event(LogLevel::Info, "job finished",
              {{"job", ticket->id},
               {"worker", index},
               {"state", status.value("state", "?")},
               {"stop_reason", status.value("stop_reason", nlohmann::json(nullptr))},
               {"steps", status.contains("progress") ? status["progress"]["step"] : nlohmann::json(0)},
               {"seconds", std::chrono::duration<double>(Clock::now() - start).count()}});
  }
}

}  // namespace subflow
