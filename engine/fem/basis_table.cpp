#include "engine/fem/basis_table.h"

#include <algorithm>
#include <string>
#include <unordered_map>

#include "engine/core/errors.h"
#include "engine/fem/knot_cell.h"
#include "engine/fem/quadrature.h"
#include "engine/patch/regular_cell.h"
#include "engine/patch/regular_patch.h"
#include "engine/subdivision/subdivide.h"

namespace subflow {
namespace {

/// The faces of M(k) around the corners of one face, relabelled locally in a canonical order
/// (corners of the face first, then each corner's fan counter-clockwise from the face), with
/// the sharp tags and listed corners that apply to them.
struct Neighbourhood {
  std::vector<int> global;  // local vertex -> vertex of M(k)
  std::vector<Face> faces;  // local faces; faces[0] is the face itself, in its own vertex order
  SharpTags tags;
  std::string key;          // equal keys <=> identical local configurations
};

class NeighbourhoodBuilder {
 public:
  explicit NeighbourhoodBuilder(const Topology& t) : t_(t), local_(t.num_vertices(), -1) {}

  void build(int f, Neighbourhood& n) {
    n.global.clear();
    n.faces.clear();
    n.tags.edges.clear();
    n.tags.corners.clear();
    n.key.clear();
    seen_faces_.clear();
    add_face(f, t_.face_first(f), n);
    for (int i = 0; i < t_.face_size(f); ++i) {
      const int c = t_.face(f)[i];
      const auto out = t_.outgoing(c);
      const int start = static_cast<int>(std::find(out.begin(), out.end(), t_.face_first(f) + i) - out.begin());
      for (std::size_t m = 0; m < out.size(); ++m) {
        const int h = out[(start + m) % out.size()];
        if (std::find(seen_faces_.begin(), seen_faces_.end(), t_.face_of(h)) == seen_faces_.end()) add_face(t_.face_of(h), h, n);
      }
    }
    for (int v : n.global) local_[v] = -1;
    // Key: faces, sharp edges, listed corners, all in local numbering.
    for (const Face& face : n.faces) {
      n.key += static_cast<char>(face.size());
      for (int i = 0; i < face.size(); ++i) append(n.key, face[i]);
    }
    n.key += '|';
    for (auto [a, b] : n.tags.edges) { append(n.key, a); append(n.key, b); }
    n.key += '|';
    for (int c : n.tags.corners) append(n.key, c);
  }

 private:
  static void append(std::string& key, int x) { key.append(reinterpret_cast<const char*>(&x), sizeof x); }

  int local_of(int v, Neighbourhood& n) {
    if (local_[v] < 0) {
      local_[v] = static_cast<int>(n.global.size());
      n.global.push_back(v);
      if (std::binary_search(t_.listed_corners().begin(), t_.listed_corners().end(), v)) n.tags.corners.push_back(local_[v]);
    }
    return local_[v];
  }

  /// Adds face_of(h) with its vertices starting at origin(h).
  void add_face(int f, int h, Neighbourhood& n) {
    seen_faces_.push_back(f);
    Face face;
    const int size = t_.face_size(f);
    for (int i = 0; i < size; ++i, h = t_.next(h)) face.v[i] = local_of(t_.origin(h), n);
    for (int i = 0, g = h; i < size; ++i, g = t_.next(g)) {
      const int e = t_.edge_of(g);
      if (t_.edge_sharp(e) && !t_.edge_boundary(e)) n.tags.edges.emplace_back(face[i], face[(i + 1) % size]);
    }
    n.faces.push_back(face);
  }

  const Topology& t_;
  std::vector<int> local_;
  std::vector<int> seen_faces_;
};

/// An outer vertex can be touched by faces of the neighbourhood that do not connect around
/// it; it then gets one local copy per fan (its own rule never reaches the face's cells).
/// Returns, for every local vertex after the split, the vertex it copies.
std::vector<int> split_nonmanifold(std::vector<Face>& faces, int num_vertices) {
  const int V = num_vertices;
  std::vector<int> original(V);
  for (int v = 0; v < V; ++v) original[v] = v;
  std::vector<std::vector<std::pair<int, int>>> corners(V);  // (face, corner) per vertex
  for (int f = 0; f < static_cast<int>(faces.size()); ++f)
    for (int i = 0; i < faces[f].size(); ++i) corners[faces[f][i]].emplace_back(f, i);
  for (int v = 0; v < V; ++v) {
    auto& cs = corners[v];
    if (cs.size() < 2) continue;
    // Union-find over the corners of v: two corners join when their faces share an edge at v.
    std::vector<int> parent(cs.size());
    for (std::size_t i = 0; i < cs.size(); ++i) parent[i] = static_cast<int>(i);
    auto find = [&](int x) { while (parent[x] != x) x = parent[x] = parent[parent[x]]; return x; };
    auto neighbours = [&](std::pair<int, int> c) {
      const Face& f = faces[c.first];
      return std::pair{f[(c.second + 1) % f.size()], f[(c.second + f.size() - 1) % f.size()]};
    };
    for (std::size_t i = 0; i < cs.size(); ++i)
      for (std::size_t j = i + 1; j < cs.size(); ++j) {
        auto [a1, b1] = neighbours(cs[i]);
        auto [a2, b2] = neighbours(cs[j]);
        if (a1 == b2 || b1 == a2 || a1 == a2 || b1 == b2) parent[find(static_cast<int>(i))] = find(static_cast<int>(j));
      }
    std::vector<int> copy_of_root(cs.size(), -1);
    for (std::size_t i = 0; i < cs.size(); ++i) {
      const int r = find(static_cast<int>(i));
      if (r == find(0)) continue;
      if (copy_of_root[r] < 0) {
        copy_of_root[r] = static_cast<int>(original.size());
        original.push_back(v);
      }
      faces[cs[i].first].v[cs[i].second] = copy_of_root[r];
    }
  }
  return original;
}

/// Basis weights of the local level-k vertices at the knots of local face 0.
struct LocalKnots {
  int num_local = 0;
  std::vector<std::vector<double>> w;  // per knot: kNumDerivatives x num_local
  std::vector<double> weight;          // per knot
};

template <class Basis, std::size_t N>
void add_patch(const Basis& b, const std::array<int, N>& points, const SparseMatrix& C, std::vector<double>& w, int n) {
  const std::array<const double*, kNumDerivatives> rows = {b.f.data(), b.du.data(), b.dv.data(),
                                                            b.duu.data(), b.duv.data(), b.dvv.data()};
  for (std::size_t l = 0; l < N; ++l)
    for (SparseMatrix::InnerIterator it(C, points[l]); it; ++it)
      for (int d = 0; d < kNumDerivatives; ++d) w[d * n + it.col()] += rows[d][l] * it.value();
}

LocalKnots evaluate_local(const Neighbourhood& nb) {
  const int n = static_cast<int>(nb.global.size());
  std::vector<Face> faces = nb.faces;
  const std::vector<int> original = split_nonmanifold(faces, n);
  const int n_split = static_cast<int>(original.size());
  SharpTags tags = nb.tags;
  if (n_split > n) {  // tags at split (outer) vertices cannot matter: drop them
    std::vector<char> split(n, 0);
    for (int c = n; c < n_split; ++c) split[original[c]] = 1;
    std::erase_if(tags.edges, [&](auto e) { return split[e.first] || split[e.second]; });
    std::erase_if(tags.corners, [&](int c) { return split[c] != 0; });
  }
  Topology level = Topology::build(n_split, std::move(faces), tags);
  SparseMatrix C;  // level-3 local vertices in terms of level-k local vertices
  for (int l = 0; l < 3; ++l) {
    SubdivisionStep step = subdivide(level);
    C = l == 0 ? step.stencil : SparseMatrix(step.stencil * C);
    level = std::move(step.child);
  }
  const int size = nb.faces[0].size();
  LocalKnots out;
  out.num_local = n;
  for (const QuadraturePoint& q : size == 4 ? quad_rule() : triangle_rule()) {
    const KnotCell cell = locate_knot(size, q.u, q.v);
    const int face = cell.cell_face(0);
    std::vector<double> w(kNumDerivatives * n_split, 0.0);
    if (size == 4) {
      const auto points = quad_patch_points(level, face);
      if (!points) throw NumericalError("a quadrature knot's cell is not a regular quad (seed Lemma 1)");
      add_patch(eval_bspline(cell.s, cell.t), *points, C, w, n_split);
    } else {
      const auto points = triangle_patch_points(level, face);
      if (!points) throw NumericalError("a quadrature knot's cell is not a regular triangle (seed Lemma 1)");
      add_patch(eval_box_spline(cell.s, cell.t), *points, C, w, n_split);
    }
    std::vector<double> folded(kNumDerivatives * n, 0.0);  // copies back onto their vertex
    for (int d = 0; d < kNumDerivatives; ++d)
      for (int j = 0; j < n_split; ++j) folded[d * n + original[j]] += w[d * n_split + j];
    out.w.push_back(std::move(folded));
    out.weight.push_back(q.weight * 64);  // the cell is 1/64 of the face in parameter area
  }
  return out;
}

}  // namespace

std::size_t BasisTable::bytes() const {
  return sizeof(*this) + sizeof(int) * (support_first.size() + support.size() + knot_first.size() + knot_face.size()) +
         sizeof(double) * (weight.size() + values.size()) + sizeof(std::size_t) * values_first.size();
}

BasisTable build_basis_table(const Topology& t0, int k) {
  // M(0) -> M(k), globally.
  Topology tk = t0;
  SparseMatrix S;  // #V(k) x #V(0)
  for (int l = 0; l < k; ++l) {
    SubdivisionStep step = subdivide(tk);
    S = l == 0 ? step.stencil : SparseMatrix(step.stencil * S);
    tk = std::move(step.child);
  }
  const int V0 = t0.num_vertices();
  BasisTable table;
  table.level = k;
  table.num_control = V0;
  table.num_elements = t0.num_faces();
  table.support_first.push_back(0);
  table.knot_first.push_back(0);

  NeighbourhoodBuilder builder(tk);
  Neighbourhood nb;
  std::unordered_map<std::string, LocalKnots> cache;
  const int faces_per_element = 1 << (2 * k);
  const int knots_per_element = 4 * faces_per_element;
  const int block = knots_per_element * kNumDerivatives;  // one support vertex's values
  // Per element: knot weights over M(0) accumulated through a slot table into `acc`, laid out
  // [support slot][knot][derivative] so that a new support vertex appends one block.
  std::vector<int> slot(V0, -1), element_support;
  std::vector<double> acc;
  for (int e = 0; e < t0.num_faces(); ++e) {
    element_support.clear();
    acc.clear();
    auto slot_of = [&](int i) {
      if (slot[i] < 0) {
        slot[i] = static_cast<int>(element_support.size());
        element_support.push_back(i);
        acc.resize(acc.size() + block, 0.0);
      }
      return slot[i];
    };
    for (int sub = 0; sub < faces_per_element; ++sub) {
      const int f = e * faces_per_element + sub;
      builder.build(f, nb);
      auto it = cache.find(nb.key);
      if (it == cache.end()) it = cache.emplace(nb.key, evaluate_local(nb)).first;
      const LocalKnots& local = it->second;
      const int nq = static_cast<int>(local.w.size()), n = local.num_local;
      for (int j = 0; j < n; ++j) {
        double wj[4][kNumDerivatives];  // this local vertex's weights at the face's knots
        bool any = false;
        for (int q = 0; q < nq; ++q)
          for (int d = 0; d < kNumDerivatives; ++d) any |= (wj[q][d] = local.w[q][d * n + j]) != 0;
        if (!any) continue;
        auto scatter = [&](int i, double x) {
          const std::size_t a = static_cast<std::size_t>(slot_of(i));  // may grow acc: before data()
          double* out = acc.data() + a * block + (sub * 4) * kNumDerivatives;
          for (int q = 0; q < nq; ++q)
            for (int d = 0; d < kNumDerivatives; ++d) out[q * kNumDerivatives + d] += x * wj[q][d];
        };
        if (k == 0) scatter(nb.global[j], 1.0);
        else
          for (SparseMatrix::InnerIterator s(S, nb.global[j]); s; ++s) scatter(static_cast<int>(s.col()), s.value());
      }
      for (int q = 0; q < nq; ++q) {
        table.weight.push_back(local.weight[q]);
        table.knot_face.push_back(f);
      }
    }
    // Dense blocks per knot: kNumDerivatives rows of support values.
    const int ns = static_cast<int>(element_support.size());
    for (int q = 0; q < knots_per_element; ++q) {
      table.values_first.push_back(table.values.size());
      for (int d = 0; d < kNumDerivatives; ++d)
        for (int a = 0; a < ns; ++a) table.values.push_back(acc[static_cast<std::size_t>(a) * block + q * kNumDerivatives + d]);
    }
    for (int v : element_support) slot[v] = -1;
    table.support.insert(table.support.end(), element_support.begin(), element_support.end());
    table.support_first.push_back(static_cast<int>(table.support.size()));
    table.knot_first.push_back(static_cast<int>(table.weight.size()));
  }
  return table;
}

}  // namespace subflow
