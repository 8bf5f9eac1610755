#pragma once
// The key of the basis cache (ENGINE.md §0, §4 "Per-topology objects"): everything a basis
// table, boundary-curve quadrature, sparsity pattern and scatter map depend on, and nothing
// they do not (positions never enter, so moving vertices keeps the key).
//
// Canonical word sequence (32-bit signed words, in this order):
//   kVersion, #vertices, quadrature level k, #faces,
//   per face in input order: size (3 or 4), then its vertex indices in order,
//   #sharp edges, then the sharp edges (boundary and tagged) as (min, max) pairs, sorted,
//   #listed corners, then the listed corners, sorted.
// Face order and the starting vertex of each face are kept as given: they fix the numbering of
// elements and knots in the basis table, so a rotated face is a different key (a miss, never a
// wrong hit). Sharp edges and corners are sets, so their input order does not matter.
//
// Equality compares the whole word sequence, so a hash collision can never produce a false
// hit. The 64-bit hash is FNV-1a over the words' little-endian bytes followed by the splitmix64
// finaliser: deterministic across runs, compilers and platforms (it is reported to clients as
// the job status `cache.key`).

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "engine/mesh/topology.h"

namespace subflow {

struct TopologyKey {
  /// Bumped whenever the word layout above changes.
  static constexpr std::int32_t kVersion = 1;

  std::uint64_t hash = 0;
  std::vector<std::int32_t> words;  // the canonical sequence described above

  /// The hash as 16 lower-case hexadecimal digits.
  std::string hex() const;
  /// Memory held by the key.
  std::size_t bytes() const { return sizeof(*this) + words.capacity() * sizeof(std::int32_t); }

  friend bool operator==(const TopologyKey& a, const TopologyKey& b) {
    return a.hash == b.hash && a.words == b.words;
  }
};

/// The key of `topology` at quadrature level `k`.
TopologyKey make_topology_key(const Topology& topology, int k);

/// The 64-bit hash used by TopologyKey, over any word sequence.
std::uint64_t hash_words(const std::vector<std::int32_t>& words);

}  // namespace subflow

template <>
struct std::hash<subflow::TopologyKey> {
  std::size_t operator()(const subflow::TopologyKey& key) const noexcept {
    return static_cast<std::size_t>(key.hash);
  }
};
