#pragma once
// `subflow run JOB.json -o OUT.(glb|gltf|obj) [--level N] [--surface limit|control]`
// (API.md "Offline use"): the same job, the same engine as the service, for scripts.

#include <iosfwd>
#include <span>
#include <string_view>

namespace subflow {

/// Runs the offline command with its arguments (after "run"). Returns the process exit code:
/// 0 on success, 2 for bad usage, 3 for a job the service would refuse (the problem text goes
/// to `err`), 4 for a failed run (I/O or numerical failure).
int run_command(std::span<const std::string_view> args, std::ostream& out, std::ostream& err);

}  // namespace subflow
