#pragma once
// A whole file as bytes, for job files, meshes and the static front-end.

#include <filesystem>
#include <string>

namespace subflow {

/// The bytes of `path`. \throws std::runtime_error "cannot read <path>" if it cannot be opened
/// or read.
std::string read_file(const std::filesystem::path& path);

}  // namespace subflow
