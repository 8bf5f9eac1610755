// TopologyKey: positions never change it; a face, a sharp tag, a corner or k always do; exact
// equality; a deterministic hash with a 16-digit hex form.
#include "engine/fem/topology_key.h"

#include <gtest/gtest.h>

#include <set>
#include <unordered_set>

#include "engine/mesh/build_topology.h"
#include "tests/corpus/corpus.h"

namespace subflow {
namespace {

// 3 x 2 vertex grid, two quads; plus a triangle fan on the right: vertices
//   3 4 5
//   0 1 2 6   (6 at the right of 2, triangles (2,6,5))
std::vector<Face> small_faces() {
  return {Face::quad(0, 1, 4, 3), Face::quad(1, 2, 5, 4), Face::tri(2, 6, 5)};
}

Topology small(const SharpTags& tags = {}) { return Topology::build(7, small_faces(), tags); }

TEST(TopologyKey, MovedVerticesKeepTheKey) {
  ControlMesh a = corpus::hybrid_sheet(4, 3);
  ControlMesh b = a;
  b.positions.col(2).setRandom();  // lift the sheet: same faces, different positions
  b.positions.col(0) *= 1.7;
  ASSERT_NE(a.positions, b.positions);
  const TopologyKey ka = make_topology_key(build_topology(a), 1);
  const TopologyKey kb = make_topology_key(build_topology(b), 1);
  EXPECT_EQ(ka, kb);
  EXPECT_EQ(ka.hash, kb.hash);
  EXPECT_EQ(ka.hex(), kb.hex());
  EXPECT_EQ(std::hash<TopologyKey>{}(ka), std::hash<TopologyKey>{}(kb));
}

TEST(TopologyKey, IsDeterministicAndOrderFreeForTags) {
  // Sharp edges and corners are sets: their order and the edge direction do not matter.
  // (1,4) and (2,5) are the two inner edges of small(); the rest is boundary, sharp anyway.
  const SharpTags t1{{{1, 4}, {2, 5}}, {4, 1}};
  const SharpTags t2{{{5, 2}, {4, 1}}, {1, 4, 4}};
  EXPECT_EQ(make_topology_key(small(t1), 2), make_topology_key(small(t2), 2));
  EXPECT_FALSE(make_topology_key(small(t1), 2) == make_topology_key(small(), 2));
  // Tagging a boundary edge adds nothing: it is sharp already.
  EXPECT_EQ(make_topology_key(small(SharpTags{{{4, 5}}, {}}), 1), make_topology_key(small(), 1));
  // The same topology built twice hashes the same (no addresses or seeds enter).
  EXPECT_EQ(make_topology_key(small(), 1).hash, make_topology_key(small(), 1).hash);
}

TEST(TopologyKey, ChangesWithFacesTagsCornersAndLevel) {
  const TopologyKey base = make_topology_key(small(), 1);
  std::vector<TopologyKey> variants;

  // One face changed: the second quad split into two triangles.
  {
    std::vector<Face> f = {Face::quad(0, 1, 4, 3), Face::tri(1, 2, 5), Face::tri(1, 5, 4), Face::tri(2, 6, 5)};
    variants.push_back(make_topology_key(Topology::build(7, f), 1));
  }
  {
    std::vector<Face> f = small_faces();
    f[0] = Face::quad(1, 4, 3, 0);  // same quad, other starting corner: other element numbering
    variants.push_back(make_topology_key(Topology::build(7, f), 1));
  }
  variants.push_back(make_topology_key(small(SharpTags{{{1, 4}}, {}}), 1));  // one sharp tag
  variants.push_back(make_topology_key(small(SharpTags{{{5, 2}}, {}}), 1));  // another one
  variants.push_back(make_topology_key(small(SharpTags{{}, {4}}), 1));       // one corner
  variants.push_back(make_topology_key(small(SharpTags{{}, {1}}), 1));       // another corner
  variants.push_back(make_topology_key(small(), 2));                         // k
  variants.push_back(make_topology_key(small(), 0));

  std::set<std::uint64_t> hashes{base.hash};
  for (const TopologyKey& v : variants) {
    EXPECT_FALSE(v == base) << "variant " << hashes.size() - 1;
    EXPECT_NE(v.hash, base.hash);
    hashes.insert(v.hash);
  }
  EXPECT_EQ(hashes.size(), variants.size() + 1);  // all pairwise different
}

TEST(TopologyKey, DifferentCorpusTopologiesDiffer) {
  std::unordered_set<TopologyKey> keys;
  std::set<std::string> hexes;
  for (const ControlMesh& m : {corpus::quad_grid(2, 2), corpus::quad_grid(3, 2), corpus::quad_grid(2, 3),
                               corpus::hybrid_sheet(4, 2), corpus::hybrid_sheet(4, 3), corpus::tri_grid(2, 2)}) {
    const TopologyKey k = make_topology_key(build_topology(m), 1);
    EXPECT_TRUE(keys.insert(k).second);
    hexes.insert(k.hex());
  }
  EXPECT_EQ(hexes.size(), 6u);
}

TEST(TopologyKey, EqualityIsExactNotByHash) {
  TopologyKey a = make_topology_key(small(), 1);
  TopologyKey b = make_topology_key(small(), 2);
  b.hash = a.hash;  // a forged collision
  EXPECT_FALSE(a == b);
}

TEST(TopologyKey, HexIsSixteenLowerCaseDigitsOfTheHash) {
  const TopologyKey k = make_topology_key(small(), 1);
  const std::string h = k.hex();
  ASSERT_EQ(h.size(), 16u);
  for (char c : h) EXPECT_TRUE((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f')) << h;
  EXPECT_EQ(std::stoull(h, nullptr, 16), k.hash);
  TopologyKey small_hash;
  small_hash.hash = 0xabc;
  EXPECT_EQ(small_hash.hex(), "0000000000000abc");
}

TEST(TopologyKey, WordsAndHashArePinned) {
  // Pinned values (computed independently in Python): FNV-1a 64 over little-endian words, then
  // the splitmix64 finaliser. A change here changes every `cache.key` clients have seen: bump
  // TopologyKey::kVersion if it is intended.
  EXPECT_EQ(hash_words({}), 0xf52a15e9a9b5e89bull);
  EXPECT_EQ(hash_words({1}), 0xde9c7b03a9c84fc0ull);
  EXPECT_EQ(hash_words({1, -2, 3}), 0xc5aab6db3f3f9715ull);
  EXPECT_NE(hash_words({1, 2}), hash_words({2, 1}));
  EXPECT_NE(hash_words({0}), hash_words({0, 0}));

  // The canonical sequence of small(): version, #V, k, #F, faces, boundary edges (all sharp)
  // sorted, no corners.
  const TopologyKey k = make_topology_key(small(), 1);
  const std::vector<std::int32_t> expected = {1, 7, 1, 3,                                  //
                                              4, 0, 1, 4, 3, 4, 1, 2, 5, 4, 3, 2, 6, 5,    // faces
                                              7, 0, 1, 0, 3, 1, 2, 2, 6, 3, 4, 4, 5, 5, 6,  // sharp
                                              0};                                          // corners
  EXPECT_EQ(k.words, expected);
  EXPECT_EQ(k.hash, 0xcb4f11da93fe6530ull);
  EXPECT_EQ(k.hex(), "cb4f11da93fe6530");
}

}  // namespace
}  // namespace subflow
