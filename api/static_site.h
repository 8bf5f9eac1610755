#pragma once
// The built web front-end (web/dist, made by `npm run build` in web/) as static files: GET of
// "/" and of any path outside the API answers the file under the site's root (API.md
// "Operations": `GET /` is the web front-end). HTTP-agnostic like the rest of api/: a URL path
// in, a Response (or nothing) out; ApiService::route() decides which paths reach it.

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "api/http_types.h"

namespace subflow {

/// \brief The media type served for a file name by its extension (html, js, mjs, css, json,
/// map, svg, png, jpg, gif, webp, ico, wasm, txt, glb, gltf, obj, woff2; any case), or
/// "application/octet-stream" for others. Text types carry "; charset=utf-8".
std::string static_content_type(std::string_view file_name);

/// \brief Whether a decoded URL path may name a file under a site root: it starts with '/',
/// and no segment is "..", "." or hidden (starts with '.'), and it holds no '\\' or NUL byte.
/// Rejecting these before touching the file system is what keeps a request inside the root
/// whatever percent-encoding it used (Request::path is already decoded).
bool is_safe_site_path(std::string_view url_path);

/// \brief The file of a static site for GET of `url_path`: "/" and paths ending in '/' serve
/// that folder's index.html. Sets Content-Type by extension and Cache-Control: hashed build
/// assets (under /assets/) may be cached for a year, everything else (index.html above all)
/// is revalidated on every load so a rebuilt front-end is seen at once.
/// \returns nullopt when `root` is not a folder, the path is unsafe (is_safe_site_path), the
///          file does not exist or resolves (through symlinks) outside `root`; the caller
///          answers 404 then. A file that exists but cannot be read is a std::runtime_error.
std::optional<Response> serve_site_file(const std::filesystem::path& root, std::string_view url_path);

/// \brief Whether `root` holds a built site (a folder with index.html).
bool site_available(const std::filesystem::path& root);

}  // namespace subflow
