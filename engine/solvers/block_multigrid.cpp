#include "engine/solvers/block_multigrid.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "engine/core/errors.h"
#include "engine/core/parallel.h"

// The row products' vector values never cross a call (block_matrix.h); GCC's note about their
// ABI without AVX comes at the end of this file, where the templates are instantiated.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace subflow {

namespace {

constexpr double kJacobiWeight = 2.0 / 3.0;  // damping of the prolongation's smoothing step
// Damping of the Gauss–Seidel corrections. Measured with two sweeps each way (GMRES iterations
// from a cold start to 1e-10, on the 43k-vertex sheet / the earlier square Fig. 6 sheet /
// Fig. 1): 0.5: 47 / – / –; 0.6: 40 / 35 / 23; 0.7: 35 / 31 / 20; 0.8: 32 / 28 / 19;
// 1.0 (undamped): 65–71 / 32 / 19.
constexpr double kSmoothingWeight = 0.8;

/// A sparse matrix by rows with scalar weights (the transfers between levels).
struct WeightRows {
  std::vector<int> first{0}, col;
  std::vector<double> weight;
  void add(int c, double w) { col.push_back(c), weight.push_back(w); }
  void end_row() { first.push_back(static_cast<int>(col.size())); }
  int rows() const { return static_cast<int>(first.size()) - 1; }
};

WeightRows transpose(const WeightRows& p, int cols) {
  std::vector<int> count(cols + 1, 0);
  for (int c : p.col) ++count[c + 1];
  WeightRows t;
  t.first.resize(cols + 1);
  for (int c = 0; c < cols; ++c) count[c + 1] += count[c];
  std::copy(count.begin(), count.end(), t.first.begin());
  t.col.resize(p.col.size());
  t.weight.resize(p.col.size());
  for (int r = 0; r < p.rows(); ++r)
    for (int k = p.first[r]; k < p.first[r + 1]; ++k) {
      const int at = count[p.col[k]]++;
      t.col[at] = r, t.weight[at] = p.weight[k];
    }
  return t;
}

}  // namespace

struct BlockMultigrid::Level {
  FloatBlockMatrix a;  // the finest level's: the caller's matrix, rounded
  std::vector<char> is_position;   // per block
  std::vector<int> group;          // per block (MultigridNodes::block_group)
  std::vector<int> node_first{0}, node_block;  // node -> its blocks
  std::vector<int> adjacent_first{0}, adjacent;  // node graph
  // Per node, its block's inverse (row-major, (3m)², rounded to float: a preconditioner needs
  // no more, and the sweeps read half the bytes), and the same with the nodes in reverse order
  // (node i at total − inverse_first[i + 1]) for the backward sweeps. Read in descending
  // order, the one array made backward sweeps on the 43k-vertex sheet 1.5x slower than forward
  // ones (8.5 against 5.6 ms on two threads); with the copy, both take the same time.
  std::vector<float> inverse, inverse_reversed;
  std::vector<std::size_t> inverse_first;
  WeightRows prolongation, restriction;  // from / to the next coarser level (blocks)
  std::vector<double> x, b, residual;    // 3 blocks each
  std::vector<double> node_residual[2];  // per thread, 3 per block of the largest node
  // Two-thread sweeps: the nodes of each half that no node of the other half couples to, and the
  // separator; empty if the level runs on one thread.
  std::vector<int> part[2], separator;

  int num_nodes() const { return static_cast<int>(node_first.size()) - 1; }
  int num_blocks() const { return static_cast<int>(is_position.size()); }

  /// The inverses of the nodes' diagonal blocks, the nodes split in halves over `owner`'s threads.
  void invert_nodes(const BlockMultigrid& owner) {
    if (inverse_first.size() != static_cast<std::size_t>(num_nodes()) + 1) {  // the layout, once per build
      inverse_first.assign(1, 0);
      for (int i = 0; i < num_nodes(); ++i) {
        const int m = 3 * (node_first[i + 1] - node_first[i]);
        inverse_first.push_back(inverse_first.back() + static_cast<std::size_t>(m) * m);
      }
      inverse.resize(inverse_first.back());
      inverse_reversed.resize(inverse_first.back());
    }
    const int n = num_nodes();
    owner.run_halves([&](int c) {
      for (int i = n * c / 2, end = n * (c + 1) / 2; i < end; ++i) {
        if (node_first[i + 1] - node_first[i] == 2) invert_node<6>(i);  // a position and its 𝐇
        else invert_node<Eigen::Dynamic>(i);
      }
    });
  }

  template <int N>
  void invert_node(int i) {
    using Dense = Eigen::Matrix<double, N, N, Eigen::RowMajor>;
    const int first = node_first[i], m = node_first[i + 1] - first;
    Dense d = Dense::Zero(3 * m, 3 * m);
    for (int s = 0; s < m; ++s)
      for (int t = 0; t < m; ++t) {
        double block[9] = {};
        a.add_block(node_block[first + s], node_block[first + t], block);
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c) d(3 * s + r, 3 * t + c) = block[3 * r + c];
      }
    const Eigen::PartialPivLU<Dense> lu(d);
    const double determinant = lu.determinant();
    if (!(std::abs(determinant) > 0) || !std::isfinite(determinant))
      throw NumericalError("multigrid: a node's block of the Willmore system is singular");
    using FloatDense = Eigen::Matrix<float, N, N, Eigen::RowMajor>;
    Eigen::Map<FloatDense>(inverse.data() + inverse_first[i], 3 * m, 3 * m) = lu.inverse().template cast<float>();
    std::copy(inverse.data() + inverse_first[i], inverse.data() + inverse_first[i + 1],
              inverse_reversed.data() + (inverse_first.back() - inverse_first[i + 1]));
  }
};

BlockMultigrid::BlockMultigrid(MultigridNodes nodes, Options options) : nodes_(std::move(nodes)), options_(options) {
  if (options_.threads > 1) team_ = std::make_unique<ThreadTeam>();
}

void BlockMultigrid::run_halves(const std::function<void(int half)>& work) const {
  if (team_) {
    team_->run(work);
  } else {
    work(0);
    work(1);
  }
}
BlockMultigrid::~BlockMultigrid() = default;

int BlockMultigrid::level_blocks(int l) const { return levels_[l]->num_blocks(); }
const FloatBlockMatrix& BlockMultigrid::fine_matrix() const { return levels_.front()->a; }

namespace {

/// A node graph by rows.
struct Graph {
  std::vector<int> first{0}, adjacent;
  int degree(int i) const { return first[i + 1] - first[i]; }
};

/// Greedy aggregation: a free node whose neighbours are all free takes them; the rest join
/// a neighbouring aggregate (reached within a few passes) or start their own. Returns each
/// node's aggregate and their number.
std::vector<int> aggregate(const Graph& graph, int& count) {
  const int n = static_cast<int>(graph.first.size()) - 1;
  std::vector<int> agg(n, -1);
  count = 0;
  for (int i = 0; i < n; ++i) {
    if (agg[i] >= 0) continue;
    bool free = true;
    for (int k = graph.first[i]; k < graph.first[i + 1] && free; ++k) free = agg[graph.adjacent[k]] < 0;
    if (!free) continue;
    agg[i] = count;
    for (int k = graph.first[i]; k < graph.first[i + 1]; ++k) agg[graph.adjacent[k]] = count;
    ++count;
  }
  for (int pass = 0; pass < 3; ++pass)
    for (int i = 0; i < n; ++i) {
      if (agg[i] >= 0) continue;
      for (int k = graph.first[i]; k < graph.first[i + 1]; ++k)
        if (agg[graph.adjacent[k]] >= 0) {
          agg[i] = agg[graph.adjacent[k]];
          break;
        }
    }
  for (int i = 0; i < n; ++i)
    if (agg[i] < 0) agg[i] = count++;
  return agg;
}

/// Rows of a block product, each entry one value (a multiple of I3) or a full block in the
/// matrices' layout (BasicBlockMatrix::kFullValues).
struct BlockRows {
  std::vector<int> first{0}, col;
  std::vector<char> full;
  std::vector<std::size_t> value_at;  // per entry
  std::vector<double> values;
};

/// Sums into a 3x3 block (or its I3 multiple) per coarse column, for one row at a time.
class RowAccumulator {
 public:
  explicit RowAccumulator(int columns) : acc_(kFull * static_cast<std::size_t>(columns), 0.0), where_(columns, 0), full_(columns, 0) {}
  void add_scalar(int j, double v) {
    touch(j);
    acc_[kFull * static_cast<std::size_t>(j)] += v;
  }
  template <class T>
  void add_full(int j, double w, const T* v) {
    touch(j);
    double* out = acc_.data() + kFull * static_cast<std::size_t>(j);
    if (!full_[j]) {  // until now a multiple of I3, kept in out[0]
      full_[j] = 1;
      out[4] = out[8] = out[0];  // the diagonal of the column layout
    }
    for (int i = 0; i < kFull; ++i) out[i] += w * v[i];
  }
  template <class T>
  void add(int j, double w, const T* v, bool full) { full ? add_full(j, w, v) : add_scalar(j, w * v[0]); }
  /// Calls emit(j, full, values) for the touched columns in ascending order, and clears them.
  template <class Emit>
  void flush(Emit&& emit) {
    std::sort(touched_.begin(), touched_.end());
    for (int j : touched_) {
      double* out = acc_.data() + kFull * static_cast<std::size_t>(j);
      emit(j, full_[j] != 0, out);
      std::fill(out, out + kFull, 0.0);
      where_[j] = 0, full_[j] = 0;
    }
    touched_.clear();
  }

 private:
  static constexpr int kFull = FloatBlockMatrix::kFullValues;
  void touch(int j) {
    if (!where_[j]) where_[j] = 1, touched_.push_back(j);
  }
  std::vector<double> acc_;
  std::vector<char> where_, full_;
  std::vector<int> touched_;
};

/// C = R A P for block matrices, P and R given by block weights (R = Pᵀ); a coarse block is
/// full where a full fine block contributes to it. Each product's rows are split over the
/// threads.
void galerkin_product(const FloatBlockMatrix& a, const WeightRows& p, const WeightRows& r, int coarse_blocks, int threads,
                      FloatBlockMatrix& c) {
  const int fine = a.size();
  threads = std::max(1, std::min(threads, 2));
  // AP by rows, in one part per thread.
  std::vector<BlockRows> ap(threads);
  const int ap_split = threads == 1 ? fine : fine / 2;
  run_chunks(threads, [&](int t) {
    RowAccumulator acc(coarse_blocks);
    BlockRows& out = ap[t];
    for (int b = t == 0 ? 0 : ap_split, end = t == 0 ? ap_split : fine; b < end; ++b) {
      const float* v = a.row_values(b);
      for (int k = a.row_first(b); k < a.row_end(b); ++k) {
        const bool full = k >= a.row_full_first(b);
        const int f = a.col(k);
        for (int q = p.first[f]; q < p.first[f + 1]; ++q) acc.add(p.col[q], p.weight[q], v, full);
        v += full ? FloatBlockMatrix::kFullValues : 1;
      }
      acc.flush([&](int j, bool full, const double* value) {
        out.col.push_back(j);
        out.full.push_back(full);
        out.value_at.push_back(out.values.size());
        out.values.insert(out.values.end(), value, value + (full ? FloatBlockMatrix::kFullValues : 1));
      });
      out.first.push_back(static_cast<int>(out.col.size()));
    }
  });
  // Rᵀ(AP) by coarse rows, in one matrix per thread, then joined.
  std::vector<FloatBlockMatrix> part(threads);
  const int r_split = threads == 1 ? coarse_blocks : coarse_blocks / 2;
  run_chunks(threads, [&](int t) {
    RowAccumulator acc(coarse_blocks);
    FloatBlockMatrix& out = part[t];
    std::vector<std::pair<int, std::vector<double>>> fulls;
    for (int I = t == 0 ? 0 : r_split, end = t == 0 ? r_split : coarse_blocks; I < end; ++I) {
      for (int q = r.first[I]; q < r.first[I + 1]; ++q) {
        const int b = r.col[q];
        const BlockRows& rows = ap[b < ap_split ? 0 : 1];
        const int row = b < ap_split ? b : b - ap_split;
        for (int k = rows.first[row]; k < rows.first[row + 1]; ++k)
          acc.add(rows.col[k], r.weight[q], rows.values.data() + rows.value_at[k], rows.full[k]);
      }
      out.begin_row();
      std::vector<int> full_cols;
      std::vector<double> full_values;
      acc.flush([&](int j, bool full, const double* value) {
        if (!full) out.add_scalar(j, value[0]);
        else full_cols.push_back(j), full_values.insert(full_values.end(), value, value + FloatBlockMatrix::kFullValues);
      });
      out.start_full();
      for (std::size_t i = 0; i < full_cols.size(); ++i) out.add_full(full_cols[i], full_values.data() + FloatBlockMatrix::kFullValues * i);
      out.end_row();
    }
  });
  c = std::move(part[0]);
  for (int t = 1; t < threads; ++t) c.append_rows(part[t]);
}

/// Breadth-first order of the nodes over the level's graph, each component from a node far
/// from where it was first reached (the farthest node of a first search), so that the first
/// half of the order is one compact piece of the surface whatever the nodes' numbering.
template <class LevelT>
std::vector<int> breadth_first_order(const LevelT& level) {
  const int n = level.num_nodes();
  std::vector<int> order, depth(n, -1);
  order.reserve(n);
  auto search = [&](int start, std::vector<int>& out) {
    const std::size_t first = out.size();
    out.push_back(start);
    depth[start] = 0;
    for (std::size_t q = first; q < out.size(); ++q)
      for (int k = level.adjacent_first[out[q]]; k < level.adjacent_first[out[q] + 1]; ++k) {
        const int j = level.adjacent[k];
        if (depth[j] < 0) depth[j] = depth[out[q]] + 1, out.push_back(j);
      }
  };
  std::vector<int> probe;
  for (int i = 0; i < n; ++i) {
    if (depth[i] >= 0) continue;
    probe.clear();
    search(i, probe);
    const int far = probe.back();
    for (int j : probe) depth[j] = -1;
    search(far, order);
  }
  return order;
}

/// Fills level.part and level.separator: the first half of the nodes in `order` (all nodes),
/// the second half less the separator (its nodes coupled to a block of the first half), each
/// in ascending node order (the order of the matrix rows in memory). False, and nothing
/// filled, when the separator would hold more than an eighth of the nodes.
template <class LevelT>
bool split_in_two(LevelT& level, const std::vector<int>& order) {
  const int n = level.num_nodes();
  std::vector<char> first_half(n, 0);
  for (int k = 0; k < n / 2; ++k) first_half[order[k]] = 1;
  std::vector<int> node_of_block(level.num_blocks());
  for (int i = 0; i < n; ++i)
    for (int k = level.node_first[i]; k < level.node_first[i + 1]; ++k) node_of_block[level.node_block[k]] = i;
  // Coupled either way: a row of the node reads the first half, or a row of the first half
  // reads the node.
  std::vector<char> coupled(n, 0);
  for (int i = 0; i < n; ++i)
    for (int k = level.node_first[i]; k < level.node_first[i + 1]; ++k) {
      const int b = level.node_block[k];
      for (int e = level.a.row_first(b); e < level.a.row_end(b); ++e) {
        const int j = node_of_block[level.a.col(e)];
        if (first_half[i] && !first_half[j]) coupled[j] = 1;
        if (!first_half[i] && first_half[j]) coupled[i] = 1;
      }
    }
  std::vector<int> part[2], separator;
  for (int i = 0; i < n; ++i) {
    if (first_half[i]) part[0].push_back(i);
    else if (coupled[i]) separator.push_back(i);
    else part[1].push_back(i);
  }
  if (separator.size() > static_cast<std::size_t>(n / 8)) return false;
  level.part[0] = std::move(part[0]);
  level.part[1] = std::move(part[1]);
  level.separator = std::move(separator);
  return true;
}

/// Splits at the middle of the node numbering if that gives a small separator (a numbering
/// with locality, kept because Gauss–Seidel in it converges best: on the earlier, square Fig. 6 sheet 23
/// iterations per step against 35 for the breadth-first split), else at the middle of a
/// breadth-first order (the Fig. 1 strip, numbered across its width).
template <class LevelT>
void split_for_two_threads(LevelT& level) {
  std::vector<int> numbering(level.num_nodes());
  for (int i = 0; i < level.num_nodes(); ++i) numbering[i] = i;
  if (!split_in_two(level, numbering)) split_in_two(level, breadth_first_order(level));
}

}  // namespace

void BlockMultigrid::build(const BlockMatrix& a) {
  levels_.clear();
  rotation_.clear();
  auto fine = std::make_unique<Level>();
  fine->a.assign(a);
  fine->is_position = nodes_.block_is_position;
  fine->group = nodes_.block_group.empty() ? std::vector<int>(nodes_.block_node.size(), 0) : nodes_.block_group;
  {  // nodes with blocks, numbered in node order; the graph among them
    std::vector<int> node_of(nodes_.num_nodes, -1), count(nodes_.num_nodes, 0);
    for (int node : nodes_.block_node) ++count[node];
    int used = 0;
    for (int v = 0; v < nodes_.num_nodes; ++v)
      if (count[v] > 0) node_of[v] = used++;
    std::vector<std::vector<int>> blocks(used), adjacent(used);
    for (int b = 0; b < static_cast<int>(nodes_.block_node.size()); ++b) blocks[node_of[nodes_.block_node[b]]].push_back(b);
    for (auto [u, v] : nodes_.edges) {
      const int i = node_of[u], j = node_of[v];
      if (i < 0 || j < 0 || i == j) continue;
      adjacent[i].push_back(j), adjacent[j].push_back(i);
    }
    for (int i = 0; i < used; ++i) {
      fine->node_block.insert(fine->node_block.end(), blocks[i].begin(), blocks[i].end());
      fine->node_first.push_back(static_cast<int>(fine->node_block.size()));
      std::sort(adjacent[i].begin(), adjacent[i].end());
      adjacent[i].erase(std::unique(adjacent[i].begin(), adjacent[i].end()), adjacent[i].end());
      fine->adjacent.insert(fine->adjacent.end(), adjacent[i].begin(), adjacent[i].end());
      fine->adjacent_first.push_back(static_cast<int>(fine->adjacent.size()));
    }
  }
  levels_.push_back(std::move(fine));

  const int coarsest_size = std::clamp(levels_.front()->num_blocks() / 30, std::min(options_.coarsest_blocks_floor, options_.coarsest_blocks),
                                  options_.coarsest_blocks);
  while (static_cast<int>(levels_.size()) < options_.max_levels && levels_.back()->num_blocks() > coarsest_size) {
    Level& f = *levels_.back();
    int aggregates = 0;
    Graph graph;
    graph.first = f.adjacent_first, graph.adjacent = f.adjacent;
    const std::vector<int> agg = aggregate(graph, aggregates);
    if (aggregates > 0.8 * f.num_nodes()) break;  // no longer coarsening (a mesh of many pieces)
    auto c = std::make_unique<Level>();
    // Coarse blocks: per aggregate one block of each (kind, group) its members have. Groups
    // keep apart what the fine system keeps apart: 𝐇 is discontinuous across a sharp curve,
    // one unknown per side, and a coarse block shared by both sides could not correct that.
    struct Key {
      bool position;
      int group;
      int block;
    };
    std::vector<std::vector<Key>> keys(aggregates);
    auto find = [&](int g, bool position, int group) {
      for (const Key& k : keys[g])
        if (k.position == position && k.group == group) return k.block;
      return -1;
    };
    for (int i = 0; i < f.num_nodes(); ++i)
      for (int k = f.node_first[i]; k < f.node_first[i + 1]; ++k) {
        const int b = f.node_block[k];
        if (find(agg[i], f.is_position[b], f.group[b]) < 0) keys[agg[i]].push_back({f.is_position[b] != 0, f.group[b], 0});
      }
    for (int g = 0; g < aggregates; ++g) {
      for (Key& k : keys[g]) {
        k.block = c->num_blocks();
        c->is_position.push_back(k.position);
        c->group.push_back(k.group);
        c->node_block.push_back(k.block);
      }
      c->node_first.push_back(static_cast<int>(c->node_block.size()));
    }
    // Coarse graph: aggregates joined by a fine edge.
    {
      std::vector<std::vector<int>> adjacent(aggregates);
      for (int i = 0; i < f.num_nodes(); ++i)
        for (int k = f.adjacent_first[i]; k < f.adjacent_first[i + 1]; ++k)
          if (agg[i] != agg[f.adjacent[k]]) adjacent[agg[i]].push_back(agg[f.adjacent[k]]);
      for (auto& list : adjacent) {
        std::sort(list.begin(), list.end());
        list.erase(std::unique(list.begin(), list.end()), list.end());
        c->adjacent.insert(c->adjacent.end(), list.begin(), list.end());
        c->adjacent_first.push_back(static_cast<int>(c->adjacent.size()));
      }
    }
    // Prolongation: node i's weights (I − ω D⁻¹G) 1_agg over the aggregates (G the graph's
    // Laplacian), to the coarse
    // blocks of the fine block's kind and group, scaled to sum 1 (constants stay constants
    // up to a curve).
    std::vector<double> weight(aggregates, 0.0);
    std::vector<int> touched;
    std::vector<int> block_node(f.num_blocks());
    for (int i = 0; i < f.num_nodes(); ++i)
      for (int k = f.node_first[i]; k < f.node_first[i + 1]; ++k) block_node[f.node_block[k]] = i;
    for (int b = 0; b < f.num_blocks(); ++b) {
      const int i = block_node[b];
      const int degree = graph.degree(i);
      touched.assign(1, agg[i]);
      weight[agg[i]] = degree > 0 ? 1 - kJacobiWeight : 1.0;
      for (int k = graph.first[i]; k < graph.first[i + 1]; ++k) {
        const int g = agg[graph.adjacent[k]];
        if (weight[g] == 0 && g != agg[i]) touched.push_back(g);
        weight[g] += kJacobiWeight / degree;
      }
      const std::size_t row = f.prolongation.col.size();
      double sum = 0;
      for (int g : touched) {
        const int coarse = find(g, f.is_position[b], f.group[b]);
        if (coarse >= 0) f.prolongation.add(coarse, weight[g]), sum += weight[g];
        weight[g] = 0;
      }
      for (std::size_t q = row; q < f.prolongation.col.size(); ++q) f.prolongation.weight[q] /= sum;
      f.prolongation.end_row();
    }
    f.restriction = transpose(f.prolongation, c->num_blocks());
    galerkin_product(f.a, f.prolongation, f.restriction, c->num_blocks(), options_.threads, c->a);
    levels_.push_back(std::move(c));
  }
  for (std::size_t l = 0; l + 1 < levels_.size(); ++l) levels_[l]->invert_nodes(*this);
  for (auto& level : levels_) {
    const std::size_t n = 3 * static_cast<std::size_t>(level->num_blocks());
    level->x.assign(n, 0.0), level->b.assign(n, 0.0), level->residual.assign(n, 0.0);
    int largest = 0;
    for (int i = 0; i < level->num_nodes(); ++i) largest = std::max(largest, level->node_first[i + 1] - level->node_first[i]);
    for (auto& r : level->node_residual) r.assign(3 * static_cast<std::size_t>(largest), 0.0);
    if (options_.threads > 1 && level.get() != levels_.back().get()) split_for_two_threads(*level);
  }
  const BlockMatrix::Scalar coarsest = levels_.back()->a.to_scalar();
  coarsest_.analyze(coarsest);
  coarsest_.factorize(coarsest);
}

void BlockMultigrid::set_rotation(const std::vector<Eigen::Matrix3d>& rotation) {
  rotation_.resize(9 * rotation.size());
  for (std::size_t b = 0; b < rotation.size(); ++b)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) rotation_[9 * b + 3 * r + c] = rotation[b](r, c);
}

void BlockMultigrid::refresh_fine(const BlockMatrix& a) {
  FloatBlockMatrix& fine = levels_.front()->a;  // sized by build(), same pattern
  run_halves([&](int c) { fine.copy_values(a, c, 2); });
  if (levels_.size() > 1) levels_.front()->invert_nodes(*this);
}

namespace {

/// x_node += ω D⁻¹ (b − A x)_node for a node of M blocks (M = 0: any number, m); `r` holds
/// 3 m entries.
template <int M, bool kForward>
[[gnu::always_inline]] inline void relax_node(const FloatBlockMatrix& a, const int* blocks, int m, const float* inverse,
                                              const double* b, double* x, double* r) {
  const int count = M > 0 ? M : m;
  double ax[3];
  for (int s = 0; s < count; ++s) {
    const int t = kForward ? s : count - 1 - s;
    if (kForward) a.row_product(blocks[t], x, ax);
    else a.row_product_descending(blocks[t], x, ax);
    for (int c = 0; c < 3; ++c) r[3 * t + c] = b[3 * blocks[t] + c] - ax[c];
  }
  const int n = 3 * count;
  for (int t = 0; t < count; ++t)
    for (int c = 0; c < 3; ++c) {
      const float* row = inverse + (3 * t + c) * n;
      double d = 0;
      for (int j = 0; j < n; ++j) d += row[j] * r[j];
      x[3 * blocks[t] + c] += kSmoothingWeight * d;
    }
}

/// What a sweep reads: the level's matrix, nodes and inverses.
struct SweepData {
  const FloatBlockMatrix& a;
  const int* node_first;
  const int* node_block;
  const float* inverse;
  const float* inverse_reversed;
  const std::size_t* inverse_first;
  std::size_t inverse_total;
};

/// Relaxes nodes order[0 .. count − 1] (or 0 .. count − 1 if order is null) in that order, or
/// in reverse. A node's blocks are the common pair of a position and its 𝐇, or any number of
/// 𝐇 blocks on curves; the reverse sweep reads each row from its end.
template <bool kForward>
[[gnu::always_inline]] inline void sweep_nodes(const SweepData& d, const int* order, int count, const double* b, double* x,
                                               double* r) {
  for (int s = 0; s < count; ++s) {
    const int pos = kForward ? s : count - 1 - s;
    const int i = order ? order[pos] : pos;
    const int first = d.node_first[i], m = d.node_first[i + 1] - first;
    const int* blocks = d.node_block + first;
    const float* inverse = kForward ? d.inverse + d.inverse_first[i] : d.inverse_reversed + (d.inverse_total - d.inverse_first[i + 1]);
    if (m == 2) relax_node<2, kForward>(d.a, blocks, m, inverse, b, x, r);
    else relax_node<0, kForward>(d.a, blocks, m, inverse, b, x, r);
  }
}

// Compiled for AVX2 and for the baseline (the row products' four lanes), chosen at load time.
__attribute__((target_clones("arch=x86-64-v3", "default")))
void sweep_forward(const SweepData& d, const int* order, int count, const double* b, double* x, double* r) {
  sweep_nodes<true>(d, order, count, b, x, r);
}

__attribute__((target_clones("arch=x86-64-v3", "default")))
void sweep_backward(const SweepData& d, const int* order, int count, const double* b, double* x, double* r) {
  sweep_nodes<false>(d, order, count, b, x, r);
}

}  // namespace

void BlockMultigrid::smooth(Level& level, const double* b, double* x, bool forward) {
  const SweepData d{level.a, level.node_first.data(), level.node_block.data(), level.inverse.data(),
                    level.inverse_reversed.data(), level.inverse_first.data(), level.inverse.size()};
  auto sweep = [&](const int* order, int count, double* r) {
    forward ? sweep_forward(d, order, count, b, x, r) : sweep_backward(d, order, count, b, x, r);
  };
  auto sweep_list = [&](const std::vector<int>& nodes, double* r) { sweep(nodes.data(), static_cast<int>(nodes.size()), r); };
  if (level.part[0].empty()) {
    sweep(nullptr, level.num_nodes(), level.node_residual[0].data());
    return;
  }
  if (!forward) sweep_list(level.separator, level.node_residual[0].data());
  run_halves([&](int c) { sweep_list(level.part[c], level.node_residual[c].data()); });
  if (forward) sweep_list(level.separator, level.node_residual[0].data());
}

void BlockMultigrid::residual(const Level& level, const double* b, const double* x, double* out) const {
  const int n = level.num_blocks();
  if (level.part[0].empty()) level.a.residual_rows(0, n, b, x, out);
  else run_halves([&](int c) { c == 0 ? level.a.residual_rows(0, n / 2, b, x, out) : level.a.residual_rows(n / 2, n, b, x, out); });
}

void BlockMultigrid::cycle(std::size_t l, const double* b, double* x) {
  Level& level = *levels_[l];
  const std::size_t n = 3 * static_cast<std::size_t>(level.num_blocks());
  if (l + 1 == levels_.size()) {
    coarsest_.solve(b, x);
    return;
  }
  std::fill(x, x + n, 0.0);
  for (int s = 0; s < options_.smoothing_steps; ++s) smooth(level, b, x, true);
  residual(level, b, x, level.residual.data());
  const bool rotate = l == 0 && rotation_.size() == 9 * static_cast<std::size_t>(level.num_blocks());
  if (rotate)  // Qᵀ r per block (see set_rotation)
    for (int B = 0; B < level.num_blocks(); ++B) {
      const double* q = rotation_.data() + 9 * static_cast<std::size_t>(B);
      double* v = level.residual.data() + 3 * B;
      const double r0 = v[0], r1 = v[1], r2 = v[2];
      for (int c = 0; c < 3; ++c) v[c] = q[c] * r0 + q[3 + c] * r1 + q[6 + c] * r2;
    }
  Level& coarse = *levels_[l + 1];
  const WeightRows& r = level.restriction;
  for (int I = 0; I < r.rows(); ++I) {
    double s[3] = {0, 0, 0};
    for (int q = r.first[I]; q < r.first[I + 1]; ++q)
      for (int c = 0; c < 3; ++c) s[c] += r.weight[q] * level.residual[3 * r.col[q] + c];
    for (int c = 0; c < 3; ++c) coarse.b[3 * I + c] = s[c];
  }
  cycle(l + 1, coarse.b.data(), coarse.x.data());
  const WeightRows& p = level.prolongation;
  for (int B = 0; B < p.rows(); ++B) {
    double e[3] = {0, 0, 0};
    for (int q = p.first[B]; q < p.first[B + 1]; ++q)
      for (int c = 0; c < 3; ++c) e[c] += p.weight[q] * coarse.x[3 * p.col[q] + c];
    if (rotate) {  // Q e
      const double* q = rotation_.data() + 9 * static_cast<std::size_t>(B);
      for (int c = 0; c < 3; ++c) x[3 * B + c] += q[3 * c] * e[0] + q[3 * c + 1] * e[1] + q[3 * c + 2] * e[2];
    } else {
      for (int c = 0; c < 3; ++c) x[3 * B + c] += e[c];
    }
  }
  for (int s = 0; s < options_.smoothing_steps; ++s) smooth(level, b, x, false);
}

void BlockMultigrid::apply(const double* r, double* z) {
  if (levels_.size() == 1) {
    coarsest_.solve(r, z);
    return;
  }
  cycle(0, r, z);
}

}  // namespace subflow
