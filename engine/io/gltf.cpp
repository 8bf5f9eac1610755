#include "engine/io/gltf.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cmath>
#include <fstream>
#include <limits>
#include <stdexcept>

#include "engine/io/obj.h"

#ifndef SUBFLOW_VERSION
#define SUBFLOW_VERSION "0.1.0"  // keep in step with project(VERSION) in CMakeLists.txt
#endif

namespace subflow {
namespace {

using nlohmann::json;

// glTF 2.0 enumerations (specification §5).
constexpr int kFloat = 5126;
constexpr int kUnsignedShort = 5123;
constexpr int kUnsignedInt = 5125;
constexpr int kArrayBuffer = 34962;
constexpr int kElementArrayBuffer = 34963;
constexpr int kTriangles = 4;
// GLB (specification §4.4): "glTF", version 2, chunk types "JSON" and "BIN\0".
constexpr std::uint32_t kGlbMagic = 0x46546C67u;
constexpr std::uint32_t kGlbVersion = 2;
constexpr std::uint32_t kChunkJson = 0x4E4F534Au;
constexpr std::uint32_t kChunkBin = 0x004E4942u;

void put_u32(std::vector<std::uint8_t>& out, std::uint32_t x) {
  for (int k = 0; k < 4; ++k) out.push_back(static_cast<std::uint8_t>(x >> (8 * k)));  // little-endian
}
void put_u16(std::vector<std::uint8_t>& out, std::uint16_t x) {
  out.push_back(static_cast<std::uint8_t>(x));
  out.push_back(static_cast<std::uint8_t>(x >> 8));
}
void put_f32(std::vector<std::uint8_t>& out, float x) { put_u32(out, std::bit_cast<std::uint32_t>(x)); }
void pad_to_4(std::vector<std::uint8_t>& out, std::uint8_t fill) {
  while (out.size() % 4 != 0) out.push_back(fill);
}

/// One primitive's own vertex set and triangle list, ready to be written as float32/uint.
struct PrimitiveData {
  std::vector<float> positions;  // xyz per local vertex
  std::vector<float> normals;    // xyz per local vertex, unit
  std::vector<float> curvature;  // per local vertex, or empty
  std::vector<std::uint32_t> indices;
  std::array<float, 3> min{}, max{};
  int num_vertices() const { return static_cast<int>(positions.size() / 3); }
};

PrimitiveData gather(const Tessellation& tess, bool quads) {
  const int nv = tess.num_vertices();
  const bool with_curvature = tess.mean_curvature.size() > 0;
  PrimitiveData p;
  std::vector<int> local(nv, -1);

  auto use = [&](int v) -> std::uint32_t {
    if (local[v] >= 0) return static_cast<std::uint32_t>(local[v]);
    local[v] = p.num_vertices();
    for (int c = 0; c < 3; ++c) {
      const float x = static_cast<float>(tess.positions(v, c));
      if (!std::isfinite(x)) {
        throw std::invalid_argument("glTF: position of vertex " + std::to_string(v) +
                                    " is not finite as a 32-bit float");
      }
      p.positions.push_back(x);
    }
    Eigen::Vector3d n = tess.normals.row(v).transpose();
    const double len = n.norm();
    // A zero or broken normal (degenerate sample) gets a unit fallback: glTF requires unit NORMALs.
    if (std::isfinite(len) && len > 1e-30) n /= len; else n = Eigen::Vector3d(0.0, 0.0, 1.0);
    for (int c = 0; c < 3; ++c) p.normals.push_back(static_cast<float>(n[c]));
    if (with_curvature) {
      const float h = static_cast<float>(tess.mean_curvature[v]);
      p.curvature.push_back(std::isfinite(h) ? h : 0.0f);
    }
    return static_cast<std::uint32_t>(local[v]);
  };
  auto dist2 = [&](int a, int b) { return (tess.positions.row(a) - tess.positions.row(b)).squaredNorm(); };

  for (std::size_t fi = 0; fi < tess.faces.size(); ++fi) {
    const Face& f = tess.faces[fi];
    if (f.is_quad() != quads) continue;
    for (int k = 0; k < f.size(); ++k) {
      if (f.v[k] < 0 || f.v[k] >= nv) {
        throw std::invalid_argument("glTF: face " + std::to_string(fi) + " has vertex index " +
                                    std::to_string(f.v[k]) + " out of range");
      }
    }
    std::array<std::uint32_t, 4> l{};
    for (int k = 0; k < f.size(); ++k) l[k] = use(f.v[k]);
    if (!quads) {
      p.indices.insert(p.indices.end(), {l[0], l[1], l[2]});
    } else if (dist2(f.v[1], f.v[3]) < dist2(f.v[0], f.v[2])) {
      // Split along the shorter diagonal: the better-shaped pair of triangles.
      p.indices.insert(p.indices.end(), {l[0], l[1], l[3], l[1], l[2], l[3]});
    } else {
      p.indices.insert(p.indices.end(), {l[0], l[1], l[2], l[0], l[2], l[3]});
    }
  }

  // Bounds of the float values actually written (the validator compares them exactly).
  if (p.num_vertices() > 0) {
    for (int c = 0; c < 3; ++c) p.min[c] = p.max[c] = p.positions[c];
    for (int i = 0; i < p.num_vertices(); ++i) {
      for (int c = 0; c < 3; ++c) {
        p.min[c] = std::min(p.min[c], p.positions[3 * i + c]);
        p.max[c] = std::max(p.max[c], p.positions[3 * i + c]);
      }
    }
  }
  return p;
}

/// The BIN buffer and its bufferViews, each view starting on a 4-byte boundary.
struct BufferBuilder {
  std::vector<std::uint8_t> bytes;
  json views = json::array();

  int begin_view() {
    pad_to_4(bytes, 0);
    return static_cast<int>(bytes.size());
  }
  int end_view(int offset, int target) {
    views.push_back({{"buffer", 0},
                     {"byteOffset", offset},
                     {"byteLength", static_cast<int>(bytes.size()) - offset},
                     {"target", target}});
    return static_cast<int>(views.size()) - 1;
  }
  int add_floats(const std::vector<float>& data) {
    const int offset = begin_view();
    for (float x : data) put_f32(bytes, x);
    return end_view(offset, kArrayBuffer);
  }
  int add_indices(const std::vector<std::uint32_t>& data, bool short_indices) {
    const int offset = begin_view();
    for (std::uint32_t i : data) {
      if (short_indices) put_u16(bytes, static_cast<std::uint16_t>(i)); else put_u32(bytes, i);
    }
    return end_view(offset, kElementArrayBuffer);
  }
};

json material(const char* name, std::array<double, 4> colour) {
  return {{"name", name},
          {"pbrMetallicRoughness",
           {{"baseColorFactor", colour}, {"metallicFactor", 0.0}, {"roughnessFactor", 0.6}}},
          {"doubleSided", true}};
}

/// The glTF document (without buffers[0].uri) and its binary buffer.
json build(const Tessellation& tess, const GltfOptions& options, std::vector<std::uint8_t>& bin) {
  if (tess.faces.empty()) throw std::invalid_argument("glTF: the tessellation has no faces");
  if (tess.normals.rows() != tess.positions.rows()) {
    throw std::invalid_argument("glTF: the tessellation has " + std::to_string(tess.normals.rows()) +
                                " normals for " + std::to_string(tess.positions.rows()) + " vertices");
  }
  if (tess.mean_curvature.size() != 0 && tess.mean_curvature.size() != tess.positions.rows()) {
    throw std::invalid_argument("glTF: the tessellation has " + std::to_string(tess.mean_curvature.size()) +
                                " mean curvature values for " + std::to_string(tess.positions.rows()) +
                                " vertices");
  }
  if (!options.extras.is_null() && !options.extras.is_object()) {
    throw std::invalid_argument("glTF: GltfOptions::extras must be a JSON object");
  }

  json extras = options.extras.is_null() ? json::object() : options.extras;
  extras["name"] = options.name;

  BufferBuilder buffer;
  json accessors = json::array();
  json materials = json::array();
  json primitives = json::array();

  struct Kind {
    bool quads;
    const char* name;
    std::array<double, 4> colour;
  };
  // Seed colouring: triangle patches yellow, quad patches grey.
  const std::array<Kind, 2> kinds{{{false, "triangle patches", {0.95, 0.8, 0.1, 1.0}},
                                   {true, "quad patches", {0.6, 0.6, 0.6, 1.0}}}};
  for (const Kind& kind : kinds) {
    const PrimitiveData p = gather(tess, kind.quads);
    if (p.indices.empty()) continue;
    const int count = p.num_vertices();
    json attributes;

    attributes["POSITION"] = accessors.size();
    accessors.push_back({{"bufferView", buffer.add_floats(p.positions)},
                         {"componentType", kFloat},
                         {"count", count},
                         {"type", "VEC3"},
                         {"min", p.min},
                         {"max", p.max}});
    attributes["NORMAL"] = accessors.size();
    accessors.push_back(
        {{"bufferView", buffer.add_floats(p.normals)}, {"componentType", kFloat}, {"count", count}, {"type", "VEC3"}});
    if (!p.curvature.empty()) {
      attributes["_MEAN_CURVATURE"] = accessors.size();
      accessors.push_back({{"bufferView", buffer.add_floats(p.curvature)},
                           {"componentType", kFloat},
                           {"count", count},
                           {"type", "SCALAR"}});
    }
    // 65535 is the primitive-restart value for uint16 and may not be used as an index.
    const bool short_indices = count <= 65535;
    const std::size_t indices_accessor = accessors.size();
    accessors.push_back({{"bufferView", buffer.add_indices(p.indices, short_indices)},
                         {"componentType", short_indices ? kUnsignedShort : kUnsignedInt},
                         {"count", p.indices.size()},
                         {"type", "SCALAR"}});

    primitives.push_back({{"attributes", attributes},
                          {"indices", indices_accessor},
                          {"material", materials.size()},
                          {"mode", kTriangles}});
    materials.push_back(material(kind.name, kind.colour));
  }
  pad_to_4(buffer.bytes, 0);

  json mesh = {{"primitives", primitives}};
  json node = {{"mesh", 0}};
  if (!options.name.empty()) {
    mesh["name"] = options.name;
    node["name"] = options.name;
  }
  json doc = {
      {"asset", {{"version", "2.0"}, {"generator", "Subflow " SUBFLOW_VERSION}, {"extras", extras}}},
      {"scene", 0},
      {"scenes", json::array({{{"nodes", {0}}}})},
      {"nodes", json::array({node})},
      {"meshes", json::array({mesh})},
      {"materials", materials},
      {"accessors", accessors},
      {"bufferViews", buffer.views},
      {"buffers", json::array({{{"byteLength", buffer.bytes.size()}}})},
  };
  bin = std::move(buffer.bytes);
  return doc;
}

std::string dump(const json& doc) {
  // Invalid UTF-8 in user strings (name, extras) is replaced rather than failing the export.
  return doc.dump(-1, ' ', false, json::error_handler_t::replace);
}

std::string base64(const std::vector<std::uint8_t>& data) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((data.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 3 <= data.size(); i += 3) {
    const std::uint32_t w = (std::uint32_t{data[i]} << 16) | (std::uint32_t{data[i + 1]} << 8) | data[i + 2];
    out += kAlphabet[(w >> 18) & 63];
    out += kAlphabet[(w >> 12) & 63];
    out += kAlphabet[(w >> 6) & 63];
    out += kAlphabet[w & 63];
  }
  if (const std::size_t rest = data.size() - i; rest > 0) {
    std::uint32_t w = std::uint32_t{data[i]} << 16;
    if (rest == 2) w |= std::uint32_t{data[i + 1]} << 8;
    out += kAlphabet[(w >> 18) & 63];
    out += kAlphabet[(w >> 12) & 63];
    out += rest == 2 ? kAlphabet[(w >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

}  // namespace

std::vector<std::uint8_t> write_glb(const Tessellation& tess, const GltfOptions& options) {
  std::vector<std::uint8_t> bin;
  std::string text = dump(build(tess, options, bin));
  while (text.size() % 4 != 0) text += ' ';  // JSON chunk padding: spaces (§4.4.3.1)

  const std::size_t total = 12 + 8 + text.size() + 8 + bin.size();
  if (total > std::numeric_limits<std::uint32_t>::max()) {
    throw std::invalid_argument("glTF: the surface is too large for a GLB file (4 GiB)");
  }
  std::vector<std::uint8_t> out;
  out.reserve(total);
  put_u32(out, kGlbMagic);
  put_u32(out, kGlbVersion);
  put_u32(out, static_cast<std::uint32_t>(total));
  put_u32(out, static_cast<std::uint32_t>(text.size()));
  put_u32(out, kChunkJson);
  out.insert(out.end(), text.begin(), text.end());
  put_u32(out, static_cast<std::uint32_t>(bin.size()));  // already a multiple of 4, zero-padded
  put_u32(out, kChunkBin);
  out.insert(out.end(), bin.begin(), bin.end());
  return out;
}

std::string write_gltf(const Tessellation& tess, const GltfOptions& options) {
  std::vector<std::uint8_t> bin;
  json doc = build(tess, options, bin);
  doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64(bin);
  return dump(doc);
}

OutputFormat format_from_extension(const std::string& path) {
  const std::size_t slash = path.find_last_of("/\\");
  const std::string file = slash == std::string::npos ? path : path.substr(slash + 1);
  const std::size_t dot = file.rfind('.');
  const std::string ext = dot == std::string::npos ? std::string() : lower(file.substr(dot + 1));
  if (ext == "glb") return OutputFormat::Glb;
  if (ext == "gltf") return OutputFormat::Gltf;
  if (ext == "obj") return OutputFormat::Obj;
  throw std::invalid_argument("unknown output file extension in '" + path + "'; expected .glb, .gltf or .obj");
}

const char* extension(OutputFormat format) {
  switch (format) {
    case OutputFormat::Glb: return "glb";
    case OutputFormat::Gltf: return "gltf";
    case OutputFormat::Obj: return "obj";
  }
  return "glb";
}

const char* media_type(OutputFormat format) {
  switch (format) {
    case OutputFormat::Glb: return "model/gltf-binary";
    case OutputFormat::Gltf: return "model/gltf+json";
    case OutputFormat::Obj: return "model/obj";
  }
  return "application/octet-stream";
}

void write_surface_file(const std::string& path, const Tessellation& tess, const GltfOptions& options) {
  const OutputFormat format = format_from_extension(path);
  // Encode first, so that an unusable surface leaves no half-written file behind.
  std::string text;
  std::vector<std::uint8_t> bytes;
  switch (format) {
    case OutputFormat::Glb: bytes = write_glb(tess, options); break;
    case OutputFormat::Gltf: text = write_gltf(tess, options); break;
    case OutputFormat::Obj: text = write_obj(tess); break;
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error("cannot open '" + path + "' for writing");
  if (format == OutputFormat::Glb) {
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  } else {
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
  }
  out.close();
  if (!out) throw std::runtime_error("cannot write '" + path + "'");
}

}  // namespace subflow
