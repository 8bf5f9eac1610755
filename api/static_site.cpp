#include "api/static_site.h"

#include <array>
#include <cctype>
#include <iterator>
#include <stdexcept>
#include <system_error>
#include <utility>

#include "engine/io/read_file.h"

namespace subflow {
namespace {

namespace fs = std::filesystem;

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

/// Whether `path` (canonical) lies inside the folder `root` (canonical): a symlink in the site
/// may not lead a request out of it.
bool inside(const fs::path& root, const fs::path& path) {
  auto r = root.begin(), p = path.begin();
  for (; r != root.end(); ++r, ++p)
    if (p == path.end() || *r != *p) return false;
  return p != path.end();
}

}  // namespace

std::string static_content_type(std::string_view file_name) {
  static constexpr std::array<std::pair<std::string_view, std::string_view>, 20> kTypes{{
      {"html", "text/html; charset=utf-8"},
      {"js", "text/javascript; charset=utf-8"},
      {"mjs", "text/javascript; charset=utf-8"},
      {"css", "text/css; charset=utf-8"},
      {"json", "application/json"},
      {"map", "application/json"},
      {"svg", "image/svg+xml"},
      {"png", "image/png"},
      {"jpg", "image/jpeg"},
      {"jpeg", "image/jpeg"},
      {"gif", "image/gif"},
      {"webp", "image/webp"},
      {"ico", "image/x-icon"},
      {"wasm", "application/wasm"},
      {"txt", "text/plain; charset=utf-8"},
      {"glb", "model/gltf-binary"},
      {"gltf", "model/gltf+json"},
      {"obj", "model/obj"},
      {"woff2", "font/woff2"},
      {"webmanifest", "application/manifest+json"},
  }};
  const auto dot = file_name.rfind('.');
  if (dot == std::string_view::npos) return "application/octet-stream";
  const std::string ext = lower(file_name.substr(dot + 1));
  for (const auto& [e, type] : kTypes)
    if (ext == e) return std::string(type);
  return "application/octet-stream";
}

bool is_safe_site_path(std::string_view url_path) {
  if (url_path.empty() || url_path.front() != '/') return false;
  if (url_path.find('\0') != std::string_view::npos || url_path.find('\\') != std::string_view::npos) return false;
  std::string_view rest = url_path.substr(1);
  while (!rest.empty()) {
    const auto slash = rest.find('/');
    const std::string_view segment = rest.substr(0, slash);
    if (!segment.empty() && segment.front() == '.') return false;  // "..", "." and hidden files
    if (slash == std::string_view::npos) break;
    rest.remove_prefix(slash + 1);
  }
  return true;
}

bool site_available(const fs::path& root) {
  std::error_code ec;
  return !root.empty() && fs::is_regular_file(root / "index.html", ec);
}

std::optional<Response> serve_site_file(const fs::path& root, std::string_view url_path) {
  std::error_code ec;
  if (root.empty() || !fs::is_directory(root, ec) || !is_safe_site_path(url_path)) return std::nullopt;
  std::string relative(url_path.substr(1));
  if (relative.empty() || relative.back() == '/') relative += "index.html";
  fs::path file = root / relative;
  if (fs::is_directory(file, ec)) file /= "index.html";
  if (!fs::is_regular_file(file, ec)) return std::nullopt;
  const fs::path real_root = fs::canonical(root, ec);
  if (ec) return std::nullopt;
  const fs::path real_file = fs::canonical(file, ec);
  if (ec || !inside(real_root, real_file)) return std::nullopt;

  Response r;
  r.set_header("Content-Type", static_content_type(file.filename().string()));
  // Vite names everything under assets/ by content hash: a changed file gets a new name.
  const bool hashed = relative.rfind("assets/", 0) == 0;
  r.set_header("Cache-Control", hashed ? "public, max-age=31536000, immutable" : "no-cache");
  r.set_header("X-Content-Type-Options", "nosniff");
  r.body = read_file(real_file);
  return r;
}

}  // namespace subflow
