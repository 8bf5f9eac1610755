#include "engine/fem/topology_key.h"

#include <algorithm>
#include <utility>

namespace subflow {

std::uint64_t hash_words(const std::vector<std::int32_t>& words) {
  std::uint64_t h = 0xcbf29ce484222325ull;  // FNV-1a 64 offset basis
  for (const std::int32_t w : words) {
    const auto u = static_cast<std::uint32_t>(w);
    for (int byte = 0; byte < 4; ++byte) {  // little-endian whatever the platform
      h ^= (u >> (8 * byte)) & 0xffu;
      h *= 0x100000001b3ull;  // FNV-1a 64 prime
    }
  }
  // splitmix64 finaliser: FNV's low bits mix poorly on short inputs; this spreads every bit.
  h ^= h >> 30;
  h *= 0xbf58476d1ce4e5b9ull;
  h ^= h >> 27;
  h *= 0x94d049bb133111ebull;
  h ^= h >> 31;
  return h;
}

TopologyKey make_topology_key(const Topology& topology, int k) {
  std::vector<std::pair<int, int>> sharp = topology.sharp_edge_pairs();
  for (auto& [a, b] : sharp)
    if (a > b) std::swap(a, b);
  std::sort(sharp.begin(), sharp.end());
  std::vector<int> corners = topology.listed_corners();
  std::sort(corners.begin(), corners.end());

  const auto& faces = topology.faces();
  std::size_t size = 6 + 2 * sharp.size() + corners.size();
  for (const Face& f : faces) size += 1 + static_cast<std::size_t>(f.size());

  TopologyKey key;
  std::vector<std::int32_t>& w = key.words;
  w.reserve(size);
  w.push_back(TopologyKey::kVersion);
  w.push_back(topology.num_vertices());
  w.push_back(k);
  w.push_back(static_cast<std::int32_t>(faces.size()));
  for (const Face& f : faces) {
    w.push_back(f.size());
    for (int i = 0; i < f.size(); ++i) w.push_back(f[i]);
  }
  w.push_back(static_cast<std::int32_t>(sharp.size()));
  for (const auto& [a, b] : sharp) {
    w.push_back(a);
    w.push_back(b);
  }
  w.push_back(static_cast<std::int32_t>(corners.size()));
  for (const int c : corners) w.push_back(c);
  key.hash = hash_words(w);
  return key;
}

std::string TopologyKey::hex() const {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string s(16, '0');
  for (int i = 0; i < 16; ++i) s[15 - i] = kDigits[(hash >> (4 * i)) & 0xfu];
  return s;
}

}  // namespace subflow
