#include "api/job_registry.h"

#include <algorithm>
#include <array>
#include <cstdio>
#include <ctime>
#include <utility>

namespace subflow {
namespace {

using nlohmann::json;

constexpr std::array<std::pair<std::string_view, JobState>, 5> kStates{{{"queued", JobState::Queued},
                                                                         {"running", JobState::Running},
                                                                         {"succeeded", JobState::Succeeded},
                                                                         {"failed", JobState::Failed},
                                                                         {"cancelled", JobState::Cancelled}}};

}  // namespace

std::string_view to_string(JobState state) {
  for (const auto& [name, value] : kStates)
    if (value == state) return name;
  return "?";
}

std::optional<JobState> job_state_from_string(std::string_view name) {
  for (const auto& [n, value] : kStates)
    if (n == name) return value;
  return std::nullopt;
}

json metrics_event_json(const StepMetrics& m) {
  json j = {{"step", m.step},
            {"time", m.time},
            {"time_step", m.time_step},
            {"area", m.area},
            {"willmore_energy", m.willmore_energy},
            {"max_abs_mean_curvature", m.max_abs_mean_curvature}};
  if (m.volume) j["volume"] = *m.volume;
  j["max_displacement"] = m.max_displacement;
  j["solver"] = {{"iterations", m.solver_iterations}, {"residual", m.solver_residual}};
  j["seconds"] = {{"assemble", m.seconds_assemble},
                  {"solve", m.seconds_solve},
                  {"regularize", m.seconds_regularize},
                  {"step", m.seconds_step}};
  j["quadrature_level"] = m.quadrature_level;
  return j;
}

std::string format_timestamp(std::chrono::system_clock::time_point t) {
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(t.time_since_epoch()).count();
  const std::time_t seconds = static_cast<std::time_t>(ms / 1000);
  std::tm tm{};
  gmtime_r(&seconds, &tm);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday,
                tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>(ms % 1000));
  return buf;
}

struct JobRegistry::Record {
  std::string id;
  std::shared_ptr<const Job> job;  // dropped once the job is final
  std::string name;
  int max_steps = 0;
  OutputOptions output;
  JobState state = JobState::Queued;
  Clock::time_point created_at, started_at, finished_at;
  bool started = false, finished = false;
  int step = 0;
  std::optional<StepMetrics> last_metrics;
  std::optional<StopReason> stop;
  std::optional<CacheUse> cache;
  std::optional<Problem> error;
  std::vector<StepMetrics> history;
  std::vector<JobEvent> events;  // events[i].id == i + 1
  bool complete = false;         // `done` written
  std::shared_ptr<std::atomic<bool>> cancel = std::make_shared<std::atomic<bool>>(false);
  std::shared_ptr<JobResult> result;
  bool result_gone = false;  // deleted or expired
  std::map<std::uint64_t, std::function<void()>> listeners;
};

JobRegistry::JobRegistry(RegistryLimits limits) : limits_(limits), rng_(std::random_device{}()) {}

std::string JobRegistry::new_id_locked() {
  static constexpr char kHex[] = "0123456789abcdef";
  for (;;) {
    std::uint64_t bits = rng_();
    std::string id;
    for (int i = 0; i < 16; ++i, bits >>= 4) id += kHex[bits & 15];
    if (!jobs_.count(id)) return id;
  }
}

void JobRegistry::append_locked(Record& r, std::string type, std::string data) {
  r.events.push_back({r.events.size() + 1, std::move(type), std::move(data)});
}

void JobRegistry::set_state_locked(Record& r, JobState s) {
  r.state = s;
  const Clock::time_point now = Clock::now();
  if (s == JobState::Running) {
    r.started_at = now;
    r.started = true;
  } else if (is_final(s)) {
    r.finished_at = now;
    r.finished = true;
  }
  append_locked(r, "state", json{{"state", to_string(s)}, {"at", format_timestamp(now)}}.dump());
  if (is_final(s)) {
    append_locked(r, "done", status_locked(r).dump());
    r.complete = true;
    r.job.reset();
  }
}

void JobRegistry::notify(const std::string& id) {
  std::vector<std::function<void()>> listeners;
  {
    std::lock_guard lock(mutex_);
    const auto it = jobs_.find(id);
    if (it != jobs_.end())
      for (const auto& [token, f] : it->second->listeners) listeners.push_back(f);
  }
  changed_.notify_all();
  for (const auto& f : listeners) f();
}

json JobRegistry::status_locked(const Record& r) const {
  auto time_or_null = [](bool set, Clock::time_point t) { return set ? json(format_timestamp(t)) : json(nullptr); };
  const std::string self = "/v1/jobs/" + r.id;
  return {{"id", r.id},
          {"name", r.name},
          {"state", to_string(r.state)},
          {"created_at", format_timestamp(r.created_at)},
          {"started_at", time_or_null(r.started, r.started_at)},
          {"finished_at", time_or_null(r.finished, r.finished_at)},
          {"progress", {{"step", r.step}, {"max_steps", r.max_steps}}},
          {"last_metrics", r.last_metrics ? metrics_event_json(*r.last_metrics) : json(nullptr)},
          {"stop_reason", r.stop ? json(to_string(*r.stop)) : json(nullptr)},
          {"cache", r.cache ? json{{"hit", r.cache->hit}, {"key", r.cache->key}} : json(nullptr)},
          {"error", r.error ? r.error->to_json() : json(nullptr)},
          {"links", {{"self", self}, {"events", self + "/events"}, {"result", self + "/result"}}}};
}

std::optional<std::string> JobRegistry::submit(Job job) {
  std::string id;
  {
    std::lock_guard lock(mutex_);
    if (closed_ || queue_.size() >= limits_.queue_capacity) {
      ++rejected_;
      return std::nullopt;
    }
    id = new_id_locked();
    auto r = std::make_shared<Record>();
    r->id = id;
    r->name = job.name;
    r->max_steps = job.flow.type == FlowType::None ? 0 : job.flow.max_steps;
    r->output = job.output;
    r->job = std::make_shared<const Job>(std::move(job));
    r->created_at = Clock::now();
    append_locked(*r, "state", json{{"state", "queued"}, {"at", format_timestamp(r->created_at)}}.dump());
    jobs_.emplace(id, r);
    order_.push_back(id);
    queue_.push_back(id);
    ++submitted_;
  }
  changed_.notify_all();
  return id;
}

std::optional<json> JobRegistry::status(const std::string& id) const {
  std::lock_guard lock(mutex_);
  const auto it = jobs_.find(id);
  if (it == jobs_.end()) return std::nullopt;
  return status_locked(*it->second);
}

json JobRegistry::list(std::size_t limit, std::optional<JobState> state) const {
  std::lock_guard lock(mutex_);
  json out = json::array();
  for (auto it = order_.rbegin(); it != order_.rend() && out.size() < limit; ++it) {
    const auto found = jobs_.find(*it);
    if (found == jobs_.end()) continue;
    if (state && found->second->state != *state) continue;
    out.push_back(status_locked(*found->second));
  }
  return out;
}

std::optional<std::vector<StepMetrics>> JobRegistry::history(const std::string& id) const {
  std::lock_guard lock(mutex_);
  const auto it = jobs_.find(id);
  if (it == jobs_.end()) return std::nullopt;
  return it->second->history;
}

std::optional<JobState> JobRegistry::cancel(const std::string& id) {
  JobState state;
  {
    std::lock_guard lock(mutex_);
    const auto it = jobs_.find(id);
    if (it == jobs_.end()) return std::nullopt;
    Record& r = *it->second;
    switch (r.state) {
      case JobState::Queued:
        queue_.erase(std::remove(queue_.begin(), queue_.end(), id), queue_.end());
        r.stop = StopReason::Cancelled;
        set_state_locked(r, JobState::Cancelled);
        break;
      case JobState::Running: r.cancel->store(true); break;
      default:
        r.result.reset();
        r.result_gone = true;
        break;
    }
    state = r.state;
  }
  notify(id);
  return state;
}

std::optional<JobState> JobRegistry::wait_final(const std::string& id, std::chrono::milliseconds timeout) const {
  std::unique_lock lock(mutex_);
  std::optional<JobState> state;
  changed_.wait_for(lock, timeout, [&] {
    const auto it = jobs_.find(id);
    state = it == jobs_.end() ? std::nullopt : std::optional<JobState>(it->second->state);
    return !state || is_final(*state);
  });
  return state;
}

ResultLookup JobRegistry::result(const std::string& id) const {
  std::lock_guard lock(mutex_);
  ResultLookup out;
  const auto it = jobs_.find(id);
  if (it == jobs_.end()) return out;
  const Record& r = *it->second;
  out.state = r.state;
  out.output = r.output;
  if (!is_final(r.state)) out.kind = ResultLookup::Kind::NotReady;
  else if (r.result_gone) out.kind = ResultLookup::Kind::Expired;
  else if (!r.result) out.kind = ResultLookup::Kind::NoResult;
  else {
    out.kind = ResultLookup::Kind::Ready;
    out.result = r.result;
  }
  return out;
}

EventBatch JobRegistry::events_after(const std::string& id, std::uint64_t after, std::size_t max_count) const {
  std::lock_guard lock(mutex_);
  EventBatch batch;
  const auto it = jobs_.find(id);
  if (it == jobs_.end()) return batch;
  const Record& r = *it->second;
  batch.found = true;
  const std::size_t first = std::min<std::size_t>(after, r.events.size());
  const std::size_t last = std::min(r.events.size(), first + max_count);
  batch.events.assign(r.events.begin() + static_cast<std::ptrdiff_t>(first), r.events.begin() + static_cast<std::ptrdiff_t>(last));
  batch.complete = r.complete && last == r.events.size();
  return batch;
}

EventBatch JobRegistry::wait_events(const std::string& id, std::uint64_t after, std::chrono::milliseconds timeout,
                                    std::size_t max_count) const {
  {
    std::unique_lock lock(mutex_);
    changed_.wait_for(lock, timeout, [&] {
      const auto it = jobs_.find(id);
      return it == jobs_.end() || it->second->events.size() > after || it->second->complete;
    });
  }
  return events_after(id, after, max_count);
}

std::uint64_t JobRegistry::subscribe(const std::string& id, std::function<void()> f) {
  std::lock_guard lock(mutex_);
  const auto it = jobs_.find(id);
  if (it == jobs_.end()) return 0;
  const std::uint64_t token = next_token_++;
  it->second->listeners.emplace(token, std::move(f));
  return token;
}

void JobRegistry::unsubscribe(const std::string& id, std::uint64_t token) {
  std::function<void()> dropped;  // destroyed after the lock is released
  std::lock_guard lock(mutex_);
  const auto it = jobs_.find(id);
  if (it == jobs_.end()) return;
  const auto l = it->second->listeners.find(token);
  if (l == it->second->listeners.end()) return;
  dropped = std::move(l->second);
  it->second->listeners.erase(l);
}

std::optional<RunTicket> JobRegistry::take_next() {
  RunTicket ticket;
  {
    std::unique_lock lock(mutex_);
    changed_.wait(lock, [&] { return closed_ || !queue_.empty(); });
    if (closed_) return std::nullopt;
    ticket.id = queue_.front();
    queue_.pop_front();
    Record& r = *jobs_.at(ticket.id);
    set_state_locked(r, JobState::Running);
    ticket.job = r.job;
    ticket.cancel = r.cancel;
  }
  notify(ticket.id);
  return ticket;
}

void JobRegistry::on_cache(const std::string& id, const CacheUse& use) {
  std::lock_guard lock(mutex_);
  const auto it = jobs_.find(id);
  if (it != jobs_.end()) it->second->cache = use;
}

void JobRegistry::on_metrics(const std::string& id, const StepMetrics& m) {
  {
    std::lock_guard lock(mutex_);
    const auto it = jobs_.find(id);
    if (it == jobs_.end()) return;
    Record& r = *it->second;
    r.history.push_back(m);
    r.last_metrics = m;
    r.step = m.step;
    append_locked(r, "metrics", metrics_event_json(m).dump());
    if (m.step > 0 && m.seconds_step > 0) {
      for (std::size_t b = 0; b < kStepSecondsBuckets.size(); ++b)
        if (m.seconds_step <= kStepSecondsBuckets[b]) ++step_buckets_[b];
      ++step_count_;
      step_seconds_sum_ += m.seconds_step;
    }
  }
  notify(id);
}

void JobRegistry::finish(const std::string& id, RunOutcome outcome) {
  {
    std::lock_guard lock(mutex_);
    const auto it = jobs_.find(id);
    if (it == jobs_.end() || is_final(it->second->state)) return;
    Record& r = *it->second;
    r.stop = outcome.stop;
    r.error = std::move(outcome.error);
    if (!outcome.history.empty()) r.history = std::move(outcome.history);
    r.result = outcome.state == JobState::Succeeded ? std::move(outcome.result) : nullptr;
    set_state_locked(r, outcome.state);
  }
  notify(id);
}

void JobRegistry::close() {
  std::vector<std::string> cancelled;
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
    for (const std::string& id : queue_) {
      Record& r = *jobs_.at(id);
      r.stop = StopReason::Cancelled;
      r.error = make_problem(503, "shutting-down", "Shutting down", "the server shut down before the job started");
      set_state_locked(r, JobState::Cancelled);
      cancelled.push_back(id);
    }
    queue_.clear();
  }
  changed_.notify_all();
  for (const std::string& id : cancelled) notify(id);
}

bool JobRegistry::closed() const {
  std::lock_guard lock(mutex_);
  return closed_;
}

void JobRegistry::cancel_running() {
  std::lock_guard lock(mutex_);
  for (const auto& [id, r] : jobs_)
    if (r->state == JobState::Running) r->cancel->store(true);
}

std::size_t JobRegistry::sweep(Clock::time_point now) {
  std::vector<std::shared_ptr<JobResult>> dropped;  // released after the lock
  std::vector<std::shared_ptr<Record>> forgotten;
  std::lock_guard lock(mutex_);
  std::size_t finished = 0;
  for (const auto& [id, r] : jobs_) {
    if (!is_final(r->state)) continue;
    ++finished;
    if (r->result && now - r->finished_at >= limits_.result_ttl) {
      dropped.push_back(std::move(r->result));
      r->result_gone = true;
      ++expired_;
    }
  }
  for (auto it = order_.begin(); it != order_.end() && finished > limits_.max_finished_jobs;) {
    const auto found = jobs_.find(*it);
    if (found != jobs_.end() && is_final(found->second->state)) {
      forgotten.push_back(found->second);
      jobs_.erase(found);
      it = order_.erase(it);
      --finished;
    } else {
      ++it;
    }
  }
  return dropped.size();
}

RegistrySnapshot JobRegistry::snapshot() const {
  std::lock_guard lock(mutex_);
  RegistrySnapshot s;
  for (const auto& [name, state] : kStates) s.jobs_by_state[state] = 0;
  for (const auto& [id, r] : jobs_) ++s.jobs_by_state[r->state];
  s.queue_depth = queue_.size();
  s.queue_capacity = limits_.queue_capacity;
  s.running = s.jobs_by_state[JobState::Running];
  s.submitted = submitted_;
  s.rejected = rejected_;
  s.expired = expired_;
  s.step_buckets = step_buckets_;
  s.step_count = step_count_;
  s.step_seconds_sum = step_seconds_sum_;
  return s;
}

std::size_t JobRegistry::running() const {
  std::lock_guard lock(mutex_);
  std::size_t n = 0;
  for (const auto& [id, r] : jobs_) n += r->state == JobState::Running;
  return n;
}

std::size_t JobRegistry::queue_depth() const {
  std::lock_guard lock(mutex_);
  return queue_.size();
}

}  // namespace subflow
