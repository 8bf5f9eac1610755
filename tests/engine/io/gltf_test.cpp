// glTF 2.0 output (engine/io/gltf.h): GLB container structure, the JSON document checked
// against the binary data, .gltf embedding, file-format choice, and the Khronos glTF-Validator.

#include "engine/io/gltf.h"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "engine/io/obj.h"

namespace subflow {
namespace {

using nlohmann::json;

// --- Hand-built inputs -----------------------------------------------------------------------

/// Vertices on the curved sheet z = 0.1 x^2 - 0.05 y^2 with its exact unit normals.
void set_vertex(Tessellation& t, int i, double x, double y) {
  t.positions.row(i) << x, y, 0.1 * x * x - 0.05 * y * y;
  t.normals.row(i) = Eigen::RowVector3d(-0.2 * x, 0.1 * y, 1.0).normalized();
}

/// nx by ny grid of quads (left, x in [0, nx]) joined to a column of 2 ny triangles (right).
Tessellation hybrid(int nx = 2, int ny = 2, bool curvature = true) {
  Tessellation t;
  const int grid = (nx + 1) * (ny + 1);
  const int nv = grid + ny;  // plus one apex per row on the right
  t.positions.resize(nv, 3);
  t.normals.resize(nv, 3);
  auto id = [&](int i, int j) { return j * (nx + 1) + i; };
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) set_vertex(t, id(i, j), i, j);
  for (int j = 0; j < ny; ++j) set_vertex(t, grid + j, nx + 1, j + 0.5);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) t.faces.push_back(Face::quad(id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)));
  for (int j = 0; j < ny; ++j) {
    t.faces.push_back(Face::tri(id(nx, j), grid + j, id(nx, j + 1)));
    if (j + 1 < ny) t.faces.push_back(Face::tri(id(nx, j + 1), grid + j, grid + j + 1));
  }
  if (curvature) {
    t.mean_curvature.resize(nv);
    for (int i = 0; i < nv; ++i) t.mean_curvature[i] = 0.05 - 0.003 * i;
  }
  for (int i = 0; i < nv; ++i) t.source_vertex.push_back(i);
  return t;
}

/// Only the faces of one kind, with the vertices they use (the tessellation keeps all rows).
Tessellation only(bool quads, Tessellation t) {
  std::erase_if(t.faces, [&](const Face& f) { return f.is_quad() != quads; });
  return t;
}

// --- Reading the output back -------------------------------------------------------------------

std::uint32_t u32(const std::uint8_t* p) {
  return std::uint32_t{p[0]} | std::uint32_t{p[1]} << 8 | std::uint32_t{p[2]} << 16 | std::uint32_t{p[3]} << 24;
}

struct Glb {
  json doc;
  std::vector<std::uint8_t> bin;
};

/// Parses a GLB, checking the container (GLB spec §4.4) on the way.
Glb parse_glb(const std::vector<std::uint8_t>& b) {
  Glb out;
  EXPECT_GE(b.size(), 28u);
  if (b.size() < 28) return out;
  EXPECT_EQ(u32(&b[0]), 0x46546C67u) << "magic 'glTF'";
  EXPECT_EQ(u32(&b[4]), 2u) << "version";
  EXPECT_EQ(u32(&b[8]), b.size()) << "total length";
  EXPECT_EQ(b.size() % 4, 0u);
  const std::uint32_t json_len = u32(&b[12]);
  EXPECT_EQ(u32(&b[16]), 0x4E4F534Au) << "first chunk JSON";
  EXPECT_EQ(json_len % 4, 0u);
  EXPECT_LE(20 + json_len + 8, b.size());
  const std::string text(reinterpret_cast<const char*>(&b[20]), json_len);
  // Padding is spaces only, after the closing brace.
  const std::size_t end = text.find_last_not_of(' ');
  EXPECT_EQ(text[end], '}');
  EXPECT_LT(text.size() - end - 1, 4u);
  out.doc = json::parse(text);
  const std::size_t bin_at = 20 + json_len;
  const std::uint32_t bin_len = u32(&b[bin_at]);
  EXPECT_EQ(u32(&b[bin_at + 4]), 0x004E4942u) << "second chunk BIN";
  EXPECT_EQ(bin_len % 4, 0u);
  EXPECT_EQ(bin_at + 8 + bin_len, b.size()) << "BIN chunk is the last";
  out.bin.assign(b.begin() + static_cast<std::ptrdiff_t>(bin_at + 8), b.end());
  return out;
}

std::vector<std::uint8_t> base64_decode(const std::string& s) {
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  std::vector<std::uint8_t> out;
  EXPECT_EQ(s.size() % 4, 0u);
  for (std::size_t i = 0; i + 4 <= s.size(); i += 4) {
    int v[4];
    int n = 0;
    for (int k = 0; k < 4; ++k) {
      v[k] = s[i + k] == '=' ? 0 : value(s[i + k]);
      EXPECT_GE(v[k], 0) << "bad base64 character";
      n += s[i + k] != '=';
    }
    const std::uint32_t w = std::uint32_t(v[0]) << 18 | std::uint32_t(v[1]) << 12 | std::uint32_t(v[2]) << 6 | v[3];
    out.push_back(static_cast<std::uint8_t>(w >> 16));
    if (n > 2) out.push_back(static_cast<std::uint8_t>(w >> 8));
    if (n > 3) out.push_back(static_cast<std::uint8_t>(w));
  }
  return out;
}

/// The elements of an accessor, as doubles, checking its bufferView fits the buffer.
std::vector<double> read_accessor(const Glb& g, int index) {
  const json& a = g.doc["accessors"][index];
  const json& view = g.doc["bufferViews"][a["bufferView"].get<int>()];
  const int comps = a["type"] == "VEC3" ? 3 : 1;
  const int type = a["componentType"];
  const std::size_t size = type == 5123 ? 2 : 4;
  const std::size_t offset = view["byteOffset"].get<std::size_t>() + a.value("byteOffset", 0);
  const std::size_t count = a["count"];
  EXPECT_EQ(view["byteOffset"].get<std::size_t>() % 4, 0u);
  EXPECT_LE(count * comps * size, view["byteLength"].get<std::size_t>());
  EXPECT_LE(offset + count * comps * size, g.bin.size());
  std::vector<double> out;
  if (offset + count * comps * size > g.bin.size()) return out;
  for (std::size_t i = 0; i < count * comps; ++i) {
    const std::uint8_t* p = &g.bin[offset + i * size];
    if (type == 5126) {
      float f;
      std::memcpy(&f, p, 4);
      out.push_back(f);
    } else if (type == 5125) {
      out.push_back(u32(p));
    } else {
      out.push_back(std::uint16_t(p[0] | p[1] << 8));
    }
  }
  return out;
}

/// Checks one primitive against the tessellation faces of its kind: per-vertex data is the
/// float image of the input, min/max are exact, and the triangles tile the input faces with
/// the same orientation. Returns the number of local vertices.
int check_primitive(const Glb& g, const json& prim, const Tessellation& t, bool quads) {
  const json& attr = prim["attributes"];
  EXPECT_EQ(prim["mode"], 4);
  const std::vector<double> pos = read_accessor(g, attr["POSITION"]);
  const std::vector<double> nrm = read_accessor(g, attr["NORMAL"]);
  const std::vector<double> idx = read_accessor(g, prim["indices"]);
  const std::size_t n = pos.size() / 3;
  EXPECT_EQ(nrm.size(), 3 * n);

  // Exact min/max of the float data.
  const json& pa = g.doc["accessors"][attr["POSITION"].get<int>()];
  for (int c = 0; c < 3; ++c) {
    double lo = INFINITY, hi = -INFINITY;
    for (std::size_t i = 0; i < n; ++i) lo = std::min(lo, pos[3 * i + c]), hi = std::max(hi, pos[3 * i + c]);
    EXPECT_EQ(pa["min"][c].get<double>(), lo);
    EXPECT_EQ(pa["max"][c].get<double>(), hi);
  }

  // Map each local vertex back to the input vertex with the same (float) position.
  std::map<std::array<float, 3>, int> by_position;
  for (int v = 0; v < t.num_vertices(); ++v) {
    by_position[{float(t.positions(v, 0)), float(t.positions(v, 1)), float(t.positions(v, 2))}] = v;
  }
  std::vector<int> original(n, -1);
  std::set<int> used;
  for (std::size_t i = 0; i < n; ++i) {
    const auto it = by_position.find({float(pos[3 * i]), float(pos[3 * i + 1]), float(pos[3 * i + 2])});
    EXPECT_NE(it, by_position.end());
    if (it == by_position.end()) continue;
    original[i] = it->second;
    EXPECT_TRUE(used.insert(it->second).second) << "vertex written twice in one primitive";
    const Eigen::Vector3d expected = t.normals.row(it->second).normalized();
    for (int c = 0; c < 3; ++c) EXPECT_EQ(nrm[3 * i + c], float(expected[c]));
    EXPECT_NEAR(std::sqrt(nrm[3 * i] * nrm[3 * i] + nrm[3 * i + 1] * nrm[3 * i + 1] + nrm[3 * i + 2] * nrm[3 * i + 2]),
                1.0, 1e-6);
  }
  if (attr.contains("_MEAN_CURVATURE")) {
    const json& ca = g.doc["accessors"][attr["_MEAN_CURVATURE"].get<int>()];
    EXPECT_EQ(ca["type"], "SCALAR");
    EXPECT_EQ(ca["componentType"], 5126);
    const std::vector<double> h = read_accessor(g, attr["_MEAN_CURVATURE"]);
    EXPECT_EQ(h.size(), n);
    for (std::size_t i = 0; i < n && i < h.size(); ++i) {
      if (original[i] >= 0) {
        EXPECT_EQ(h[i], float(t.mean_curvature[original[i]]));
      }
    }
  }

  // Triangles: exactly the input triangles, or two per quad that are cyclic sub-sequences of it.
  std::vector<Face> faces;
  for (const Face& f : t.faces) if (f.is_quad() == quads) faces.push_back(f);
  std::set<int> expected_used;
  for (const Face& f : faces) for (int k = 0; k < f.size(); ++k) expected_used.insert(f.v[k]);
  EXPECT_EQ(used, expected_used) << "only the vertices the primitive's faces use";
  EXPECT_EQ(idx.size(), faces.size() * (quads ? 6 : 3));
  if (idx.size() != faces.size() * (quads ? 6 : 3)) return static_cast<int>(n);
  auto orig = [&](std::size_t k) { return idx[k] < n ? original[std::size_t(idx[k])] : -2; };
  for (std::size_t fi = 0; fi < faces.size(); ++fi) {
    const Face& f = faces[fi];
    for (int tri = 0; tri < (quads ? 2 : 1); ++tri) {
      const std::size_t base = (quads ? 6 : 3) * fi + 3 * tri;
      const std::array<int, 3> got{orig(base), orig(base + 1), orig(base + 2)};
      bool matches = false;  // some rotation of the corners picks 3 of the face's in cyclic order
      for (int s = 0; s < f.size() && !matches; ++s) {
        for (int skip = 0; skip < f.size() && !matches; ++skip) {
          std::array<int, 3> cand{};
          int m = 0;
          for (int k = 0; k < f.size(); ++k) {
            if (f.size() == 4 && k == skip) continue;
            if (m < 3) cand[m++] = f.v[(s + k) % f.size()];
          }
          matches = cand == got;
        }
      }
      EXPECT_TRUE(matches) << "face " << fi << " triangle " << tri;
    }
  }
  return static_cast<int>(n);
}

GltfOptions demo_options() {
  GltfOptions o;
  o.name = "demo surface";
  o.extras = {{"step", 12}, {"metrics", {{"area", 1.5}, {"volume", 0.25}}}};
  return o;
}

// --- Structure and content ---------------------------------------------------------------------

TEST(GltfGlb, ContainerAndDocument) {
  const Tessellation t = hybrid();
  const Glb g = parse_glb(write_glb(t, demo_options()));
  const json& d = g.doc;
  EXPECT_EQ(d["asset"]["version"], "2.0");
  EXPECT_EQ(d["asset"]["generator"].get<std::string>().rfind("Subflow ", 0), 0u);
  EXPECT_EQ(d["asset"]["extras"]["name"], "demo surface");
  EXPECT_EQ(d["asset"]["extras"]["step"], 12);
  EXPECT_EQ(d["asset"]["extras"]["metrics"]["area"], 1.5);
  EXPECT_EQ(d["scene"], 0);
  EXPECT_EQ(d["scenes"][0]["nodes"], json::array({0}));
  EXPECT_EQ(d["nodes"][0]["mesh"], 0);
  ASSERT_EQ(d["meshes"].size(), 1u);
  ASSERT_EQ(d["buffers"].size(), 1u);
  EXPECT_EQ(d["buffers"][0]["byteLength"], g.bin.size());
  EXPECT_FALSE(d["buffers"][0].contains("uri"));
  for (const json& v : d["bufferViews"]) {
    EXPECT_EQ(v["byteOffset"].get<int>() % 4, 0);
    EXPECT_TRUE(v["target"] == 34962 || v["target"] == 34963);
    EXPECT_FALSE(v.contains("byteStride"));
  }

  const json& prims = d["meshes"][0]["primitives"];
  ASSERT_EQ(prims.size(), 2u);
  ASSERT_EQ(d["materials"].size(), 2u);
  const json& tri_mat = d["materials"][prims[0]["material"].get<int>()];
  const json& quad_mat = d["materials"][prims[1]["material"].get<int>()];
  EXPECT_EQ(tri_mat["name"], "triangle patches");
  EXPECT_EQ(quad_mat["name"], "quad patches");
  EXPECT_EQ(tri_mat["pbrMetallicRoughness"]["baseColorFactor"], json::array({0.95, 0.8, 0.1, 1.0}));
  EXPECT_EQ(quad_mat["pbrMetallicRoughness"]["baseColorFactor"], json::array({0.6, 0.6, 0.6, 1.0}));
  for (const json* m : {&tri_mat, &quad_mat}) {
    EXPECT_EQ((*m)["pbrMetallicRoughness"]["metallicFactor"], 0.0);
    EXPECT_NEAR((*m)["pbrMetallicRoughness"]["roughnessFactor"].get<double>(), 0.6, 1e-12);
    EXPECT_EQ((*m)["doubleSided"], true);
  }

  // 2x2 quads use all 9 grid vertices; 3 triangles use the right column (3) and the apexes (2).
  EXPECT_EQ(check_primitive(g, prims[0], t, false), 5);
  EXPECT_EQ(check_primitive(g, prims[1], t, true), 9);
  for (const json& p : prims) {
    EXPECT_TRUE(p["attributes"].contains("_MEAN_CURVATURE"));
    const json& ia = d["accessors"][p["indices"].get<int>()];
    EXPECT_EQ(ia["componentType"], 5123) << "uint16 when the indices fit";
    const json& pa = d["accessors"][p["attributes"]["POSITION"].get<int>()];
    EXPECT_EQ(d["accessors"][p["attributes"]["NORMAL"].get<int>()]["count"], pa["count"]);
    EXPECT_EQ(d["accessors"][p["attributes"]["_MEAN_CURVATURE"].get<int>()]["count"], pa["count"]);
  }
  EXPECT_EQ(d["accessors"][prims[0]["indices"].get<int>()]["count"], 9);
  EXPECT_EQ(d["accessors"][prims[1]["indices"].get<int>()]["count"], 24);
}

TEST(GltfGlb, MeanCurvatureOnlyWhenGiven) {
  const Tessellation t = hybrid(3, 2, false);
  const Glb g = parse_glb(write_glb(t, {}));
  const json& prims = g.doc["meshes"][0]["primitives"];
  ASSERT_EQ(prims.size(), 2u);
  for (const json& p : prims) {
    EXPECT_FALSE(p["attributes"].contains("_MEAN_CURVATURE"));
    EXPECT_EQ(p["attributes"].size(), 2u);
  }
  EXPECT_EQ(g.doc["accessors"].size(), 6u);
  check_primitive(g, prims[0], t, false);
  check_primitive(g, prims[1], t, true);
  EXPECT_EQ(g.doc["asset"]["extras"], json({{"name", ""}}));
}

TEST(GltfGlb, SingleKindGivesOnePrimitive) {
  for (bool quads : {false, true}) {
    const Tessellation t = only(quads, hybrid(3, 3));
    const Glb g = parse_glb(write_glb(t, demo_options()));
    const json& prims = g.doc["meshes"][0]["primitives"];
    ASSERT_EQ(prims.size(), 1u);
    ASSERT_EQ(g.doc["materials"].size(), 1u);
    EXPECT_EQ(g.doc["materials"][0]["name"], quads ? "quad patches" : "triangle patches");
    EXPECT_EQ(check_primitive(g, prims[0], t, quads), quads ? 16 : 7);
  }
}

TEST(GltfGlb, QuadsSplitAlongTheShorterDiagonal) {
  // Two rhombi: the first has the shorter diagonal b-d, the second a-c.
  Tessellation t;
  const double xy[8][2] = {{-2, 0}, {0, -1}, {2, 0}, {0, 1}, {4, -1}, {6, 0}, {4, 1}, {2.5, 0}};
  t.positions.resize(8, 3);
  t.normals.resize(8, 3);
  for (int i = 0; i < 8; ++i) {
    t.positions.row(i) << xy[i][0], xy[i][1], 0.0;
    t.normals.row(i) << 0.0, 0.0, 1.0;
  }
  t.faces = {Face::quad(0, 1, 2, 3), Face::quad(4, 5, 6, 7)};
  const Glb g = parse_glb(write_glb(t, {}));
  const json& p = g.doc["meshes"][0]["primitives"][0];
  check_primitive(g, p, t, true);  // orientation and coverage
  const std::vector<double> idx = read_accessor(g, p["indices"]);
  ASSERT_EQ(idx.size(), 12u);
  // Local vertices are numbered in order of first use, here 0..7 as in the input.
  auto has = [&](int tri, int v) {
    return idx[3 * tri] == v || idx[3 * tri + 1] == v || idx[3 * tri + 2] == v;
  };
  for (int tri : {0, 1}) EXPECT_TRUE(has(tri, 1) && has(tri, 3)) << "b-d diagonal in both halves";
  for (int tri : {2, 3}) EXPECT_TRUE(has(tri, 4) && has(tri, 6)) << "a-c diagonal in both halves";
}

TEST(GltfGlb, BadNormalsGetAUnitFallbackAndBadCurvatureZero) {
  Tessellation t = hybrid();
  t.normals.row(4).setZero();
  t.normals(5, 0) = NAN;
  t.mean_curvature[4] = NAN;
  const Glb g = parse_glb(write_glb(t, {}));
  for (const json& p : g.doc["meshes"][0]["primitives"]) {
    const std::vector<double> n = read_accessor(g, p["attributes"]["NORMAL"]);
    for (std::size_t i = 0; i < n.size(); i += 3) {
      EXPECT_TRUE(std::isfinite(n[i]) && std::isfinite(n[i + 1]) && std::isfinite(n[i + 2]));
      EXPECT_NEAR(n[i] * n[i] + n[i + 1] * n[i + 1] + n[i + 2] * n[i + 2], 1.0, 1e-6);
    }
    for (double h : read_accessor(g, p["attributes"]["_MEAN_CURVATURE"])) EXPECT_TRUE(std::isfinite(h));
  }
}

TEST(GltfGlb, LargePrimitiveUsesUint32Indices) {
  Tessellation t = only(true, hybrid(260, 260, false));  // 261^2 = 68121 vertices > 65535
  const Glb g = parse_glb(write_glb(t, {}));
  const json& p = g.doc["meshes"][0]["primitives"][0];
  EXPECT_EQ(g.doc["accessors"][p["attributes"]["POSITION"].get<int>()]["count"], 261 * 261);
  EXPECT_EQ(g.doc["accessors"][p["indices"].get<int>()]["componentType"], 5125);
  const std::vector<double> idx = read_accessor(g, p["indices"]);
  EXPECT_EQ(idx.size(), 6u * 260 * 260);
  EXPECT_EQ(*std::max_element(idx.begin(), idx.end()), 261.0 * 261 - 1);
}

TEST(GltfGlb, RejectsUnusableInput) {
  EXPECT_THROW((void)write_glb(Tessellation{}, {}), std::invalid_argument);
  Tessellation no_faces = hybrid();
  no_faces.faces.clear();
  EXPECT_THROW((void)write_glb(no_faces, {}), std::invalid_argument);
  EXPECT_THROW((void)write_gltf(no_faces, {}), std::invalid_argument);
  Tessellation bad_index = hybrid();
  bad_index.faces.push_back(Face::tri(0, 1, 99));
  EXPECT_THROW((void)write_glb(bad_index, {}), std::invalid_argument);
  Tessellation non_finite = hybrid();
  non_finite.positions(3, 1) = INFINITY;
  EXPECT_THROW((void)write_glb(non_finite, {}), std::invalid_argument);
  GltfOptions not_object;
  not_object.extras = json::array({1, 2});
  EXPECT_THROW((void)write_glb(hybrid(), not_object), std::invalid_argument);
}

TEST(GltfEmbedded, Base64BufferEqualsGlbBinChunk) {
  const Tessellation t = hybrid(3, 2);
  const Glb g = parse_glb(write_glb(t, demo_options()));
  json d = json::parse(write_gltf(t, demo_options()));
  const std::string uri = d["buffers"][0]["uri"];
  const std::string prefix = "data:application/octet-stream;base64,";
  ASSERT_EQ(uri.rfind(prefix, 0), 0u);
  const std::vector<std::uint8_t> bytes = base64_decode(uri.substr(prefix.size()));
  EXPECT_EQ(bytes, g.bin);
  EXPECT_EQ(d["buffers"][0]["byteLength"], bytes.size());
  d["buffers"][0].erase("uri");
  EXPECT_EQ(d, g.doc) << "same document apart from the uri";
}

TEST(GltfEmbedded, Base64OfEveryTailLength) {
  // Buffers are 4-byte multiples but not 3-byte ones: cover the encoder's 0-, 1- and 2-byte tails.
  std::set<std::size_t> tails;
  for (int ny = 1; ny <= 6; ++ny) {
    const Tessellation t = only(false, hybrid(1, ny));
    const Glb g = parse_glb(write_glb(t, {}));
    const std::string uri = json::parse(write_gltf(t, {}))["buffers"][0]["uri"];
    EXPECT_EQ(base64_decode(uri.substr(uri.find(',') + 1)), g.bin) << ny;
    tails.insert(g.bin.size() % 3);
  }
  EXPECT_EQ(tails.size(), 3u);
}

// --- File formats by extension -----------------------------------------------------------------

TEST(GltfFiles, FormatFromExtension) {
  EXPECT_EQ(format_from_extension("out.glb"), OutputFormat::Glb);
  EXPECT_EQ(format_from_extension("dir.x/OUT.GLTF"), OutputFormat::Gltf);
  EXPECT_EQ(format_from_extension("/tmp/a.b.Obj"), OutputFormat::Obj);
  EXPECT_THROW(format_from_extension("out.stl"), std::invalid_argument);
  EXPECT_THROW(format_from_extension("out"), std::invalid_argument);
  EXPECT_THROW(format_from_extension("dir.glb/out"), std::invalid_argument);
  EXPECT_THROW(format_from_extension("out.glb.bak"), std::invalid_argument);
  for (OutputFormat f : {OutputFormat::Glb, OutputFormat::Gltf, OutputFormat::Obj}) {
    EXPECT_EQ(format_from_extension(std::string("x.") + extension(f)), f);
  }
  EXPECT_STREQ(media_type(OutputFormat::Glb), "model/gltf-binary");
  EXPECT_STREQ(media_type(OutputFormat::Gltf), "model/gltf+json");
  EXPECT_STREQ(media_type(OutputFormat::Obj), "model/obj");
}

std::filesystem::path output_dir() {
  const std::filesystem::path dir = std::filesystem::path(SUBFLOW_BINARY_DIR) / "test-output";
  std::filesystem::create_directories(dir);
  return dir;
}

std::vector<std::uint8_t> read_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(GltfFiles, WriteSurfaceFilePicksTheFormat) {
  const Tessellation t = hybrid();
  const std::filesystem::path dir = output_dir();
  write_surface_file((dir / "gltf_test_pick.GLB").string(), t, demo_options());
  EXPECT_EQ(read_bytes(dir / "gltf_test_pick.GLB"), write_glb(t, demo_options()));
  write_surface_file((dir / "gltf_test_pick.gltf").string(), t, demo_options());
  const std::vector<std::uint8_t> gltf = read_bytes(dir / "gltf_test_pick.gltf");
  EXPECT_EQ(std::string(gltf.begin(), gltf.end()), write_gltf(t, demo_options()));
  write_surface_file((dir / "gltf_test_pick.obj").string(), t, demo_options());
  EXPECT_EQ(read_obj_file((dir / "gltf_test_pick.obj").string()).faces, t.faces);

  EXPECT_THROW(write_surface_file((dir / "gltf_test_pick.stl").string(), t, {}), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(dir / "gltf_test_pick.stl"));
  EXPECT_THROW(write_surface_file((dir / "no-such-dir" / "x.glb").string(), t, {}), std::runtime_error);
}

// --- Khronos glTF-Validator --------------------------------------------------------------------

struct ValidatorRun {
  int status = -1;
  std::string output;
};

ValidatorRun run_validator(const std::vector<std::string>& files) {
  std::string cmd = "node '" SUBFLOW_SOURCE_DIR "/scripts/validate-gltf.mjs'";
  for (const std::string& f : files) cmd += " '" + f + "'";
  cmd += " 2>&1";
  ValidatorRun run;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return run;
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, pipe)) run.output.append(buf, n);
  const int raw = pclose(pipe);
  run.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return run;
}

TEST(GltfValidator, KhronosValidatorFindsNoErrors) {
  ASSERT_TRUE(std::filesystem::exists(SUBFLOW_SOURCE_DIR "/scripts/node_modules/gltf-validator"))
      << "gltf-validator missing: run scripts/setup";
  const std::filesystem::path dir = output_dir();
  const GltfOptions opt = demo_options();
  const std::vector<std::pair<std::string, Tessellation>> cases = {
      {"hybrid_curvature", hybrid(3, 2)},
      {"hybrid_plain", hybrid(3, 2, false)},
      {"quads_only", only(true, hybrid(3, 3))},
      {"triangles_only", only(false, hybrid(2, 4))},
  };
  std::vector<std::string> files;
  for (const auto& [name, t] : cases) {
    for (const char* ext : {"glb", "gltf"}) {
      files.push_back((dir / ("gltf_test_" + name + "." + ext)).string());
      write_surface_file(files.back(), t, opt);
    }
  }
  files.push_back((dir / "gltf_test_uint32.glb").string());
  write_surface_file(files.back(), only(true, hybrid(260, 260)), opt);

  const ValidatorRun run = run_validator(files);
  std::printf("%s", run.output.c_str());  // the per-file summaries, warnings included
  EXPECT_EQ(run.status, 0) << run.output;
  for (const std::string& f : files) {
    EXPECT_NE(run.output.find(f + ": valid errors=0 "), std::string::npos) << f << "\n" << run.output;
  }
}

TEST(GltfValidator, KhronosValidatorRejectsABrokenFile) {
  // The check above must be able to fail: a wrong POSITION max is an error for the validator.
  json d = json::parse(write_gltf(hybrid(), {}));
  d["accessors"][0]["max"][0] = 100.0;
  const std::string path = (output_dir() / "gltf_test_broken.gltf").string();
  std::ofstream(path) << d.dump();
  const ValidatorRun run = run_validator({path});
  EXPECT_EQ(run.status, 1) << run.output;
  EXPECT_NE(run.output.find("INVALID"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("ACCESSOR_MAX_MISMATCH"), std::string::npos) << run.output;
}

}  // namespace
}  // namespace subflow
