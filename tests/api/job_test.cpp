#include "api/job.h"

#include <gtest/gtest.h>

#include <limits>
#include <string>

namespace subflow {
namespace {

using nlohmann::json;

#define EXPECT_CONTAINS(text, word) \
  EXPECT_NE(std::string(text).find(word), std::string::npos) << "\"" << (text) << "\" lacks \"" << (word) << "\""

// A hybrid sheet in the z = 0 plane: one quad and two triangles, counter-clockwise from +z.
//   3 --- 2 --- 5
//   |  q  | t1 / |
//   0 --- 1 --- 4       (t0 = 1 4 5, t1 = 1 5 2)
json hybrid_mesh() {
  return {{"vertices", {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {2, 0, 0}, {2, 1, 0}}},
          {"faces", {{0, 1, 2, 3}, {1, 4, 5}, {1, 5, 2}}}};
}

json minimal_job() { return {{"mesh", hybrid_mesh()}}; }

json full_job() {
  return {
      {"name", "pavilion-roof"},
      {"mesh", hybrid_mesh()},
      {"curves",
       {{{"vertices", {0, 1, 4}}, {"conormals", {{0, 0, 1}, {0, 0, 0}, {0, 0.6, 0.8}}}},
        {{"vertices", {1, 2}}, {"closed", false}, {"conormals", {{0, 1, 0}, {0, 1, 0}}}, {"conormals_right", {{0, -1, 0}, {0, -1, 0}}}}}},
      {"corners", {0, 4}},
      {"flow",
       {{"type", "willmore"},
        {"time_step", 0.005},
        {"max_steps", 50},
        {"tolerance", 1e-6},
        {"stop", "displacement"},
        {"quadrature_epsilon", 1e-3},
        {"quadrature_level", 2},
        {"regularization", {{"enabled", true}, {"every", 3}, {"time_step", 0.5}, {"max_iterations", 4}}}}},
      {"output", {{"format", "gltf"}, {"surface", "control"}, {"level", 5}}},
  };
}

std::optional<Problem> problem_of(const json& body) {
  try {
    (void)parse_job(body);
  } catch (const ProblemError& e) {
    return e.problem();
  }
  return std::nullopt;
}

std::optional<Problem> problem_of_text(std::string_view text) {
  try {
    (void)parse_job_text(text);
  } catch (const ProblemError& e) {
    return e.problem();
  }
  return std::nullopt;
}

#define EXPECT_PROBLEM(problem, status_, pointer_, word)                                  \
  do {                                                                                    \
    const std::optional<Problem> p_ = (problem);                                          \
    ASSERT_TRUE(p_.has_value()) << "the job was accepted";                                \
    EXPECT_EQ(p_->status, status_) << p_->detail;                                         \
    EXPECT_EQ(p_->pointer, pointer_) << p_->detail;                                       \
    EXPECT_CONTAINS(p_->detail, word);                                             \
    EXPECT_EQ(p_->type, (status_) == 422 ? "https://subflow.dev/problems/unusable-geometry" \
                                         : "https://subflow.dev/problems/invalid-job");   \
  } while (0)

// --- Valid jobs ----------------------------------------------------------------------------

TEST(ParseJob, FullHybridJob) {
  const Job job = parse_job(full_job());
  EXPECT_EQ(job.name, "pavilion-roof");
  ASSERT_EQ(job.mesh.num_vertices(), 6);
  EXPECT_EQ(job.mesh.positions(5, 0), 2.0);
  EXPECT_EQ(job.mesh.positions(5, 1), 1.0);
  ASSERT_EQ(job.mesh.num_faces(), 3);
  EXPECT_EQ(job.mesh.faces[0], Face::quad(0, 1, 2, 3));
  EXPECT_EQ(job.mesh.faces[2], Face::tri(1, 5, 2));
  ASSERT_EQ(job.mesh.curves.size(), 2u);
  EXPECT_EQ(job.mesh.curves[0].vertices, (std::vector<int>{0, 1, 4}));
  EXPECT_FALSE(job.mesh.curves[0].closed);
  ASSERT_EQ(job.mesh.curves[0].conormals.size(), 3u);
  EXPECT_EQ(job.mesh.curves[0].conormals[2], Eigen::Vector3d(0, 0.6, 0.8));
  EXPECT_EQ(job.mesh.curves[0].conormals[1], Eigen::Vector3d::Zero());  // zero: no control, accepted
  EXPECT_TRUE(job.mesh.curves[0].conormals_right.empty());
  ASSERT_EQ(job.mesh.curves[1].conormals_right.size(), 2u);
  EXPECT_EQ(job.mesh.curves[1].conormals_right[0], Eigen::Vector3d(0, -1, 0));
  EXPECT_EQ(job.mesh.corners, (std::vector<int>{0, 4}));
  EXPECT_EQ(job.flow.type, FlowType::Willmore);
  EXPECT_EQ(job.flow.time_step, 0.005);
  EXPECT_EQ(job.flow.max_steps, 50);
  EXPECT_EQ(job.flow.tolerance, 1e-6);
  EXPECT_EQ(job.flow.stop, StopRule::Displacement);
  EXPECT_EQ(job.flow.quadrature_epsilon, 1e-3);
  EXPECT_EQ(job.flow.quadrature_level, 2);
  EXPECT_TRUE(job.flow.regularization.enabled);
  EXPECT_EQ(job.flow.regularization.every, 3);
  EXPECT_EQ(job.flow.regularization.time_step, 0.5);
  EXPECT_EQ(job.flow.regularization.max_iterations, 4);
  EXPECT_EQ(job.output.format, OutputFormat::Gltf);
  EXPECT_EQ(job.output.surface, SurfaceKind::Control);
  EXPECT_EQ(job.output.level, 5);
}

TEST(ParseJob, MinimalJobGetsEngineDefaults) {
  const Job job = parse_job(minimal_job());
  const FlowOptions flow;
  const OutputOptions output;
  EXPECT_EQ(job.name, "");
  EXPECT_TRUE(job.mesh.curves.empty());
  EXPECT_TRUE(job.mesh.corners.empty());
  EXPECT_EQ(job.flow.type, FlowType::None);  // a missing flow means type none
  EXPECT_EQ(job.flow.time_step, flow.time_step);
  EXPECT_EQ(job.flow.max_steps, flow.max_steps);
  EXPECT_EQ(job.flow.tolerance, flow.tolerance);
  EXPECT_EQ(job.flow.stop, flow.stop);
  EXPECT_EQ(job.flow.quadrature_epsilon, flow.quadrature_epsilon);
  EXPECT_FALSE(job.flow.quadrature_level.has_value());
  EXPECT_EQ(job.flow.regularization.enabled, flow.regularization.enabled);
  EXPECT_EQ(job.flow.regularization.every, flow.regularization.every);
  EXPECT_EQ(job.flow.regularization.time_step, flow.regularization.time_step);
  EXPECT_EQ(job.flow.regularization.max_iterations, flow.regularization.max_iterations);
  EXPECT_EQ(job.output.format, output.format);
  EXPECT_EQ(job.output.surface, output.surface);
  EXPECT_EQ(job.output.level, output.level);
}

TEST(ParseJob, PartialFlowKeepsOtherDefaults) {
  json body = minimal_job();
  body["flow"] = {{"type", "mean_curvature"}, {"regularization", {{"enabled", true}}}};
  const Job job = parse_job(body);
  EXPECT_EQ(job.flow.type, FlowType::MeanCurvature);
  EXPECT_EQ(job.flow.time_step, FlowOptions{}.time_step);
  EXPECT_TRUE(job.flow.regularization.enabled);
  EXPECT_EQ(job.flow.regularization.every, RegularizationOptions{}.every);
}

TEST(ParseJob, IntegralFloatCountsAsInteger) {  // JSON Schema "integer": zero fractional part
  json body = minimal_job();
  body["flow"] = {{"max_steps", 30.0}};
  body["mesh"]["faces"][1] = {1.0, 4, 5};
  const Job job = parse_job(body);
  EXPECT_EQ(job.flow.max_steps, 30);
  EXPECT_EQ(job.mesh.faces[1], Face::tri(1, 4, 5));
}

TEST(ParseJob, NameLengthCountsCharactersNotBytes) {
  json body = minimal_job();
  std::string name;
  for (int i = 0; i < 200; ++i) name += "\xC3\xA9";  // U+00E9, two bytes each
  body["name"] = name;
  EXPECT_EQ(parse_job(body).name, name);
  body["name"] = std::string(201, 'a');
  EXPECT_PROBLEM(problem_of(body), 400, "/name", "200");
}

TEST(ParseJob, ObjMesh) {
  const json body = {{"mesh", {{"obj", "# hybrid\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\nf 1 2 3 4\nf 2 5 6\nf 2 6 3\n"}}},
                     {"corners", {4}}};
  const Job job = parse_job(body);
  EXPECT_EQ(job.mesh.num_vertices(), 6);
  EXPECT_EQ(job.mesh.faces[0], Face::quad(0, 1, 2, 3));
  EXPECT_EQ(job.mesh.faces[2], Face::tri(1, 5, 2));
  EXPECT_EQ(job.mesh.corners, (std::vector<int>{4}));
}

TEST(ParseJob, BadObjIsUnusableGeometry) {
  const json body = {{"mesh", {{"obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"}}}};
  EXPECT_PROBLEM(problem_of(body), 422, "/mesh/obj", "line 4");
}

TEST(ParseJobText, ParsesText) {
  const Job job = parse_job_text(full_job().dump());
  EXPECT_EQ(job.name, "pavilion-roof");
  EXPECT_EQ(job.flow.type, FlowType::Willmore);
}

// --- Schema violations (400) ---------------------------------------------------------------

TEST(ParseJobSchema, UnknownTopLevelField) {
  json body = minimal_job();
  body["nmae"] = "typo";
  const auto p = problem_of(body);
  EXPECT_PROBLEM(p, 400, "/nmae", "unknown field");
  EXPECT_CONTAINS(p->detail, "did you mean \"name\"");
}

TEST(ParseJobSchema, UnknownNestedFields) {
  {
    json body = minimal_job();
    body["flow"] = {{"time_stpe", 0.1}};
    EXPECT_PROBLEM(problem_of(body), 400, "/flow/time_stpe", "unknown field");
  }
  {
    json body = minimal_job();
    body["flow"] = {{"regularization", {{"evry", 2}}}};
    EXPECT_PROBLEM(problem_of(body), 400, "/flow/regularization/evry", "unknown field");
  }
  {
    json body = minimal_job();
    body["output"] = {{"colour", "red"}};
    EXPECT_PROBLEM(problem_of(body), 400, "/output/colour", "unknown field");
  }
  {
    json body = minimal_job();
    body["mesh"]["normals"] = json::array();
    EXPECT_PROBLEM(problem_of(body), 400, "/mesh/normals", "unknown field");
  }
  {
    json body = minimal_job();
    body["curves"] = {{{"vertices", {0, 1}}, {"close", true}}};
    EXPECT_PROBLEM(problem_of(body), 400, "/curves/0/close", "did you mean \"closed\"");
  }
  {
    json body = minimal_job();
    body["a/b~c"] = 1;  // RFC 6901 escaping in the pointer
    EXPECT_PROBLEM(problem_of(body), 400, "/a~1b~0c", "unknown field");
  }
}

TEST(ParseJobSchema, WrongTypes) {
  const auto with = [](const char* key, json value) {
    json body = minimal_job();
    body["flow"][key] = std::move(value);
    return body;
  };
  EXPECT_PROBLEM(problem_of(with("max_steps", "10")), 400, "/flow/max_steps", "integer");
  EXPECT_PROBLEM(problem_of(with("max_steps", 2.5)), 400, "/flow/max_steps", "integer");
  EXPECT_PROBLEM(problem_of(with("time_step", "fast")), 400, "/flow/time_step", "number");
  EXPECT_PROBLEM(problem_of(with("regularization", true)), 400, "/flow/regularization", "object");
  EXPECT_PROBLEM(problem_of(with("type", 1)), 400, "/flow/type", "one of");

  json body = minimal_job();
  body["name"] = 5;
  EXPECT_PROBLEM(problem_of(body), 400, "/name", "string");
  body = minimal_job();
  body["mesh"]["vertices"][2] = {1, 1};
  EXPECT_PROBLEM(problem_of(body), 400, "/mesh/vertices/2", "3 numbers");
  body = minimal_job();
  body["mesh"]["vertices"][2][1] = "1";
  EXPECT_PROBLEM(problem_of(body), 400, "/mesh/vertices/2/1", "number");
  body = minimal_job();
  body["mesh"]["faces"][0][1] = "1";
  EXPECT_PROBLEM(problem_of(body), 400, "/mesh/faces/0/1", "integer");
  body = minimal_job();
  body["mesh"]["faces"][0] = 7;
  EXPECT_PROBLEM(problem_of(body), 400, "/mesh/faces/0", "array");
  body = minimal_job();
  body["curves"] = {{{"vertices", {0, 1}}, {"closed", 1}}};
  EXPECT_PROBLEM(problem_of(body), 400, "/curves/0/closed", "true or false");
  body = minimal_job();
  body["curves"] = {{{"vertices", {0, 1}}, {"conormals", {{0, 0, 1}, {0, 1}}}}};
  EXPECT_PROBLEM(problem_of(body), 400, "/curves/0/conormals/1", "3 numbers");
  body = minimal_job();
  body["curves"] = {{{"closed", true}}};
  EXPECT_PROBLEM(problem_of(body), 400, "/curves/0/vertices", "missing");
  body = minimal_job();
  body["corners"] = {0.5};
  EXPECT_PROBLEM(problem_of(body), 400, "/corners/0", "integer");
  EXPECT_PROBLEM(problem_of(json::array()), 400, "", "object");
}

TEST(ParseJobSchema, OutOfRange) {
  const auto flow = [](json f) {
    json body = minimal_job();
    body["flow"] = std::move(f);
    return problem_of(body);
  };
  EXPECT_PROBLEM(flow({{"time_step", 0}}), 400, "/flow/time_step", "> 0");
  EXPECT_PROBLEM(flow({{"max_steps", -1}}), 400, "/flow/max_steps", ">= 0");
  EXPECT_PROBLEM(flow({{"max_steps", 1e12}}), 400, "/flow/max_steps", ">= 0");
  EXPECT_PROBLEM(flow({{"tolerance", -1e-5}}), 400, "/flow/tolerance", "> 0");
  EXPECT_PROBLEM(flow({{"quadrature_epsilon", 0.0}}), 400, "/flow/quadrature_epsilon", "> 0");
  EXPECT_PROBLEM(flow({{"quadrature_level", 5}}), 400, "/flow/quadrature_level", "between 0 and 4");
  EXPECT_PROBLEM(flow({{"regularization", {{"every", 0}}}}), 400, "/flow/regularization/every", ">= 1");
  EXPECT_PROBLEM(flow({{"regularization", {{"time_step", -0.2}}}}), 400, "/flow/regularization/time_step", "> 0");
  EXPECT_PROBLEM(flow({{"regularization", {{"max_iterations", -1}}}}), 400, "/flow/regularization/max_iterations", ">= 0");
  EXPECT_PROBLEM(flow({{"time_step", std::numeric_limits<double>::infinity()}}), 400, "/flow/time_step", "finite");

  json body = minimal_job();
  body["output"] = {{"level", 7}};
  EXPECT_PROBLEM(problem_of(body), 400, "/output/level", "between 0 and 6");
  body["output"] = {{"level", -1}};
  EXPECT_PROBLEM(problem_of(body), 400, "/output/level", "between 0 and 6");
}

TEST(ParseJobSchema, BadEnums) {
  json body = minimal_job();
  body["flow"] = {{"type", "willmor"}};
  EXPECT_PROBLEM(problem_of(body), 400, "/flow/type", "\"willmore\"");
  body["flow"] = {{"stop", "time"}};
  EXPECT_PROBLEM(problem_of(body), 400, "/flow/stop", "one of");
  body = minimal_job();
  body["output"] = {{"format", "png"}};
  EXPECT_PROBLEM(problem_of(body), 400, "/output/format", "\"glb\"");
  body["output"] = {{"surface", "smooth"}};
  EXPECT_PROBLEM(problem_of(body), 400, "/output/surface", "one of");
}

TEST(ParseJobSchema, MeshNeedsExactlyOneForm) {
  json body = minimal_job();
  body["mesh"]["obj"] = "v 0 0 0\n";
  EXPECT_PROBLEM(problem_of(body), 400, "/mesh/obj", "not both");
  EXPECT_PROBLEM(problem_of({{"mesh", json::object()}}), 400, "/mesh", "obj");
  EXPECT_PROBLEM(problem_of({{"mesh", {{"vertices", hybrid_mesh()["vertices"]}}}}), 400, "/mesh/faces", "missing");
  EXPECT_PROBLEM(problem_of({{"mesh", {{"faces", hybrid_mesh()["faces"]}}}}), 400, "/mesh/vertices", "missing");
  EXPECT_PROBLEM(problem_of({{"name", "no mesh"}}), 400, "/mesh", "missing");
}

TEST(ParseJobSchema, SchemaViolationsComeBeforeGeometry) {
  json body = minimal_job();
  body["mesh"]["faces"][0] = {0, 1, 2, 3, 4};  // 422 on its own
  body["output"] = {{"level", 9}};
  EXPECT_PROBLEM(problem_of(body), 400, "/output/level", "between");
}

TEST(ParseJobSchema, EveryAcceptedFieldIsRead) {
  // null is the wrong type for every field of the format: a field the table accepts but the
  // parser ignored would be accepted here.
  json curve_job = minimal_job();
  curve_job["curves"] = {{{"vertices", {0, 1}}}};
  for (const auto& [pattern, names] : job_object_fields()) {
    for (const std::string& name : names) {
      json body = curve_job;
      std::string at = pattern;
      if (at.ends_with("/*")) at.replace(at.size() - 1, 1, "0");
      const json::json_pointer object(at);
      if (!body.contains(object)) body[object] = json::object();
      body[object][name] = nullptr;
      const std::string pointer = at + "/" + name;
      SCOPED_TRACE(pointer);
      EXPECT_PROBLEM(problem_of(body), 400, pointer, "");
    }
  }
}

// --- Unusable geometry (422) ---------------------------------------------------------------

json with_faces(json faces, int num_vertices = 6) {
  json body = minimal_job();
  body["mesh"]["faces"] = std::move(faces);
  body["mesh"]["vertices"] = json::array();
  for (int i = 0; i < num_vertices; ++i) body["mesh"]["vertices"].push_back({i, i * i, 0});
  return body;
}

TEST(ParseJobGeometry, FaceOfSizeFive) {
  EXPECT_PROBLEM(problem_of(with_faces({{0, 1, 2}, {0, 2, 3, 4, 5}})), 422, "/mesh/faces/1", "3 or 4");
  EXPECT_PROBLEM(problem_of(with_faces({{0, 1, 2}, {2, 3}})), 422, "/mesh/faces/1", "3 or 4");
}

TEST(ParseJobGeometry, IndexOutOfRange) {
  EXPECT_PROBLEM(problem_of(with_faces({{0, 1, 2}, {0, 2, 3}}, 3)), 422, "/mesh/faces/1", "does not exist");
  EXPECT_PROBLEM(problem_of(with_faces({{0, 1, 2}, {0, 2, -1}}, 3)), 422, "/mesh/faces/1", "does not exist");
  // -1 in the fourth place must not turn the quad into a triangle
  EXPECT_PROBLEM(problem_of(with_faces({{0, 1, 2, -1}}, 3)), 422, "/mesh/faces/0", "does not exist");
  EXPECT_PROBLEM(problem_of(with_faces({{0, 1, 2}, {0, 2, 1e10}}, 3)), 422, "/mesh/faces/1", "does not exist");
}

TEST(ParseJobGeometry, RepeatedVertexInFace) {
  EXPECT_PROBLEM(problem_of(with_faces({{0, 1, 2}, {2, 1, 1}}, 3)), 422, "/mesh/faces/1", "repeats vertex 1");
}

TEST(ParseJobGeometry, NonManifoldEdge) {
  EXPECT_PROBLEM(problem_of(with_faces({{0, 1, 2}, {1, 0, 3}, {0, 1, 4}}, 5)), 422, "/mesh/faces/2", "non-manifold");
}

TEST(ParseJobGeometry, InconsistentOrientation) {
  EXPECT_PROBLEM(problem_of(with_faces({{0, 1, 2}, {0, 1, 3}}, 4)), 422, "/mesh/faces/1", "oriented inconsistently");
}

TEST(ParseJobGeometry, NonFiniteCoordinate) {
  json body = minimal_job();
  body["mesh"]["vertices"][1][2] = std::numeric_limits<double>::infinity();
  EXPECT_PROBLEM(problem_of(body), 422, "/mesh/vertices/1", "non-finite");
}

// A number that overflows a double is not an I-JSON number (RFC 7493 §2.2) and JSON Schema
// validators refuse it (tests/conformance): a 400 at the number, even as a coordinate, and
// reported before any geometry problem of the same document.
TEST(ParseJobText, HugeNumberIsASchemaViolationWhereverItStands) {
  std::string text = minimal_job().dump();
  const std::string from = "[1,0,0]";  // vertex 1 as nlohmann writes it
  ASSERT_NE(text.find(from), std::string::npos) << text;
  text.replace(text.find(from), from.size(), "[1e999,0,0]");
  EXPECT_PROBLEM(problem_of_text(text), 400, "/mesh/vertices/1/0", "too large");

  json body = full_job();
  body["curves"][0]["conormals"][2] = {0, 0, 2};
  text = body.dump();
  const std::string normal = "[0,0,2]";
  ASSERT_NE(text.find(normal), std::string::npos);
  text.replace(text.find(normal), normal.size(), "[0,0,-2e400]");
  EXPECT_PROBLEM(problem_of_text(text), 400, "/curves/0/conormals/2/2", "too large");

  EXPECT_PROBLEM(problem_of_text(R"({"flow": {"time_step": 1e999}, "mesh": {}})"), 400, "/flow/time_step", "too large");
  EXPECT_PROBLEM(problem_of_text(R"({"mesh": {"vertices": [], "faces": [[0, 1, 7]]}, "corners": [1e400]})"), 400, "/corners/0",
                 "too large");
  EXPECT_PROBLEM(problem_of_text("-1e400"), 400, "", "too large");
}

TEST(ParseJobGeometry, ObjMeshProblemsPointAtTheObjText) {
  // The document has no /mesh/vertices or /mesh/faces: the OBJ text is the place to blame.
  const json non_finite = {{"mesh", {{"obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n"}}}};
  EXPECT_PROBLEM(problem_of(non_finite), 422, "/mesh/obj", "vertex 1 has a non-finite coordinate");
  const json non_manifold = {{"mesh", {{"obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nf 1 2 3\nf 2 1 4\nf 1 2 5\n"}}}};
  EXPECT_PROBLEM(problem_of(non_manifold), 422, "/mesh/obj", "f lines");
  // Curves and corners still point into the document.
  json corner = non_finite;
  corner["mesh"]["obj"] = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  corner["corners"] = {7};
  EXPECT_PROBLEM(problem_of(corner), 422, "/corners/0", "does not exist");
}

TEST(ParseJobGeometry, CurveNotAChainOfEdges) {
  json body = minimal_job();
  body["curves"] = {{{"vertices", {3, 0, 1}}}, {{"vertices", {3, 0, 2}}}};  // 0-2: the quad's diagonal
  EXPECT_PROBLEM(problem_of(body), 422, "/curves/1/vertices/2", "chain");
  body["curves"] = {{{"vertices", {0, 1, 9}}}};
  EXPECT_PROBLEM(problem_of(body), 422, "/curves/0/vertices/2", "does not exist");
  body["curves"] = {{{"vertices", {0, 1, 1e11}}}};
  EXPECT_PROBLEM(problem_of(body), 422, "/curves/0/vertices/2", "does not exist");
}

TEST(ParseJobGeometry, ConormalCountMismatch) {
  json body = minimal_job();
  body["curves"] = {{{"vertices", {0, 1, 4}}, {"conormals", {{0, 0, 1}, {0, 0, 1}}}}};
  EXPECT_PROBLEM(problem_of(body), 422, "/curves/0/conormals", "co-normal");
  body["curves"] = {{{"vertices", {1, 2}}, {"conormals_right", {{0, 0, 1}}}}};
  EXPECT_PROBLEM(problem_of(body), 422, "/curves/0/conormals_right", "co-normal");
}

TEST(ParseJobGeometry, CornerOutOfRange) {
  json body = minimal_job();
  body["corners"] = {0, 6};
  EXPECT_PROBLEM(problem_of(body), 422, "/corners/1", "does not exist");
}

TEST(ParseJobGeometry, NoFaces) {
  EXPECT_PROBLEM(problem_of(with_faces(json::array(), 0)), 422, "/mesh/faces", "no faces");
}

// --- Text --------------------------------------------------------------------------------

TEST(ParseJobText, MalformedJson) {
  const auto p = problem_of_text(R"({"mesh": {"vertices": [[0,0,0],]}})");
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(p->status, 400);
  EXPECT_EQ(p->type, "https://subflow.dev/problems/malformed-json");
  EXPECT_CONTAINS(p->detail, "byte 32");
  EXPECT_EQ(p->pointer, "/mesh/vertices/1");  // where the parser stopped

  const auto empty = problem_of_text("");
  ASSERT_TRUE(empty.has_value());
  EXPECT_EQ(empty->type, "https://subflow.dev/problems/malformed-json");
  EXPECT_CONTAINS(empty->detail, "byte");

  const auto trailing = problem_of_text(minimal_job().dump() + " x");
  ASSERT_TRUE(trailing.has_value());
  EXPECT_EQ(trailing->type, "https://subflow.dev/problems/malformed-json");
}

TEST(ParseJobText, ABodyThatIsNotAnObjectIsBlamedOnTheRoot) {
  for (const char* text : {"[]", "1", "\"job\"", "null"}) {
    const auto p = problem_of_text(text);
    ASSERT_TRUE(p.has_value()) << text;
    EXPECT_EQ(p->status, 400);
    EXPECT_EQ(p->pointer, "") << text;  // present: the whole body
    EXPECT_TRUE(p->to_json().contains("pointer")) << text;
  }
}

// Issue 14, reproducer 2: 2·10⁴ levels of `[` took 0.87 s and 370 MB, 10⁵ levels a bad_alloc,
// 1 MB of nested long keys 494 MB (a pointer string per open level). Refused at the limit now.
TEST(ParseJobText, NestingDeeperThanTheLimitIsRefusedAtOnce) {
  const auto deep = problem_of_text(std::string(100000, '['));
  ASSERT_TRUE(deep.has_value());
  EXPECT_EQ(deep->status, 400);
  EXPECT_EQ(deep->type, "https://subflow.dev/problems/invalid-job");
  EXPECT_CONTAINS(deep->detail, "deeper than 32");
  EXPECT_EQ(deep->pointer->size(), 2u * 32);  // "/0" per level down to the refused one

  std::string keys;
  for (int i = 0; i < 40; ++i) keys += "{\"" + std::string(20000, 'k') + "\":";
  const auto keyed = problem_of_text(keys);
  ASSERT_TRUE(keyed.has_value());
  EXPECT_CONTAINS(keyed->detail, "deeper than 32");

  JobLimits tight;
  tight.max_depth = 3;
  EXPECT_THROW((void)parse_job_text(minimal_job().dump(), tight), ProblemError);  // mesh/vertices/[x] is 4 deep
  tight.max_depth = 4;
  EXPECT_NO_THROW((void)parse_job_text(minimal_job().dump(), tight));
}

TEST(ParseJob, MeshesAndCurveListsAboveTheLimitsAreRefusedBeforeBeingBuilt) {
  JobLimits limits;
  limits.max_vertices = 3;
  json body = minimal_job();
  auto refused = [&](const JobLimits& l) -> std::optional<Problem> {
    try {
      (void)parse_job(body, l);
    } catch (const ProblemError& e) {
      return e.problem();
    }
    return std::nullopt;
  };
  const auto vertices = refused(limits);
  ASSERT_TRUE(vertices.has_value());
  EXPECT_EQ(vertices->status, 422);
  EXPECT_EQ(vertices->type, "https://subflow.dev/problems/limit-exceeded");
  EXPECT_EQ(vertices->pointer, "/mesh/vertices");
  EXPECT_CONTAINS(vertices->detail, "at most 3");

  limits = {};
  limits.max_faces = 0;
  EXPECT_EQ(refused(limits)->pointer, "/mesh/faces");
  limits = {};
  limits.max_curves = 0;
  body["curves"] = json::array({{{"vertices", {0, 1}}}});
  EXPECT_EQ(refused(limits)->pointer, "/curves");
  body.erase("curves");
  body["mesh"] = {{"obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 4\nf 1 4 3\n"}};
  limits = {};
  limits.max_vertices = 3;
  EXPECT_EQ(refused(limits)->pointer, "/mesh/obj");
  EXPECT_FALSE(refused(JobLimits{}).has_value());
}

TEST(ParseJob, EveryViolationIsListedNotOnlyTheFirst) {
  json body = minimal_job();
  body["colour"] = "red";
  body["flow"] = {{"time_step", -1}, {"max_steps", 2.5}, {"stop", "never"}, {"tolerance", 1e-3}};
  body["output"] = {{"level", 9}};
  body["mesh"]["vertices"][1] = {0, "y", 0};
  const auto p = problem_of(body);
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(p->status, 400);
  EXPECT_EQ(p->pointer, "/colour");  // the first, in document order
  std::vector<std::string> pointers;
  for (const Problem::Violation& v : p->errors) pointers.push_back(v.pointer);
  EXPECT_EQ(pointers, (std::vector<std::string>{"/colour", "/mesh/vertices/1/1", "/flow/time_step", "/flow/max_steps",
                                                "/flow/stop", "/output/level"}));
  const json j = p->to_json();
  ASSERT_EQ(j.at("errors").size(), 6u);
  EXPECT_EQ(j.at("errors")[2].at("pointer"), "/flow/time_step");

  // One violation: no list, as before.
  json one = minimal_job();
  one["flow"] = {{"time_step", 0}};
  EXPECT_TRUE(problem_of(one)->errors.empty());

  // A million bad values cost at most 50 messages.
  json many = minimal_job();
  many["corners"] = json::array();
  for (int i = 0; i < 100000; ++i) many["corners"].push_back("x");
  const auto capped = problem_of(many);
  ASSERT_TRUE(capped.has_value());
  EXPECT_EQ(capped->errors.size(), 51u);
}

TEST(ParseJobText, DuplicateFieldIsRefused) {
  EXPECT_PROBLEM(problem_of_text(R"({"mesh": {}, "flow": {"time_step": 0.1, "time_step": 0.2}})"), 400, "/flow/time_step",
                 "duplicate");
}

// --- Normalised form -------------------------------------------------------------------------

void expect_same(const Job& a, const Job& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.mesh.positions, b.mesh.positions);
  EXPECT_EQ(a.mesh.faces, b.mesh.faces);
  ASSERT_EQ(a.mesh.curves.size(), b.mesh.curves.size());
  for (std::size_t c = 0; c < a.mesh.curves.size(); ++c) {
    EXPECT_EQ(a.mesh.curves[c].vertices, b.mesh.curves[c].vertices);
    EXPECT_EQ(a.mesh.curves[c].closed, b.mesh.curves[c].closed);
    EXPECT_EQ(a.mesh.curves[c].conormals, b.mesh.curves[c].conormals);
    EXPECT_EQ(a.mesh.curves[c].conormals_right, b.mesh.curves[c].conormals_right);
  }
  EXPECT_EQ(a.mesh.corners, b.mesh.corners);
  EXPECT_EQ(a.flow.type, b.flow.type);
  EXPECT_EQ(a.flow.time_step, b.flow.time_step);
  EXPECT_EQ(a.flow.max_steps, b.flow.max_steps);
  EXPECT_EQ(a.flow.tolerance, b.flow.tolerance);
  EXPECT_EQ(a.flow.stop, b.flow.stop);
  EXPECT_EQ(a.flow.quadrature_epsilon, b.flow.quadrature_epsilon);
  EXPECT_EQ(a.flow.quadrature_level, b.flow.quadrature_level);
  EXPECT_EQ(a.flow.regularization.enabled, b.flow.regularization.enabled);
  EXPECT_EQ(a.flow.regularization.every, b.flow.regularization.every);
  EXPECT_EQ(a.flow.regularization.time_step, b.flow.regularization.time_step);
  EXPECT_EQ(a.flow.regularization.max_iterations, b.flow.regularization.max_iterations);
  EXPECT_EQ(a.output.format, b.output.format);
  EXPECT_EQ(a.output.surface, b.output.surface);
  EXPECT_EQ(a.output.level, b.output.level);
}

TEST(JobToJson, RoundTrips) {
  json odd = full_job();
  odd["mesh"]["vertices"][5] = {0.1, 1.0 / 3.0, -2.5e-7};  // not short decimals
  for (const json& body : {full_job(), minimal_job(), odd}) {
    const Job job = parse_job(body);
    const json normal = job_to_json(job);
    expect_same(parse_job(normal), job);
    expect_same(parse_job_text(normal.dump()), job);
    EXPECT_EQ(job_to_json(parse_job(normal)), normal);
  }
}

TEST(JobToJson, FillsEveryDefault) {
  const json normal = job_to_json(parse_job(minimal_job()));
  EXPECT_EQ(normal.at("name"), "");
  EXPECT_EQ(normal.at("curves"), json::array());
  EXPECT_EQ(normal.at("corners"), json::array());
  EXPECT_EQ(normal.at("flow").at("type"), "none");
  EXPECT_EQ(normal.at("flow").at("time_step"), FlowOptions{}.time_step);
  EXPECT_FALSE(normal.at("flow").contains("quadrature_level"));
  EXPECT_EQ(normal.at("flow").at("regularization").at("every"), 1);
  EXPECT_EQ(normal.at("output").at("format"), "glb");
  EXPECT_EQ(normal.at("output").at("level"), 3);
  EXPECT_EQ(normal.at("mesh").at("faces").at(0), json({0, 1, 2, 3}));
}

TEST(JobToJson, ObjBecomesVerticesAndFaces) {
  const Job job = parse_job({{"mesh", {{"obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"}}}});
  const json normal = job_to_json(job);
  EXPECT_FALSE(normal.at("mesh").contains("obj"));
  EXPECT_EQ(normal.at("mesh").at("faces"), json({{0, 1, 2}}));
  expect_same(parse_job(normal), job);
}

TEST(EnumNames, RoundTrip) {
  for (FlowType t : {FlowType::None, FlowType::MeanCurvature, FlowType::Willmore}) EXPECT_EQ(flow_type_from_string(to_string(t)), t);
  for (StopRule r : {StopRule::Energy, StopRule::Displacement}) EXPECT_EQ(stop_rule_from_string(to_string(r)), r);
  for (OutputFormat f : {OutputFormat::Glb, OutputFormat::Gltf, OutputFormat::Obj}) EXPECT_EQ(output_format_from_string(to_string(f)), f);
  for (SurfaceKind s : {SurfaceKind::Limit, SurfaceKind::Control}) EXPECT_EQ(surface_kind_from_string(to_string(s)), s);
  EXPECT_FALSE(output_format_from_string("png").has_value());
  EXPECT_EQ(to_string(FlowType::MeanCurvature), "mean_curvature");
}

}  // namespace
}  // namespace subflow
