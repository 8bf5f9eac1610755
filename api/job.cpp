#include "api/job.h"

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <cstdint>
#include <utility>

#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/io/obj.h"
#include "engine/mesh/build_topology.h"

namespace subflow {
namespace {

using nlohmann::json;

// --- Enum names ----------------------------------------------------------------------------

template <class E>
struct EnumName {
  std::string_view name;
  E value;
};

constexpr std::array<EnumName<FlowType>, 3> kFlowTypes{
    {{"none", FlowType::None}, {"mean_curvature", FlowType::MeanCurvature}, {"willmore", FlowType::Willmore}}};
constexpr std::array<EnumName<StopRule>, 2> kStopRules{{{"energy", StopRule::Energy}, {"displacement", StopRule::Displacement}}};
constexpr std::array<EnumName<OutputFormat>, 3> kFormats{
    {{"glb", OutputFormat::Glb}, {"gltf", OutputFormat::Gltf}, {"obj", OutputFormat::Obj}}};
constexpr std::array<EnumName<SurfaceKind>, 2> kSurfaces{{{"limit", SurfaceKind::Limit}, {"control", SurfaceKind::Control}}};

template <class E, std::size_t N>
std::string_view name_of(const std::array<EnumName<E>, N>& table, E value) {
  for (const auto& entry : table)
    if (entry.value == value) return entry.name;
  return "?";
}

template <class E, std::size_t N>
std::optional<E> value_of(const std::array<EnumName<E>, N>& table, std::string_view name) {
  for (const auto& entry : table)
    if (entry.name == name) return entry.value;
  return std::nullopt;
}

// --- JSON pointers (RFC 6901) --------------------------------------------------------------

std::string child(const std::string& pointer, std::string_view key) {
  std::string out = pointer + "/";
  for (char c : key) {
    if (c == '~') out += "~0";
    else if (c == '/') out += "~1";
    else out += c;
  }
  return out;
}

std::string child(const std::string& pointer, std::size_t index) { return pointer + "/" + std::to_string(index); }

std::string in_quotes(std::string_view s) { return "\"" + std::string(s) + "\""; }

// --- Schema pass ---------------------------------------------------------------------------

/// What a value is, for "must be X, got Y" messages: scalars verbatim, containers by kind.
std::string got(const json& v) {
  switch (v.type()) {
    case json::value_t::object: return "an object";
    case json::value_t::array: return "an array";
    case json::value_t::string: return "a string";
    case json::value_t::null: return "null";
    default: return v.dump();
  }
}

[[noreturn]] void invalid(const std::string& pointer, std::string detail) {
  throw ProblemError(invalid_job(pointer, std::move(detail)));
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

/// The detail for an unknown member `key` of the object at `pointer` ("did you mean" for typos).
std::string unknown_field_detail(const std::string& key, const std::string& pointer, const std::vector<std::string>& allowed) {
  std::string detail = "unknown field " + in_quotes(key) + (pointer.empty() ? " at the top level" : " in " + pointer);
  std::string best;
  std::size_t best_distance = 3;  // suggest only near misses (typos)
  for (const std::string& name : allowed)
    if (const std::size_t d = edit_distance(key, name); d < best_distance) best = name, best_distance = d;
  if (!best.empty()) detail += "; did you mean " + in_quotes(best) + "?";
  detail += " (accepted:";
  for (std::size_t i = 0; i < allowed.size(); ++i) detail += (i ? ", " : " ") + allowed[i];
  return detail + ")";
}

const json* member(const json& object, std::string_view key) {
  const auto it = object.find(key);
  return it == object.end() ? nullptr : &*it;
}

const json& array(const json& v, const std::string& pointer) {
  if (!v.is_array()) invalid(pointer, "must be an array, got " + got(v));
  return v;
}

double number(const json& v, const std::string& pointer) {
  if (!v.is_number()) invalid(pointer, "must be a number, got " + got(v));
  const double d = v.get<double>();
  if (!std::isfinite(d)) invalid(pointer, "must be a finite number");
  return d;
}

double positive(const json& v, const std::string& pointer) {
  const double d = number(v, pointer);
  if (!(d > 0)) invalid(pointer, "must be > 0, got " + v.dump());
  return d;
}

/// The value of a JSON Schema "integer" (a number with zero fractional part, so 3.0 counts),
/// saturated to the int64 range; nullopt for anything else.
std::optional<std::int64_t> integer_value(const json& v) {
  if (v.is_number_unsigned()) {
    const auto u = v.get<std::uint64_t>();
    return u > static_cast<std::uint64_t>(INT64_MAX) ? INT64_MAX : static_cast<std::int64_t>(u);
  }
  if (v.is_number_integer()) return v.get<std::int64_t>();
  if (v.is_number_float()) {
    const double d = v.get<double>();
    if (!std::isfinite(d) || d != std::floor(d)) return std::nullopt;
    if (d >= 9.2e18) return INT64_MAX;
    if (d <= -9.2e18) return INT64_MIN;
    return static_cast<std::int64_t>(d);
  }
  return std::nullopt;
}

int integer(const json& v, const std::string& pointer, int lo, int hi = INT_MAX) {
  const auto i = integer_value(v);
  if (!i) invalid(pointer, "must be an integer, got " + got(v));
  if (*i < lo || *i > hi)
    invalid(pointer, (hi == INT_MAX ? "must be >= " + std::to_string(lo)
                                    : "must be between " + std::to_string(lo) + " and " + std::to_string(hi)) +
                         ", got " + v.dump());
  return static_cast<int>(*i);
}

bool boolean(const json& v, const std::string& pointer) {
  if (!v.is_boolean()) invalid(pointer, "must be true or false, got " + got(v));
  return v.get<bool>();
}

const std::string& string(const json& v, const std::string& pointer) {
  if (!v.is_string()) invalid(pointer, "must be a string, got " + got(v));
  return v.get_ref<const std::string&>();
}

template <class E, std::size_t N>
E enumerated(const json& v, const std::string& pointer, const std::array<EnumName<E>, N>& table) {
  std::string names;
  for (std::size_t i = 0; i < N; ++i) names += (i ? ", " : "") + in_quotes(table[i].name);
  if (!v.is_string()) invalid(pointer, "must be one of " + names + ", got " + got(v));
  const auto value = value_of(table, v.get_ref<const std::string&>());
  if (!value) invalid(pointer, "must be one of " + names + ", got " + v.dump());
  return *value;
}

/// Length in Unicode code points (JSON Schema maxLength), counting UTF-8 lead bytes.
std::size_t code_points(const std::string& s) {
  return static_cast<std::size_t>(std::count_if(s.begin(), s.end(), [](char c) { return (c & 0xC0) != 0x80; }));
}

/// One schema pass over a job document. It goes on after a violation, so that a client learns
/// of every mistake at once: each member is read under attempt(), which records the violation
/// and moves on to the next member (a member in error keeps its default). Geometry problems met
/// on the way (they are 422, not 400) are remembered, not thrown, so that every schema
/// violation is reported first.
class JobReader {
 public:
  explicit JobReader(const JobLimits& limits) : limits_(limits) {}

  Job read(const json& body) {
    Job job;
    attempt([&] { check_object(body, "", ""); });
    if (!body.is_object()) return job;
    attempt_member(body, "name", [&](const json& v) {
      job.name = string(v, "/name");
      if (const std::size_t n = code_points(job.name); n > 200)
        invalid("/name", "must be at most 200 characters, got " + std::to_string(n));
    });
    attempt([&] {
      const json* mesh = member(body, "mesh");
      if (!mesh) invalid("/mesh", "missing required field \"mesh\"");
      read_mesh(*mesh, job.mesh);
    });
    attempt_member(body, "curves", [&](const json& v) {
      const json& curves = array(v, "/curves");
      if (curves.size() > limits_.max_curves)
        too_large("/curves", "the job has " + std::to_string(curves.size()) + " curves; this server accepts at most " +
                                 std::to_string(limits_.max_curves));
      for (std::size_t c = 0; c < curves.size(); ++c)
        attempt([&] { job.mesh.curves.push_back(read_curve(curves[c], child("/curves", c))); });
    });
    attempt_member(body, "corners", [&](const json& v) {
      const json& corners = array(v, "/corners");
      for (std::size_t i = 0; i < corners.size(); ++i) {
        const std::string pointer = child("/corners", i);
        attempt([&] { job.mesh.corners.push_back(index(corners[i], pointer, pointer, "corner")); });
      }
    });
    attempt_member(body, "flow", [&](const json& v) { job.flow = read_flow(v); });
    attempt_member(body, "output", [&](const json& v) { job.output = read_output(v); });
    return job;
  }

  /// Every schema violation found (400), in document order; empty if none.
  const std::vector<Problem>& violations() const { return violations_; }
  /// The first geometry problem seen during read(), if any.
  const std::optional<Problem>& geometry() const { return geometry_; }

 private:
  /// At most this many violations are listed: past it, the client has enough to go on and a
  /// document of a million bad values must not cost a million messages.
  static constexpr std::size_t kMaxViolations = 50;

  /// Runs `read`; a schema violation it throws is recorded and reading goes on. A problem that
  /// is not a schema violation (a size limit) ends the pass at once.
  template <class Read>
  void attempt(Read&& read) {
    try {
      read();
    } catch (const ProblemError& e) {
      if (e.problem().status != 400 || e.problem().type != invalid_job("", "").type) throw;
      if (violations_.size() >= kMaxViolations) throw too_many();
      violations_.push_back(e.problem());
    }
  }

  template <class Read>
  void attempt_member(const json& object, std::string_view key, Read&& read) {
    if (const json* v = member(object, key)) attempt([&] { read(*v); });
  }

  ProblemError too_many() const {
    Problem first = violations_.front();
    for (const Problem& p : violations_) first.errors.push_back({p.pointer.value_or(""), p.detail});
    first.errors.push_back({"", "more than " + std::to_string(kMaxViolations) + " violations; the rest are not listed"});
    return ProblemError(std::move(first));
  }

  [[noreturn]] static void too_large(std::string pointer, std::string detail) {
    throw ProblemError(limit_exceeded(std::move(pointer), std::move(detail)));
  }

  /// `v` must be an object whose members all appear in job_object_fields().at(pattern); every
  /// unknown member is a violation of its own.
  void check_object(const json& v, const std::string& pointer, const std::string& pattern) {
    if (!v.is_object()) invalid(pointer, "must be an object, got " + got(v));
    const std::vector<std::string>& allowed = job_object_fields().at(pattern);
    for (const auto& item : v.items()) {
      const std::string& key = item.key();  // not a structured binding: clang 14 cannot capture those
      if (std::find(allowed.begin(), allowed.end(), key) == allowed.end())
        attempt([&] { invalid(child(pointer, key), unknown_field_detail(key, pointer, allowed)); });
    }
  }

  void defer(std::string pointer, std::string detail) {
    if (!geometry_) geometry_ = unusable_geometry(std::move(pointer), std::move(detail));
  }

  /// A vertex index: must be an integer (else 400). One outside the int range cannot name a
  /// vertex: a deferred 422 at `geometry_pointer`, like any other index out of range.
  int index(const json& v, const std::string& pointer, const std::string& geometry_pointer, const char* what) {
    const auto i = integer_value(v);
    if (!i) invalid(pointer, "must be an integer (a 0-based vertex index), got " + got(v));
    if (*i < INT_MIN || *i > INT_MAX) {
      defer(geometry_pointer, std::string(what) + " refers to vertex " + v.dump() + ", which does not exist");
      return -1;
    }
    return static_cast<int>(*i);
  }

  /// Three numbers. Non-finite values are not refused here: they are geometry (422), found by
  /// build_topology with the vertex or co-normal named.
  static Eigen::Vector3d vec3(const json& v, const std::string& pointer) {
    if (!v.is_array()) invalid(pointer, "must be an array of 3 numbers, got " + got(v));
    if (v.size() != 3) invalid(pointer, "must be an array of 3 numbers, got " + std::to_string(v.size()) + " elements");
    Eigen::Vector3d p;
    for (int k = 0; k < 3; ++k) {
      if (!v[k].is_number()) invalid(child(pointer, k), "must be a number, got " + got(v[k]));
      p[k] = v[k].get<double>();
    }
    return p;
  }

  /// A mesh larger than the server accepts is refused before anything of its size is built.
  void check_mesh_size(std::size_t vertices, std::size_t faces, const std::string& vertices_pointer,
                       const std::string& faces_pointer) const {
    if (vertices > limits_.max_vertices)
      too_large(vertices_pointer, "the mesh has " + std::to_string(vertices) + " vertices; this server accepts at most " +
                                      std::to_string(limits_.max_vertices));
    if (faces > limits_.max_faces)
      too_large(faces_pointer, "the mesh has " + std::to_string(faces) + " faces; this server accepts at most " +
                                   std::to_string(limits_.max_faces));
  }

  void read_mesh(const json& v, ControlMesh& mesh) {
    check_object(v, "/mesh", "/mesh");
    const json* vertices = member(v, "vertices");
    const json* faces = member(v, "faces");
    const json* obj = member(v, "obj");
    if (obj && (vertices || faces)) invalid("/mesh/obj", "give the mesh either as vertices + faces or as obj, not both");
    if (obj) {
      const std::string& text = string(*obj, "/mesh/obj");
      try {
        mesh = read_obj(text, "/mesh/obj");
      } catch (const InvalidInputError& e) {
        defer(e.pointer(), e.what());
      }
      check_mesh_size(static_cast<std::size_t>(mesh.positions.rows()), mesh.faces.size(), "/mesh/obj", "/mesh/obj");
      return;
    }
    if (!vertices && !faces) invalid("/mesh", "the mesh needs \"vertices\" and \"faces\", or \"obj\"");
    if (!vertices) invalid("/mesh/vertices", "missing: \"faces\" need \"vertices\"");
    if (!faces) invalid("/mesh/faces", "missing: \"vertices\" need \"faces\"");

    const json& vs = array(*vertices, "/mesh/vertices");
    const json& fs = array(*faces, "/mesh/faces");
    check_mesh_size(vs.size(), fs.size(), "/mesh/vertices", "/mesh/faces");
    mesh.positions.setZero(static_cast<Eigen::Index>(vs.size()), 3);
    for (std::size_t i = 0; i < vs.size(); ++i)
      attempt([&] { mesh.positions.row(static_cast<Eigen::Index>(i)) = vec3(vs[i], child("/mesh/vertices", i)).transpose(); });

    mesh.faces.reserve(fs.size());
    for (std::size_t f = 0; f < fs.size(); ++f) {
      const std::string pointer = child("/mesh/faces", f);
      if (!fs[f].is_array()) {
        attempt([&] { (void)array(fs[f], pointer); });
        mesh.faces.push_back(Face::tri(0, 1, 2));  // a stand-in, never used: the violation is thrown first
        continue;
      }
      const json& face = fs[f];
      Face out;
      const std::string what = "face " + std::to_string(f);
      for (std::size_t k = 0; k < face.size(); ++k) {
        int i = 0;
        attempt([&] { i = index(face[k], child(pointer, k), pointer, what.c_str()); });
        // Face marks a triangle by v[3] == -1, so a negative index must not reach it.
        if (i < 0)
          defer(pointer, what + " refers to vertex " + face[k].dump() + ", which does not exist (indices are 0-based)");
        if (k < 4) out.v[k] = i;
      }
      // A face of other than 3 or 4 vertices is well-formed JSON of the right types, and
      // API.md lists face shapes among the geometry problems, so it is a 422 at the face
      // (like a repeated vertex), not a 400 schema violation.
      if (face.size() != 3 && face.size() != 4) {
        defer(pointer, "face " + std::to_string(f) + " has " + std::to_string(face.size()) +
                           " vertices; faces are triangles or quads (3 or 4 vertices)");
        out = Face::tri(0, 1, 2);  // a stand-in, never used: the deferred problem is thrown first
      }
      mesh.faces.push_back(out);
    }
  }

  FeatureCurve read_curve(const json& v, const std::string& pointer) {
    check_object(v, pointer, "/curves/*");
    FeatureCurve curve;
    const json* vertices = member(v, "vertices");
    if (!vertices) invalid(child(pointer, "vertices"), "missing required field \"vertices\"");
    const std::string vp = child(pointer, "vertices");
    const json& cv = array(*vertices, vp);
    for (std::size_t i = 0; i < cv.size(); ++i) curve.vertices.push_back(index(cv[i], child(vp, i), child(vp, i), "curve vertex"));
    if (const json* c = member(v, "closed")) curve.closed = boolean(*c, child(pointer, "closed"));
    for (auto [name, out] : {std::pair{"conormals", &curve.conormals}, std::pair{"conormals_right", &curve.conormals_right}}) {
      const json* n = member(v, name);
      if (!n) continue;
      const std::string np = child(pointer, name);
      const json& normals = array(*n, np);
      for (std::size_t i = 0; i < normals.size(); ++i) out->push_back(vec3(normals[i], child(np, i)));
    }
    return curve;
  }

  FlowOptions read_flow(const json& v) {
    check_object(v, "/flow", "/flow");
    FlowOptions flow;
    attempt_member(v, "type", [&](const json& x) { flow.type = enumerated(x, "/flow/type", kFlowTypes); });
    attempt_member(v, "time_step", [&](const json& x) { flow.time_step = positive(x, "/flow/time_step"); });
    attempt_member(v, "max_steps", [&](const json& x) { flow.max_steps = integer(x, "/flow/max_steps", 0); });
    attempt_member(v, "tolerance", [&](const json& x) { flow.tolerance = positive(x, "/flow/tolerance"); });
    attempt_member(v, "stop", [&](const json& x) { flow.stop = enumerated(x, "/flow/stop", kStopRules); });
    attempt_member(v, "quadrature_epsilon", [&](const json& x) { flow.quadrature_epsilon = positive(x, "/flow/quadrature_epsilon"); });
    // ENGINE.md §4 caps k at 4; k >= 1 for flows is the engine's rule, not the format's.
    attempt_member(v, "quadrature_level", [&](const json& x) { flow.quadrature_level = integer(x, "/flow/quadrature_level", 0, 4); });
    attempt_member(v, "tangential_relaxation", [&](const json& x) {
      const double r = number(x, "/flow/tangential_relaxation");
      if (!(r >= 0 && r <= 1)) invalid("/flow/tangential_relaxation", "must be in [0, 1], got " + x.dump());
      flow.tangential_relaxation = r;
    });
    attempt_member(v, "regularization", [&](const json& r) {
      const std::string p = "/flow/regularization";
      check_object(r, p, p);
      RegularizationOptions& reg = flow.regularization;
      attempt_member(r, "enabled", [&](const json& x) { reg.enabled = boolean(x, p + "/enabled"); });
      attempt_member(r, "every", [&](const json& x) { reg.every = integer(x, p + "/every", 1); });
      attempt_member(r, "time_step", [&](const json& x) { reg.time_step = positive(x, p + "/time_step"); });
      attempt_member(r, "max_iterations", [&](const json& x) { reg.max_iterations = integer(x, p + "/max_iterations", 0); });
    });
    return flow;
  }

  OutputOptions read_output(const json& v) {
    check_object(v, "/output", "/output");
    OutputOptions output;
    attempt_member(v, "format", [&](const json& x) { output.format = enumerated(x, "/output/format", kFormats); });
    attempt_member(v, "surface", [&](const json& x) { output.surface = enumerated(x, "/output/surface", kSurfaces); });
    attempt_member(v, "level", [&](const json& x) { output.level = integer(x, "/output/level", 0, 6); });
    return output;
  }

  const JobLimits& limits_;
  std::vector<Problem> violations_;
  std::optional<Problem> geometry_;
};

// --- Text to DOM ---------------------------------------------------------------------------

/// Builds the DOM like json::parse, but knows the JSON pointer of the value being read, so a
/// number that overflows a double or a syntax error is blamed on its place, refuses duplicate
/// members (json::parse keeps the last one silently) and refuses nesting deeper than
/// `max_depth` as soon as it is reached. The pointer is built only when a problem needs it: a
/// pointer string kept per open container made a deep or long-keyed document cost memory
/// quadratic in its size (20,000 levels of `[` took 370 MB).
class DomBuilder final : public nlohmann::json_sax<json> {
 public:
  explicit DomBuilder(const JobLimits& limits) : max_depth_(limits.max_depth), max_bytes_(limits.max_document_bytes) {}

  json root;
  std::optional<Problem> problem;

  bool null() override { return put(nullptr); }
  bool boolean(bool b) override { return put(b); }
  bool number_integer(number_integer_t v) override { return put(v); }
  bool number_unsigned(number_unsigned_t v) override { return put(v); }
  bool number_float(number_float_t v, const string_t&) override { return put(v); }
  bool string(string_t& s) override { return put(std::move(s)); }
  bool binary(binary_t& b) override { return put(json::binary(std::move(b))); }

  bool start_object(std::size_t) override { return open(json::object()); }
  bool start_array(std::size_t) override { return open(json::array()); }
  bool end_object() override { return close(); }
  bool end_array() override { return close(); }

  bool key(string_t& k) override {
    Frame& top = stack_.back();
    if (top.node->contains(k)) {
      const std::string at = pointer_of(stack_.size());
      problem = invalid_job(child(at, k), "duplicate field " + in_quotes(k) + (at.empty() ? " at the top level" : " in " + at));
      return false;
    }
    top.key = std::move(k);
    return true;
  }

  bool parse_error(std::size_t position, const std::string& token, const nlohmann::json::exception& ex) override {
    std::string message = ex.what();
    if (const auto end = message.find("] "); message.starts_with("[json.exception.") && end != std::string::npos)
      message.erase(0, end + 2);
    if (ex.id == 406) {  // out_of_range.406: a number that overflows a double
      // Wherever it stands, even as a coordinate: it is not an I-JSON number (RFC 7493 §2.2),
      // and JSON Schema validators refuse it as well (ajv: not a number), so it is a schema
      // violation, not geometry.
      problem = invalid_job(value_pointer(), "the number " + quote_excerpt(token, 40) + " is too large for a double");
    } else {
      // The message quotes the bytes last read, which may be anything the client sent.
      problem = malformed_json("the body is not valid JSON (byte " + std::to_string(position) + "): " + quote_excerpt(message, 200),
                               value_pointer());
    }
    return false;
  }

 private:
  struct Frame {
    json* node;
    std::string key;  // objects: the member being read
  };

  /// The pointer of the container stack_[depth - 1] (depth 0: the whole document).
  std::string pointer_of(std::size_t depth) const {
    std::string out;
    for (std::size_t i = 1; i < depth; ++i) {
      const Frame& parent = stack_[i - 1];
      // A container being read is always the last value its parent received.
      out = parent.node->is_array() ? child(out, parent.node->size() - 1) : child(out, parent.key);
    }
    return out;
  }

  /// The pointer of the next value of the innermost open container.
  std::string value_pointer() const {
    if (stack_.empty()) return "";
    const Frame& top = stack_.back();
    const std::string at = pointer_of(stack_.size());
    return top.node->is_array() ? child(at, top.node->size()) : child(at, top.key);
  }

  json* place(json value) {
    if (stack_.empty()) {
      root = std::move(value);
      return &root;
    }
    Frame& top = stack_.back();
    if (top.node->is_array()) {
      top.node->push_back(std::move(value));
      return &top.node->back();
    }
    return &((*top.node)[top.key] = std::move(value));
  }

  /// Counts what a value costs in the DOM (a node, a container's allocation, a string's
  /// characters; measured: a 16 MB body of [0,0,0] triples became 330 MB) and refuses the
  /// document once the total passes the budget, before it is built any further.
  bool afford(std::size_t bytes) {
    bytes_ += bytes;
    if (bytes_ <= max_bytes_) return true;
    problem = limit_exceeded(value_pointer(), "the document needs more than " + std::to_string(max_bytes_ >> 20) +
                                                  " MiB of memory to read; this server accepts smaller jobs");
    return false;
  }

  bool put(json value) {
    if (!afford(sizeof(json) + (value.is_string() ? value.get_ref<const std::string&>().size() : 0))) return false;
    place(std::move(value));
    return true;
  }
  bool open(json container) {
    // A container: its node, the vector or map behind it, and the allocator's overhead.
    if (!afford(sizeof(json) + 64)) return false;
    if (stack_.size() >= max_depth_) {
      problem = invalid_job(value_pointer(), "the document nests deeper than " + std::to_string(max_depth_) +
                                                 " levels of arrays and objects (a job needs at most 5)");
      return false;
    }
    stack_.push_back({place(std::move(container)), {}});
    return true;
  }
  bool close() {
    stack_.pop_back();
    return true;
  }

  std::size_t max_depth_, max_bytes_, bytes_ = 0;
  std::vector<Frame> stack_;
};

json vec3_json(const Eigen::Vector3d& p) { return json::array({p.x(), p.y(), p.z()}); }

}  // namespace

const std::map<std::string, std::vector<std::string>>& job_object_fields() {
  static const std::map<std::string, std::vector<std::string>> fields = {
      {"", {"name", "mesh", "curves", "corners", "flow", "output"}},
      {"/mesh", {"vertices", "faces", "obj"}},
      {"/curves/*", {"vertices", "closed", "conormals", "conormals_right"}},
      {"/flow",
       {"type", "time_step", "max_steps", "tolerance", "stop", "quadrature_epsilon", "quadrature_level", "regularization",
        "tangential_relaxation"}},
      {"/flow/regularization", {"enabled", "every", "time_step", "max_iterations"}},
      {"/output", {"format", "surface", "level"}},
  };
  return fields;
}

Job parse_job(const nlohmann::json& body, const JobLimits& limits) {
  JobReader reader(limits);
  Job job = reader.read(body);
  if (const std::vector<Problem>& all = reader.violations(); !all.empty()) {
    Problem first = all.front();
    if (all.size() > 1)
      for (const Problem& p : all) first.errors.push_back({p.pointer.value_or(""), p.detail});
    throw ProblemError(std::move(first));
  }
  if (reader.geometry()) throw ProblemError(*reader.geometry());
  try {
    (void)build_topology(job.mesh);
  } catch (const InvalidInputError& e) {
    // A mesh given as OBJ text has no /mesh/vertices or /mesh/faces to point at.
    const bool from_obj = body.at("mesh").contains("obj");
    if (from_obj && (e.pointer().starts_with("/mesh/vertices") || e.pointer().starts_with("/mesh/faces")))
      throw ProblemError(unusable_geometry(
          "/mesh/obj", std::string(e.what()) + " (vertices and faces are numbered from 0 in the order of the OBJ's v and f lines)"));
    throw ProblemError(unusable_geometry(e.pointer(), e.what()));
  }
  return job;
}

Job parse_job_text(std::string_view text, const JobLimits& limits) {
  DomBuilder builder(limits);
  if (!json::sax_parse(text, &builder)) {
    if (builder.problem) throw ProblemError(*builder.problem);
    throw ProblemError(malformed_json("the body is not valid JSON"));
  }
  return parse_job(builder.root, limits);
}

nlohmann::json job_to_json(const Job& job) {
  const ControlMesh& mesh = job.mesh;
  json vertices = json::array();
  for (Eigen::Index i = 0; i < mesh.positions.rows(); ++i) vertices.push_back(vec3_json(mesh.positions.row(i).transpose()));
  json faces = json::array();
  for (const Face& face : mesh.faces) {
    json f = json::array();
    for (int k = 0; k < face.size(); ++k) f.push_back(face[k]);
    faces.push_back(std::move(f));
  }
  json curves = json::array();
  for (const FeatureCurve& curve : mesh.curves) {
    json conormals = json::array(), conormals_right = json::array();
    for (const auto& n : curve.conormals) conormals.push_back(vec3_json(n));
    for (const auto& n : curve.conormals_right) conormals_right.push_back(vec3_json(n));
    curves.push_back({{"vertices", curve.vertices},
                      {"closed", curve.closed},
                      {"conormals", std::move(conormals)},
                      {"conormals_right", std::move(conormals_right)}});
  }
  const FlowOptions& flow = job.flow;
  json flow_json = {
      {"type", to_string(flow.type)},
      {"time_step", flow.time_step},
      {"max_steps", flow.max_steps},
      {"tolerance", flow.tolerance},
      {"stop", to_string(flow.stop)},
      {"quadrature_epsilon", flow.quadrature_epsilon},
      {"regularization",
       {{"enabled", flow.regularization.enabled},
        {"every", flow.regularization.every},
        {"time_step", flow.regularization.time_step},
        {"max_iterations", flow.regularization.max_iterations}}},
      {"tangential_relaxation", flow.tangential_relaxation},
  };
  if (flow.quadrature_level) flow_json["quadrature_level"] = *flow.quadrature_level;
  return {
      {"name", job.name},
      {"mesh", {{"vertices", std::move(vertices)}, {"faces", std::move(faces)}}},
      {"curves", std::move(curves)},
      {"corners", mesh.corners},
      {"flow", std::move(flow_json)},
      {"output",
       {{"format", to_string(job.output.format)}, {"surface", to_string(job.output.surface)}, {"level", job.output.level}}},
  };
}

std::string_view to_string(FlowType type) { return name_of(kFlowTypes, type); }
std::string_view to_string(StopRule rule) { return name_of(kStopRules, rule); }
std::string_view to_string(OutputFormat format) { return name_of(kFormats, format); }
std::string_view to_string(SurfaceKind surface) { return name_of(kSurfaces, surface); }
std::optional<FlowType> flow_type_from_string(std::string_view name) { return value_of(kFlowTypes, name); }
std::optional<StopRule> stop_rule_from_string(std::string_view name) { return value_of(kStopRules, name); }
std::optional<OutputFormat> output_format_from_string(std::string_view name) { return value_of(kFormats, name); }
std::optional<SurfaceKind> surface_kind_from_string(std::string_view name) { return value_of(kSurfaces, name); }

}  // namespace subflow
