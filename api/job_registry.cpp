#include "api/job_registry.h"

#include <algorithm>
#include <array>
#include <cstdio>
#include <ctime>
#include <system_error>
#include <utility>

#include "api/random_id.h"

namespace subflow {
namespace {

using nlohmann::json;

constexpr std::array<std::pair<std::string_view, JobState>, 5> kStates{{{"queued", JobState::Queued},
                                                                         {"running", JobState::Running},
                                                                         {"succeeded", JobState::Succeeded},
                                                                         {"failed", JobState::Failed},
                                                                         {"cancelled", JobState::Cancelled}}};

/// Heap bytes of a string beyond its object (short strings live inside it).
std::size_t heap_bytes(const std::string& s) { return s.capacity() > 15 ? s.capacity() + 1 : 0; }

/// Map node, order_ entry and listener bookkeeping of one record, beyond sizeof(Record).
constexpr std::size_t kRecordIndexBytes = 160;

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
  std::string owner;  // opaque identity of the caller that submitted it ("" without API keys)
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
  // The event log: ids 1, 2, 3, ... The `state` and `done` events are kept as text, in id order;
  // every other id is a `metrics` event, the next row of `metrics` (row i's event id is i + 1
  // plus the number of texts before it). Only the first `metric_rows` rows are published.
  std::vector<JobEvent> texts;
  std::shared_ptr<MetricsLog> metrics;
  std::size_t metric_rows = 0;
  bool complete = false;         // `done` written
  std::shared_ptr<std::atomic<bool>> cancel = std::make_shared<std::atomic<bool>>(false);
  std::shared_ptr<JobResult> result;
  std::size_t result_bytes = 0;    // of `result`'s surface (RunOutcome::result_bytes)
  bool result_gone = false;  // deleted or expired
  std::size_t bytes = 0, spill_bytes = 0;  // counted in the finished totals (once final)
  std::map<std::uint64_t, std::function<void()>> listeners;

  std::uint64_t event_count() const { return texts.size() + metric_rows; }
  /// Memory this record holds, as counted against finished_jobs_bytes.
  std::size_t memory_bytes() const {
    std::size_t n = sizeof(Record) + kRecordIndexBytes + 2 * heap_bytes(id) + heap_bytes(owner) + heap_bytes(name);
    n += texts.capacity() * sizeof(JobEvent);
    for (const JobEvent& e : texts) n += heap_bytes(e.type) + heap_bytes(e.data);
    if (error) n += heap_bytes(error->type) + heap_bytes(error->title) + heap_bytes(error->detail) + (error->pointer ? heap_bytes(*error->pointer) : 0);
    if (cache) n += heap_bytes(cache->key);
    n += sizeof(MetricsLog) + metrics->memory_bytes();
    return n + (result ? result_bytes : 0);
  }
};

JobRegistry::JobRegistry(RegistryLimits limits)
    : limits_(std::move(limits)), spill_directory_(std::make_shared<SpillDirectory>(limits_.spill_directory)) {}

std::string JobRegistry::new_id_locked() {
  for (;;) {
    std::string id = random_id();
    if (!jobs_.count(id)) return id;  // 2^-128 per pair; the check costs nothing
  }
}

void JobRegistry::append_locked(Record& r, std::string type, std::string data) {
  r.texts.push_back({r.event_count() + 1, std::move(type), std::move(data)});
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
    count_finished_locked(r);
  }
}

void JobRegistry::count_finished_locked(Record& r) {
  r.bytes = r.memory_bytes();
  r.spill_bytes = r.metrics->spilled_bytes();
  finished_bytes_ += r.bytes;
  finished_spill_bytes_ += r.spill_bytes;
}

void JobRegistry::recount_locked(Record& r, std::ptrdiff_t delta) {
  r.bytes = static_cast<std::size_t>(static_cast<std::ptrdiff_t>(r.bytes) + delta);
  finished_bytes_ = static_cast<std::size_t>(static_cast<std::ptrdiff_t>(finished_bytes_) + delta);
}

void JobRegistry::drop_result_locked(Record& r) {
  if (!r.result) return;
  recount_locked(r, -static_cast<std::ptrdiff_t>(r.result_bytes));
}

void JobRegistry::evict_locked(const Record* keep, std::vector<std::shared_ptr<Record>>& forgotten) {
  auto over = [&] {
    return finished_bytes_ > limits_.finished_jobs_bytes || finished_spill_bytes_ > limits_.finished_jobs_spill_bytes;
  };
  for (auto it = order_.begin(); it != order_.end() && over();) {
    const auto found = jobs_.find(*it);
    if (found == jobs_.end() || !is_final(found->second->state) || found->second.get() == keep) {
      ++it;
      continue;
    }
    const Record& r = *found->second;
    finished_bytes_ -= r.bytes;
    finished_spill_bytes_ -= r.spill_bytes;
    ++forgotten_;
    forgotten.push_back(std::move(found->second));
    jobs_.erase(found);
    it = order_.erase(it);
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

std::optional<std::string> JobRegistry::submit(Job job, std::string owner) {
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
    r->owner = std::move(owner);
    r->metrics = std::make_shared<MetricsLog>(limits_.job_metrics_memory_bytes, spill_directory_);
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

std::optional<std::string> JobRegistry::owner(const std::string& id) const {
  std::lock_guard lock(mutex_);
  const auto it = jobs_.find(id);
  if (it == jobs_.end()) return std::nullopt;
  return it->second->owner;
}

json JobRegistry::list(std::size_t limit, std::optional<JobState> state, const std::optional<std::string>& owner) const {
  std::lock_guard lock(mutex_);
  json out = json::array();
  for (auto it = order_.rbegin(); it != order_.rend() && out.size() < limit; ++it) {
    const auto found = jobs_.find(*it);
    if (found == jobs_.end()) continue;
    if (state && found->second->state != *state) continue;
    if (owner && found->second->owner != *owner) continue;
    out.push_back(status_locked(*found->second));
  }
  return out;
}

std::optional<MetricsView> JobRegistry::metrics(const std::string& id) const {
  std::lock_guard lock(mutex_);
  const auto it = jobs_.find(id);
  if (it == jobs_.end()) return std::nullopt;
  return MetricsView{it->second->metrics, it->second->metric_rows};
}

std::optional<std::vector<StepMetrics>> JobRegistry::history(const std::string& id) const {
  const auto view = metrics(id);
  if (!view) return std::nullopt;
  return view->log->read(0, view->rows);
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
        drop_result_locked(r);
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
  EventBatch batch;
  std::shared_ptr<const MetricsLog> log;
  std::vector<JobEvent> texts;  // the texts among ids (first, last]
  std::uint64_t first = 0, last = 0;
  std::size_t first_row = 0;    // the row of the first metrics event after `first`
  {
    std::lock_guard lock(mutex_);
    const auto it = jobs_.find(id);
    if (it == jobs_.end()) return batch;
    const Record& r = *it->second;
    batch.found = true;
    const std::uint64_t total = r.event_count();
    first = std::min<std::uint64_t>(after, total);
    last = std::min<std::uint64_t>(total, first + max_count);
    const auto by_id = [](const JobEvent& e, std::uint64_t id) { return e.id < id; };
    const auto from = std::lower_bound(r.texts.begin(), r.texts.end(), first + 1, by_id);
    const auto to = std::lower_bound(from, r.texts.end(), last + 1, by_id);
    first_row = first - static_cast<std::size_t>(from - r.texts.begin());
    texts.assign(from, to);
    batch.complete = r.complete && last == total;
    log = r.metrics;
  }
  // The rows' texts are made without the registry's lock (a reader far behind may read the
  // spill file); rows never change once published, so this is the text the live event had.
  const std::size_t rows = static_cast<std::size_t>(last - first) - texts.size();
  std::vector<StepMetrics> metrics;
  try {
    metrics = log->read(first_row, rows);
  } catch (const std::system_error&) {
  }
  if (metrics.size() != rows) return EventBatch{};  // unreadable history: end the stream, never skip ids
  batch.events.reserve(static_cast<std::size_t>(last - first));
  auto text = texts.begin();
  auto row = metrics.begin();
  for (std::uint64_t e = first + 1; e <= last; ++e) {
    if (text != texts.end() && text->id == e) batch.events.push_back(std::move(*text++));
    else batch.events.push_back({e, "metrics", metrics_event_json(*row++).dump()});
  }
  return batch;
}

EventBatch JobRegistry::wait_events(const std::string& id, std::uint64_t after, std::chrono::milliseconds timeout,
                                    std::size_t max_count) const {
  {
    std::unique_lock lock(mutex_);
    changed_.wait_for(lock, timeout, [&] {
      const auto it = jobs_.find(id);
      return it == jobs_.end() || it->second->event_count() > after || it->second->complete;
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
  std::shared_ptr<MetricsLog> log;
  {
    std::lock_guard lock(mutex_);
    const auto it = jobs_.find(id);
    if (it == jobs_.end() || is_final(it->second->state)) return;
    log = it->second->metrics;
  }
  // Appending may write the spill file: without the registry's lock. Only this job's worker
  // appends, so the row is the next one; it is published (gets its event) below.
  log->append(m);
  {
    std::lock_guard lock(mutex_);
    const auto it = jobs_.find(id);
    if (it == jobs_.end()) return;
    Record& r = *it->second;
    r.metric_rows = log->size();
    r.last_metrics = m;
    r.step = m.step;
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
  std::vector<std::shared_ptr<Record>> forgotten;  // destroyed after the lock is released
  std::shared_ptr<MetricsLog> log;
  {
    std::lock_guard lock(mutex_);
    const auto it = jobs_.find(id);
    if (it != jobs_.end()) log = it->second->metrics;
  }
  // No more rows come: a long history goes wholly to its file (without the registry's lock),
  // so the finished record costs the budget almost nothing for its metrics.
  try {
    if (log) log->release_memory();
  } catch (const std::system_error&) {
    // The rows stay in memory and are counted there.
  }
  {
    std::lock_guard lock(mutex_);
    const auto it = jobs_.find(id);
    if (it == jobs_.end() || is_final(it->second->state)) return;
    Record& r = *it->second;
    r.stop = outcome.stop;
    r.error = std::move(outcome.error);
    r.result = outcome.state == JobState::Succeeded ? std::move(outcome.result) : nullptr;
    r.result_bytes = r.result ? outcome.result_bytes : 0;
    set_state_locked(r, outcome.state);
    evict_locked(&r, forgotten);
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
  // Renderings are not counted here: they live in the server's RenderCache, under its own
  // byte budget, and a JobResult only remembers those still held (api/job_result.h).
  std::lock_guard lock(mutex_);
  const Record* newest = nullptr;  // the last to finish stays, as in finish()
  for (const auto& [id, r] : jobs_) {
    if (!is_final(r->state)) continue;
    if (!newest || r->finished_at > newest->finished_at) newest = r.get();
    if (r->result && now - r->finished_at >= limits_.result_ttl) {
      drop_result_locked(*r);
      dropped.push_back(std::move(r->result));
      r->result_gone = true;
      ++expired_;
    }
  }
  evict_locked(newest, forgotten);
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
  s.forgotten = forgotten_;
  s.finished_bytes = finished_bytes_;
  s.finished_spill_bytes = finished_spill_bytes_;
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
