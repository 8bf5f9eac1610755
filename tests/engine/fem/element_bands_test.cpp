// Element bands (engine/fem/element_bands.h): every element is assembled once, band elements
// of different threads never share a control vertex (so their writes never meet), and on a
// sheet few elements straddle.
#include "engine/fem/element_bands.h"

#include <gtest/gtest.h>

#include <set>
#include <vector>

#include "engine/mesh/build_topology.h"
#include "tests/corpus/corpus.h"

namespace subflow {
namespace {

void expect_valid(const BasisTable& table, const ElementBands& bands, int threads) {
  ASSERT_EQ(static_cast<int>(bands.band.size()), threads);
  std::vector<int> count(static_cast<std::size_t>(table.num_elements), 0);
  std::vector<int> owner(static_cast<std::size_t>(table.num_control), -1);
  for (int c = 0; c < threads; ++c)
    for (const int e : bands.band[static_cast<std::size_t>(c)]) {
      ++count[static_cast<std::size_t>(e)];
      for (int a = 0; a < table.support_size(e); ++a) {
        int& o = owner[static_cast<std::size_t>(table.element_support(e)[a])];
        EXPECT_TRUE(o < 0 || o == c) << "vertex " << table.element_support(e)[a] << " in bands " << o << " and " << c;
        o = c;
      }
    }
  for (const int e : bands.straddling) ++count[static_cast<std::size_t>(e)];
  for (int e = 0; e < table.num_elements; ++e) EXPECT_EQ(count[static_cast<std::size_t>(e)], 1) << "element " << e;
}

TEST(ElementBands, EveryElementOnceAndBandsShareNoVertex) {
  const ControlMesh sheet = corpus::hybrid_sheet(24, 12);
  const BasisTable table = build_basis_table(build_topology(sheet), 1);
  const ElementBands one = element_bands(table, 1);
  expect_valid(table, one, 1);
  EXPECT_TRUE(one.straddling.empty());
  for (int threads : {2, 3, 4}) {
    const ElementBands bands = element_bands(table, threads);
    expect_valid(table, bands, threads);
    for (const auto& b : bands.band) EXPECT_GT(b.size(), 0u) << threads;
    // Slabs across the sheet: the straddling strips are a few elements wide each.
    EXPECT_LT(bands.straddling.size(), static_cast<std::size_t>(table.num_elements) * threads / 6) << threads;
  }
}

TEST(ElementBands, ComponentsAndMoreThreadsThanElements) {
  const ControlMesh two = corpus::with_shifted_copy(corpus::polar_disk(12, 3, 1.0), 3.0);
  const BasisTable table = build_basis_table(build_topology(two), 1);
  expect_valid(table, element_bands(table, 2), 2);
  const BasisTable tiny = build_basis_table(build_topology(corpus::polar_disk(3, 1, 1.0)), 1);
  const ElementBands many = element_bands(tiny, 1000);  // capped at one band per element
  EXPECT_EQ(static_cast<int>(many.band.size()), tiny.num_elements);
  expect_valid(tiny, many, tiny.num_elements);
}

}  // namespace
}  // namespace subflow
