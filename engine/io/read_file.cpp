#include "engine/io/read_file.h"

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace subflow {

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream bytes;
  if (in) bytes << in.rdbuf();
  if (!in || in.bad()) throw std::runtime_error("cannot read " + path.string());
  return std::move(bytes).str();
}

}  // namespace subflow
