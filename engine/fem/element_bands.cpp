#include "engine/fem/element_bands.h"

#include <algorithm>
#include <numeric>

namespace subflow {

ElementBands element_bands(const BasisTable& table, int threads) {
  threads = std::max(1, std::min(threads, table.num_elements));
  ElementBands bands;
  bands.band.resize(static_cast<std::size_t>(threads));
  if (threads == 1) {
    bands.band[0].resize(static_cast<std::size_t>(table.num_elements));
    std::iota(bands.band[0].begin(), bands.band[0].end(), 0);
    return bands;
  }
  const int V = table.num_control;
  std::vector<std::vector<int>> elements_of(static_cast<std::size_t>(V));
  for (int e = 0; e < table.num_elements; ++e)
    for (int a = 0; a < table.support_size(e); ++a) elements_of[table.element_support(e)[a]].push_back(e);
  std::vector<char> element_seen(static_cast<std::size_t>(table.num_elements));
  // Appends the vertices reachable from root to `visited` in breadth-first order.
  auto search = [&](int root, std::vector<char>& seen, std::vector<int>& visited) {
    std::fill(element_seen.begin(), element_seen.end(), 0);
    const std::size_t begin = visited.size();
    seen[root] = 1;
    visited.push_back(root);
    for (std::size_t h = begin; h < visited.size(); ++h)
      for (const int e : elements_of[visited[h]]) {
        if (element_seen[e]) continue;
        element_seen[e] = 1;
        for (int a = 0; a < table.support_size(e); ++a) {
          const int w = table.element_support(e)[a];
          if (!seen[w]) {
            seen[w] = 1;
            visited.push_back(w);
          }
        }
      }
  };
  std::vector<int> order, probe;
  order.reserve(static_cast<std::size_t>(V));
  std::vector<char> seen(static_cast<std::size_t>(V)), probe_seen(static_cast<std::size_t>(V));
  for (int v = 0; v < V; ++v) {
    if (seen[v] || elements_of[v].empty()) continue;
    probe.clear();
    search(v, probe_seen, probe);         // the last vertex reached is far from v ...
    search(probe.back(), seen, order);  // ... and the bands are slabs away from it
  }
  std::vector<int> band_of(static_cast<std::size_t>(V), -1);
  for (std::size_t i = 0; i < order.size(); ++i)
    band_of[order[i]] = static_cast<int>(i * static_cast<std::size_t>(threads) / order.size());
  for (int e = 0; e < table.num_elements; ++e) {
    const int* support = table.element_support(e);
    const int b = band_of[support[0]];
    bool within = true;
    for (int a = 1; a < table.support_size(e) && within; ++a) within = band_of[support[a]] == b;
    (within ? bands.band[b] : bands.straddling).push_back(e);
  }
  return bands;
}

}  // namespace subflow
