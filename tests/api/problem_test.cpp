#include "api/problem.h"

#include <gtest/gtest.h>

namespace subflow {
namespace {

TEST(Problem, HelpersFillTypeTitleStatus) {
  const Problem a = malformed_json("bad byte 3");
  EXPECT_EQ(a.status, 400);
  EXPECT_EQ(a.type, "https://subflow.dev/problems/malformed-json");
  const Problem b = invalid_job("/flow/time_step", "must be > 0");
  EXPECT_EQ(b.status, 400);
  EXPECT_EQ(b.type, "https://subflow.dev/problems/invalid-job");
  EXPECT_EQ(b.pointer, "/flow/time_step");
  const Problem c = unusable_geometry("/mesh/faces/17", "repeats vertex 3");
  EXPECT_EQ(c.status, 422);
  EXPECT_EQ(c.type, "https://subflow.dev/problems/unusable-geometry");
  EXPECT_NE(a.title, b.title);
  EXPECT_NE(b.title, c.title);
}

TEST(Problem, ToJsonEmitsPointerOnlyWhenSet) {
  const nlohmann::json with = unusable_geometry("/mesh/faces/17", "repeats vertex 3").to_json();
  EXPECT_EQ(with.at("status"), 422);
  EXPECT_EQ(with.at("type"), "https://subflow.dev/problems/unusable-geometry");
  EXPECT_EQ(with.at("title"), "Unusable geometry");
  EXPECT_EQ(with.at("detail"), "repeats vertex 3");
  EXPECT_EQ(with.at("pointer"), "/mesh/faces/17");
  EXPECT_EQ(with.size(), 5u);

  const nlohmann::json without = make_problem(404, "not-found", "Not found", "no job x").to_json();
  EXPECT_FALSE(without.contains("pointer"));
  EXPECT_EQ(without.size(), 4u);
}

TEST(Problem, ErrorCarriesProblemAndMessage) {
  try {
    throw ProblemError(invalid_job("/output/level", "must be between 0 and 6, got 9"));
  } catch (const std::exception& e) {
    const auto* pe = dynamic_cast<const ProblemError*>(&e);
    ASSERT_NE(pe, nullptr);
    EXPECT_EQ(pe->problem().pointer, "/output/level");
    EXPECT_EQ(std::string(e.what()), "Invalid job at /output/level: must be between 0 and 6, got 9");
  }
}

}  // namespace
}  // namespace subflow
