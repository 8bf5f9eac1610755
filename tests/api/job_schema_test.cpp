// Drift between proto-schemas/job.schema.json and the parser: the schema must describe the job
// format exactly as parse_job accepts it, with the engine structs' defaults.

#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <string>

#include "api/job.h"

namespace subflow {
namespace {

using nlohmann::json;

json load(const std::string& name) {
  std::ifstream in(std::string(SUBFLOW_SOURCE_DIR) + "/proto-schemas/" + name);
  if (!in) throw std::runtime_error("cannot open proto-schemas/" + name);
  return json::parse(in);
}

/// What the schema says about each object of the job format, keyed like job_object_fields():
/// JSON pointers with "*" for an array index.
struct SchemaWalk {
  explicit SchemaWalk(json schema) : root(std::move(schema)) { walk(root, ""); }

  json root;
  std::map<std::string, std::set<std::string>> fields;  // object pattern -> property names
  std::map<std::string, json> properties;               // property pattern -> its (resolved) schema
  std::map<std::string, json> defaults;                 // property pattern -> default
  std::set<std::string> optional_without_default;
  std::vector<std::string> flaws;

  const json& resolve(const json& node) const {
    if (!node.contains("$ref")) return node;
    const std::string ref = node.at("$ref");
    if (!ref.starts_with("#/")) throw std::runtime_error("non-local $ref " + ref);
    return root.at(json::json_pointer(ref.substr(1)));
  }

  void walk(const json& node, const std::string& pattern) {
    const json& n = resolve(node);
    if (n.contains("properties")) {
      if (n.value("additionalProperties", json(true)) != json(false)) flaws.push_back(pattern + ": additionalProperties is not false");
      const json required = n.value("required", json::array());
      auto& names = fields[pattern];
      for (const auto& [name, sub] : n.at("properties").items()) {
        const std::string at = pattern + "/" + name;
        const json& s = resolve(sub);
        names.insert(name);
        properties[at] = s;
        const bool is_required = std::find(required.begin(), required.end(), name) != required.end();
        if (!s.contains("description")) flaws.push_back(at + ": no description");
        if (s.contains("default")) {
          defaults[at] = s.at("default");
          if (is_required) flaws.push_back(at + ": required and with a default");
        } else if (!is_required) {
          optional_without_default.insert(at);
        }
        walk(s, at);
      }
    } else if (n.value("type", "") == "object") {
      flaws.push_back(pattern + ": object without properties");
    }
    if (n.contains("items")) walk(n.at("items"), pattern + "/*");
  }
};

json hybrid_mesh() {
  return {{"vertices", {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {2, 0, 0}, {2, 1, 0}}},
          {"faces", {{0, 1, 2, 3}, {1, 4, 5}, {1, 5, 2}}}};
}
json minimal_job() { return {{"mesh", hybrid_mesh()}}; }
json curve_job() { return {{"mesh", hybrid_mesh()}, {"curves", {{{"vertices", {0, 1}}}}}}; }

/// The concrete pointer of a pattern ("*" -> 0) and the minimal job that has that place.
std::pair<std::string, json> instance(const std::string& pattern) {
  std::string at = pattern;
  bool in_curve = false;
  for (std::size_t i; (i = at.find('*')) != std::string::npos; in_curve = true) at.replace(i, 1, "0");
  return {at, in_curve ? curve_job() : minimal_job()};
}

/// parse_job(body with `value` at `at`): "" when accepted, else the problem's pointer.
std::string verdict(json body, const std::string& at, const json& value) {
  body[json::json_pointer(at)] = value;
  try {
    (void)parse_job(body);
    return "";
  } catch (const ProblemError& e) {
    return e.problem().pointer.value_or("(none)") + " (" + std::to_string(e.problem().status) + ": " + e.problem().detail + ")";
  }
}

TEST(JobSchema, IsWellFormed) {
  const SchemaWalk walk(load("job.schema.json"));
  EXPECT_EQ(walk.root.at("$schema"), "https://json-schema.org/draft/2020-12/schema");
  EXPECT_EQ(walk.root.at("$id"), "https://subflow.dev/schemas/job.schema.json");
  for (const std::string& flaw : walk.flaws) ADD_FAILURE() << flaw;
  // Optional but without a default, by design: the mesh's alternative forms, and k that is
  // chosen from quadrature_epsilon when absent.
  EXPECT_EQ(walk.optional_without_default,
            (std::set<std::string>{"/mesh/vertices", "/mesh/faces", "/mesh/obj", "/flow/quadrature_level"}));
}

TEST(JobSchema, PropertyNamesMatchTheParser) {
  const SchemaWalk walk(load("job.schema.json"));
  std::map<std::string, std::set<std::string>> parser;
  for (const auto& [pattern, names] : job_object_fields()) parser[pattern] = {names.begin(), names.end()};
  EXPECT_EQ(walk.fields, parser);
}

TEST(JobSchema, DefaultsMatchWhatTheParserFillsIn) {
  const SchemaWalk walk(load("job.schema.json"));
  EXPECT_GE(walk.defaults.size(), 20u);
  for (const auto& [pattern, value] : walk.defaults) {
    const auto [at, body] = instance(pattern);
    const json normal = job_to_json(parse_job(body));
    const json::json_pointer pointer(at);
    ASSERT_TRUE(normal.contains(pointer)) << at << " missing from the normalised job";
    EXPECT_EQ(normal.at(pointer), value) << "default of " << pattern;
  }
}

TEST(JobSchema, EnumsAreAcceptedAndOthersRefused) {
  const SchemaWalk walk(load("job.schema.json"));
  int enums = 0;
  for (const auto& [pattern, s] : walk.properties) {
    if (!s.contains("enum")) continue;
    ++enums;
    const auto [at, body] = instance(pattern);
    for (const json& value : s.at("enum")) {
      EXPECT_EQ(verdict(body, at, value), "") << at << " = " << value;
      json normal = body;
      normal[json::json_pointer(at)] = value;
      EXPECT_EQ(job_to_json(parse_job(normal)).at(json::json_pointer(at)), value);
    }
    EXPECT_EQ(verdict(body, at, "no-such-value").substr(0, at.size() + 1), at + " ") << at;
  }
  EXPECT_EQ(enums, 4);
}

TEST(JobSchema, RangesMatchTheParser) {
  const SchemaWalk walk(load("job.schema.json"));
  int bounds = 0;
  for (const auto& [pattern, s] : walk.properties) {
    const auto [at, body] = instance(pattern);
    const std::string refused = at + " (400";
    const bool integer = s.value("type", "") == "integer";
    if (s.contains("minimum") && pattern.find('*') == std::string::npos) {
      ++bounds;
      const double m = s.at("minimum");
      EXPECT_EQ(verdict(body, at, m), "") << at << " = minimum " << m;
      EXPECT_EQ(verdict(body, at, m - (integer ? 1 : 1e-3)).substr(0, refused.size()), refused) << at << " below minimum";
    }
    if (s.contains("maximum")) {
      ++bounds;
      const double m = s.at("maximum");
      EXPECT_EQ(verdict(body, at, m), "") << at << " = maximum " << m;
      EXPECT_EQ(verdict(body, at, m + (integer ? 1 : 1e-3)).substr(0, refused.size()), refused) << at << " above maximum";
    }
    if (s.contains("exclusiveMinimum")) {
      ++bounds;
      const double m = s.at("exclusiveMinimum");
      EXPECT_EQ(verdict(body, at, m).substr(0, refused.size()), refused) << at << " = exclusive minimum";
      EXPECT_EQ(verdict(body, at, m + 1e-3), "") << at << " just above the exclusive minimum";
    }
    if (s.contains("maxLength")) {
      ++bounds;
      const std::size_t n = s.at("maxLength");
      EXPECT_EQ(verdict(body, at, std::string(n, 'x')), "");
      EXPECT_EQ(verdict(body, at, std::string(n + 1, 'x')).substr(0, refused.size()), refused);
    }
    if (integer && pattern.find('*') == std::string::npos) {
      EXPECT_EQ(verdict(body, at, 1.5).substr(0, refused.size()), refused) << at << " accepts a fraction";
    }
  }
  EXPECT_GE(bounds, 15);
}

TEST(ProblemSchema, DescribesToJson) {
  const json schema = load("problem.schema.json");
  EXPECT_EQ(schema.at("$id"), "https://subflow.dev/schemas/problem.schema.json");
  const json emitted = unusable_geometry("/mesh/faces/3", "repeats vertex 2").to_json();
  for (const auto& [key, value] : emitted.items()) {
    ASSERT_TRUE(schema.at("properties").contains(key)) << key;
    EXPECT_TRUE(schema.at("properties").at(key).contains("description")) << key;
  }
  for (const json& key : schema.at("required")) EXPECT_TRUE(emitted.contains(key.get<std::string>())) << key;
  const std::string types = schema.at("properties").at("type").dump();
  for (const Problem& p : {malformed_json(""), invalid_job("", ""), unusable_geometry("", "")})
    EXPECT_NE(types.find(p.type), std::string::npos) << p.type << " not documented";
}

}  // namespace
}  // namespace subflow
