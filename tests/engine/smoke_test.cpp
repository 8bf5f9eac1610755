#include <gtest/gtest.h>
#include "engine/subdivision/limit.h"
#include "engine/patch/regular_patch.h"
using namespace subflow;
TEST(Smoke, Cube) {
  std::vector<Face> f = {Face::quad(0,1,2,3)};
  Topology t = Topology::build(4, f);
  auto s = subdivide(t);
  EXPECT_EQ(s.child.num_vertices(), 9);
  auto m = limit_masks(s.child);
  EXPECT_EQ(m.position.rows(), 9);
}
