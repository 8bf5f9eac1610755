#include "engine/flow/willmore_flow.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>

#include "engine/core/errors.h"
#include "engine/core/parallel.h"

namespace subflow {

WillmorePattern build_willmore_pattern(const Topology& t, const BasisTable& table, Pieces pieces,
                                       std::vector<ConormalSide> sides) {
  WillmorePattern p;
  p.pieces = std::move(pieces);
  p.sides = std::move(sides);
  const std::vector<char> moving = moving_vertices(t);
  const int V = t.num_vertices();
  p.x_block.assign(V, -1);
  p.y_block_interior.assign(V, -1);
  for (int v = 0; v < V; ++v)
    if (moving[v]) {
      p.x_block[v] = p.num_blocks++;
      p.y_block_interior[v] = p.num_blocks++;
    }
  std::map<std::pair<int, int>, int> side_of;
  for (const ConormalSide& s : p.sides) {
    p.side_block.push_back(p.num_blocks);
    side_of[{s.vertex, s.piece}] = p.num_blocks++;
  }
  auto y_block = [&](int v, int piece) {
    if (p.y_block_interior[v] >= 0) return p.y_block_interior[v];
    auto it = side_of.find({v, piece});
    return it == side_of.end() ? -1 : it->second;
  };
  // Visits every (a, b) of every element with the blocks of a's and b's unknowns (or -1).
  auto for_each_pair = [&](auto&& fn) {
    for (int e = 0; e < table.num_elements; ++e) {
      const int n = table.support_size(e), piece = p.pieces.face_piece[e];
      const int* s = table.element_support(e);
      for (int a = 0; a < n; ++a) {
        const int xa = p.x_block[s[a]], ya = y_block(s[a], piece);
        for (int b = 0; b < n; ++b) fn(e, xa, ya, p.x_block[s[b]], y_block(s[b], piece));
      }
    }
  };
  // Block pattern.
  std::vector<std::vector<int>> row(p.num_blocks);
  for_each_pair([&](int, int xa, int ya, int xb, int yb) {
    if (xa >= 0 && xb >= 0) row[xa].push_back(xb);
    if (xa >= 0 && yb >= 0) row[xa].push_back(yb);
    if (ya >= 0 && xb >= 0) row[ya].push_back(xb);
    if (ya >= 0 && yb >= 0) row[ya].push_back(yb);
  });
  for (auto& r : row) {
    std::sort(r.begin(), r.end());
    r.erase(std::unique(r.begin(), r.end()), r.end());
  }
  std::vector<char> is_x(p.num_blocks, 0);
  for (const int b : p.x_block)
    if (b >= 0) is_x[b] = 1;
  // Only the coupling τ(C − B − D) (position rows, 𝐇 columns) has full 3x3 blocks; mass and
  // stiffness blocks are multiples of I3 and store their diagonal alone. Scalar row 3R + r holds,
  // per block C of block row R in order, columns 3C..3C+2 (full) or 3C + r (diagonal): the
  // offset of a block within the row is the same for r = 0, 1, 2.
  auto full = [&](int R, int C) { return is_x[R] && !is_x[C]; };
  std::vector<std::vector<int>> offset(p.num_blocks);
  const int N = 3 * p.num_blocks;
  std::vector<int> outer(N + 1, 0), inner;
  for (int R = 0; R < p.num_blocks; ++R) {
    int width = 0;
    for (int C : row[R]) {
      offset[R].push_back(width);
      width += full(R, C) ? 3 : 1;
    }
    for (int r = 0; r < 3; ++r) {
      for (int C : row[R])
        if (full(R, C))
          for (int c = 0; c < 3; ++c) inner.push_back(3 * C + c);
        else
          inner.push_back(3 * C + r);
      outer[3 * R + r + 1] = static_cast<int>(inner.size());
    }
  }
  p.matrix.resize(N, N);
  p.matrix.resizeNonZeros(static_cast<Eigen::Index>(inner.size()));
  std::copy(outer.begin(), outer.end(), p.matrix.outerIndexPtr());
  std::copy(inner.begin(), inner.end(), p.matrix.innerIndexPtr());
  std::fill(p.matrix.valuePtr(), p.matrix.valuePtr() + inner.size(), 0.0);
  p.blocks = BlockMatrix::from_scalar(p.matrix, p.block_source);
  // Scatter: where each block's values start in p.blocks, through the scalar entry of its
  // first row and column.
  std::vector<int> value_of(inner.size(), -1);
  for (std::size_t k = 0; k < p.block_source.size(); ++k) value_of[p.block_source[k]] = static_cast<int>(k);
  auto position = [&](int R, int C) {
    if (R < 0 || C < 0) return -1;
    const auto k = std::lower_bound(row[R].begin(), row[R].end(), C) - row[R].begin();
    return value_of[outer[3 * R] + offset[R][static_cast<std::size_t>(k)]];
  };
  p.scatter_first.push_back(0);
  int current = 0;
  for_each_pair([&](int e, int xa, int ya, int xb, int yb) {
    for (; current < e; ++current) p.scatter_first.push_back(p.scatter.size());
    p.scatter.push_back(position(xa, xb));
    p.scatter.push_back(position(xa, yb));
    p.scatter.push_back(position(ya, xb));
    p.scatter.push_back(position(ya, yb));
  });
  for (; current < table.num_elements; ++current) p.scatter_first.push_back(p.scatter.size());
  p.y_of_support.resize(table.support.size());
  for (int e = 0; e < table.num_elements; ++e)
    for (int a = table.support_first[e]; a < table.support_first[e + 1]; ++a)
      p.y_of_support[a] = y_block(table.support[a], p.pieces.face_piece[e]);
  // The piece of each block: a moving vertex lies inside one piece (no sharp edge), a side is
  // the side of one.
  p.block_piece.assign(p.num_blocks, 0);
  for (int f = 0; f < t.num_faces(); ++f)
    for (int k = 0; k < t.face_size(f); ++k) {
      const int v = t.face(f).v[k];
      if (p.x_block[v] >= 0) p.block_piece[p.x_block[v]] = p.block_piece[p.y_block_interior[v]] = p.pieces.face_piece[f];
    }
  for (std::size_t i = 0; i < p.sides.size(); ++i) p.block_piece[p.side_block[i]] = p.sides[i].piece;
  p.edges.reserve(t.num_edges());
  for (int e = 0; e < t.num_edges(); ++e) p.edges.push_back(t.edge_vertices(e));
  return p;
}

WillmoreStepper::WillmoreStepper(const BasisTable& table, const WillmorePattern& pattern, StaleLuOptions solver)
    : table_(table),
      pattern_(pattern),
      system_(pattern.blocks),
      rhs_(3 * pattern.num_blocks),
      solver_(solver) {
  block_vertex_.assign(pattern.num_blocks, -1);
  for (int v = 0; v < static_cast<int>(pattern.x_block.size()); ++v) {
    if (pattern.x_block[v] >= 0) block_vertex_[pattern.x_block[v]] = v;
    if (pattern.y_block_interior[v] >= 0) block_vertex_[pattern.y_block_interior[v]] = v;
  }
  for (std::size_t i = 0; i < pattern.sides.size(); ++i) block_vertex_[pattern.side_block[i]] = pattern.sides[i].vertex;
}

void WillmoreStepper::set_threads(int threads) {
  threads_ = threads;
  bands_ = element_bands(table_, threads);
  element_.resize(bands_.band.size());
}

void WillmoreStepper::assemble(const std::vector<KnotGeometry>& geometry, const Points& X, double tau) {
  if (element_.empty()) set_threads(1);
  std::fill(system_.values(), system_.values() + system_.num_values(), 0.0);
  rhs_.setZero();
  normal_.assign(table_.num_control, Eigen::Vector3d::Zero());
  // Boundary integrals: ½ b on the rows of the sides' 𝐇 blocks.
  for (std::size_t i = 0; i < pattern_.sides.size(); ++i)
    rhs_.segment<3>(3 * pattern_.side_block[i]) += 0.5 * pattern_.sides[i].integral;
  run_chunks(static_cast<int>(element_.size()),
             [&](int c) { assemble_elements(bands_.band[c], geometry, X, tau, element_[c]); });
  assemble_elements(bands_.straddling, geometry, X, tau, element_[0]);
  if (shifted_) add_diagonal_shift();
}

void WillmoreStepper::assemble_elements(const std::vector<int>& elements, const std::vector<KnotGeometry>& geometry,
                                        const Points& X, double tau, WillmoreElementMatrices& element) {
  const WillmorePattern& p = pattern_;
  double* const values = system_.values();
  double* const rhs = rhs_.data();
  InterruptionTicker ticker(interruption_, kElementsPerCheck);
  for (const int e : elements) {
    ticker.tick();
    const int n = table_.support_size(e);
    const int* s = table_.element_support(e);
    const int* y_of = p.y_of_support.data() + table_.support_first[e];
    element.reset(n);
    for (int q = table_.knot_first[e]; q < table_.knot_first[e + 1]; ++q) {
      const double* phi = table_.basis(q, e, kValue);
      element.add_knot(geometry[q], phi, table_.basis(q, e, kDs), table_.basis(q, e, kDt));
      for (int a = 0; a < n; ++a) normal_[s[a]] += (phi[a] * geometry[q].dA) * geometry[q].n;
    }
    element.finish();
    const int* k = p.scatter.data() + p.scatter_first[e];
    const double* const upper = element.upper_data();
    const double* const transport = element.transport_data();
    const std::size_t packed = element.packed_size(), full = element.transport_stride();
    for (int a = 0; a < n; ++a) {
      const int xa = p.x_block[s[a]], ya = y_of[a];
      for (int b = 0; b < n; ++b) {
        const int* kab = k + 4 * (static_cast<std::size_t>(a) * n + b);
        const std::size_t ab = element.packed_index(a, b), a_b = static_cast<std::size_t>(a) * n + b;
        const double m = upper[ab], l = upper[packed + ab];
        const bool b_moves = p.x_block[s[b]] >= 0;
        if (xa >= 0) {
          if (kab[0] >= 0) values[kab[0]] += m;
          if (kab[1] >= 0) {  // the full block, column by column (BlockMatrix::kFullValues)
            static constexpr int kIndex[3][3] = {{0, 1, 2}, {1, 3, 4}, {2, 4, 5}};
            double* entry = values + kab[1];
            for (int c = 0; c < 3; ++c)
              for (int r = 0; r < 3; ++r)
                entry[3 * c + r] += tau * (upper[(2 + kIndex[r][c]) * packed + ab] - transport[(3 * r + c) * full + a_b]);
          }
          if (b_moves)
            for (int r = 0; r < 3; ++r) rhs[3 * xa + r] += m * X(s[b], r);
        }
        if (ya >= 0) {
          if (kab[2] >= 0) values[kab[2]] += 0.5 * l;
          if (kab[3] >= 0) values[kab[3]] += m;
          if (!b_moves)
            for (int r = 0; r < 3; ++r) rhs[3 * ya + r] -= 0.5 * l * X(s[b], r);
        }
      }
    }
  }
}

void WillmoreStepper::add_diagonal_shift() {
  double* const values = system_.values();
  if (diagonal_.empty()) {
    for (int b = 0; b < system_.size(); ++b)
      if (const std::ptrdiff_t k = system_.value_index(b, b); k >= 0) diagonal_.push_back(static_cast<std::size_t>(k));
    double largest = 0;
    for (const std::size_t k : diagonal_) largest = std::max(largest, std::abs(values[k]));
    shift_ = kSingularShift * largest;
  }
  for (const std::size_t k : diagonal_) values[k] += shift_;
}

SolveReport WillmoreStepper::solve(Points& X) {
  SolveReport report;
  if (pattern_.num_blocks == 0) return report;
  interruption_.check();
  // Starting guess: the quadratic extrapolation of the last three solutions (linear after two),
  // which leaves a residual of third order in the step instead of first. Multigrid iterations
  // cut the residual about 2x each, so this saves a few per step (Fig. 1 sheet: 8.2 instead of
  // 9.95 with the linear guess, the earlier square Fig. 6 sheet: 14.2 instead of 17.9; with two
  // smoothing sweeps each way).
  if (older_.size() == solution_.size() && previous_.size() == solution_.size() && solution_.size() > 0) {
    guess_.noalias() = 3 * solution_ - 3 * previous_ + older_;
    older_.swap(previous_);
    previous_.swap(solution_);
    solution_.swap(guess_);
  } else if (previous_.size() == solution_.size() && solution_.size() > 0) {
    guess_.noalias() = 2 * solution_ - previous_;
    older_ = previous_;
    previous_.swap(solution_);
    solution_.swap(guess_);
  } else {
    previous_ = solution_;
  }
  if (!multigrid_ && !multigrid_failed_ &&
      (solver_choice_ == WillmoreSolver::Multigrid ||
       (solver_choice_ == WillmoreSolver::Automatic && 3 * pattern_.num_blocks >= kMultigridFromUnknowns)))
    start_multigrid();
  // The stale factors (or the kept coarse multigrid levels) precondition through the rotations
  // that take each vertex's normal at the last factorisation (or build) to its normal now:
  // most of what changes in the system while the surface bends is its normal directions
  // turning (n nᵀ in B and C, ∇n in D).
  for (Eigen::Vector3d& n : normal_) n.normalize();
  if (factored_normal_.size() == normal_.size()) {
    rotation_.resize(pattern_.num_blocks);
    for (int B = 0; B < pattern_.num_blocks; ++B) {
      const int v = block_vertex_[B];
      rotation_[B] = Eigen::Quaterniond::FromTwoVectors(factored_normal_[v], normal_[v]).toRotationMatrix();
    }
    if (multigrid_) multigrid_->set_rotation(rotation_);
    else solver_.set_rotation(rotation_);
  }
  return multigrid_ ? solve_by_multigrid(X) : solve_by_lu(X);
}

SolveReport WillmoreStepper::solve_by_lu(Points& X) {
  SolveReport report;
  StaleLuReport lu;
  try {
    update_scalar_form();
    lu = solver_.solve(A_, rhs_, solution_);
  } catch (const CapacityError& e) {
    if (solver_choice_ == WillmoreSolver::DirectLu || multigrid_failed_)
      throw InvalidInputError("/mesh", std::string("the mesh is too large for the Willmore flow's direct solver: ") + e.what());
    // LU factors beyond the memory limit: multigrid from now on.
    lu_refused_ = true;
    start_multigrid();
    return solve_by_multigrid(X);
  } catch (const NumericalError&) {
    if (shifted_) throw;
    // Some control meshes have linearly dependent limit bases (the cube: the alternating sign
    // pattern on its eight valence-3 vertices subdivides to zero), so every Galerkin matrix
    // shares that null space and the system is singular though consistent. The dependent
    // combinations do not move the surface; a tiny diagonal shift picks the solution without
    // them. Kept for the rest of the run (assemble() adds it again).
    shifted_ = true;
    add_diagonal_shift();
    update_scalar_form();
    lu = solver_.solve(A_, rhs_, solution_);
  }
  if (lu.factorized) factored_normal_ = normal_;
  report.iterations = lu.iterations;
  report.residual = lu.residual;
  write_positions(X);
  return report;
}

void WillmoreStepper::update_scalar_form() const {
  if (A_.nonZeros() == 0) A_ = pattern_.matrix;
  system_.scatter(pattern_.block_source, A_);
}

void WillmoreStepper::write_positions(Points& X) const {
  if (!solution_.allFinite()) throw NumericalError("the Willmore step produced non-finite values");
  for (int v = 0; v < static_cast<int>(pattern_.x_block.size()); ++v)
    if (pattern_.x_block[v] >= 0) X.row(v) = solution_.segment<3>(3 * pattern_.x_block[v]).transpose();
}

MultigridNodes WillmoreStepper::multigrid_nodes() const {
  MultigridNodes nodes;
  nodes.num_nodes = table_.num_control;
  nodes.block_node = block_vertex_;
  nodes.block_is_position.assign(pattern_.num_blocks, 0);
  for (int b : pattern_.x_block)
    if (b >= 0) nodes.block_is_position[b] = 1;
  nodes.edges = pattern_.edges;
  nodes.block_group = pattern_.block_piece;
  return nodes;
}

void WillmoreStepper::start_multigrid() {
  MultigridSolverOptions options = multigrid_options_;
  options.multigrid.threads = std::min(threads_, 2);
  multigrid_ = std::make_unique<MultigridSolver>(multigrid_nodes(), options);
  multigrid_->set_interruption(interruption_);
}

SolveReport WillmoreStepper::solve_by_multigrid(Points& X) {
  MultigridReport mg;
  try {
    mg = multigrid_->solve(system_, rhs_, solution_);
  } catch (const NumericalError&) {
    // Not converged: a mesh the multigrid serves badly (strongly stretched cells converge
    // slowly under pointwise smoothing), or a singular system. LU from now on where it fits.
    if (solver_choice_ == WillmoreSolver::Automatic && !lu_refused_) {
      multigrid_.reset();
      multigrid_failed_ = true;
      solution_ = previous_;
      return solve_by_lu(X);
    }
    if (shifted_) throw;
    // A singular system (linearly dependent limit bases, see solve()): shifted, and the
    // hierarchy built afresh from the shifted matrix.
    shifted_ = true;
    add_diagonal_shift();
    multigrid_->invalidate();
    solution_ = previous_;
    mg = multigrid_->solve(system_, rhs_, solution_);
  }
  if (mg.rebuilt) factored_normal_ = normal_;
  SolveReport report;
  report.iterations = mg.iterations;
  report.residual = mg.residual;
  write_positions(X);
  return report;
}

}  // namespace subflow
