#pragma once
// Fork–join over a few chunks of work, for the per-step loops of a flow (knot geometry,
// assembly) on the cores a job is given (FlowContext::threads). Chunk 0 runs
// on the calling thread and the others on threads of their own, started per call: a step does
// milliseconds of work per chunk, so starting a thread (tens of microseconds) is cheap beside
// it, and no pool outlives the call. Loops of many shorter steps (a multigrid cycle's sweeps)
// keep a helper thread instead (thread_team.h).

#include <functional>

namespace subflow {

/// Runs work(c) for c = 0 .. chunks − 1 at once and waits for all of them. If chunks throw,
/// rethrows the exception of the lowest-numbered one, so the error is the one a serial loop
/// would have met first.
void run_chunks(int chunks, const std::function<void(int chunk)>& work);

}  // namespace subflow
