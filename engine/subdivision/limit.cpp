#include "engine/subdivision/limit.h"

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <unordered_map>
#include <numbers>
#include <span>
#include <string>

#include "engine/core/errors.h"
#include "engine/core/sparse_rows.h"

namespace subflow {
namespace {

/// Masks on a ring, in ring order.
struct RingMasks {
  Eigen::VectorXd position, tangent1, tangent2;
  Eigen::VectorXd cross;  // corners with 2+ faces: the sector's cross tangent (else empty)
  bool corner = false;
};

/// Left eigenvector of `local` for eigenvalue 1, normalised to sum 1: solve
/// (localᵀ − I) l = 0 with one equation replaced by Σ l = 1.
Eigen::VectorXd unit_eigenvector(const Eigen::MatrixXd& local) {
  const int m = static_cast<int>(local.rows());
  Eigen::MatrixXd A = local.transpose() - Eigen::MatrixXd::Identity(m, m);
  A.row(0).setOnes();
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(m);
  rhs(0) = 1;
  return A.fullPivLu().solve(rhs);
}

/// Characteristic planar placement of a ring, used only to fix the sign of tangent masks:
/// spokes at equal angles over `span`, quad corners beyond their two spokes.
Eigen::MatrixXd planar_ring(const VertexRing& r, const std::vector<int>& quad_after_spoke, double span) {
  const int m = static_cast<int>(r.ring.size());
  const int faces = r.closed ? r.num_spokes : r.num_spokes - 1;
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(m, 2);
  for (int i = 0; i < r.num_spokes; ++i) {
    const double a = span * i / faces;
    P.row(1 + i) << std::cos(a), std::sin(a);
  }
  int d = 1 + r.num_spokes;
  for (int i : quad_after_spoke) P.row(d++) = P.row(1 + i) + P.row(1 + (i + 1) % r.num_spokes);
  return P;
}

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

/// Smooth or dart vertex: eigen-analysis of the closed ring.
RingMasks smooth_masks(const VertexRing& r, const std::vector<int>& quads) {
  RingMasks out;
  out.position = unit_eigenvector(r.local);
  Eigen::EigenSolver<Eigen::MatrixXd> es(r.local.transpose());
  const auto& ev = es.eigenvalues();
  // The subdominant pair: the two largest |lambda| below the unit eigenvalue.
  int unit = 0;
  for (int i = 1; i < ev.size(); ++i)
    if (std::abs(ev(i) - 1.0) < std::abs(ev(unit) - 1.0)) unit = i;
  int i1 = -1, i2 = -1;
  for (int i = 0; i < ev.size(); ++i) {
    if (i == unit) continue;
    if (i1 < 0 || std::abs(ev(i)) > std::abs(ev(i1))) { i2 = i1; i1 = i; }
    else if (i2 < 0 || std::abs(ev(i)) > std::abs(ev(i2))) i2 = i;
  }
  Eigen::VectorXcd l1 = es.eigenvectors().col(i1), l2 = es.eigenvectors().col(i2);
  if (std::abs(ev(i1).imag()) > 1e-12) {  // complex pair: real and imaginary parts span it
    out.tangent1 = l1.real();
    out.tangent2 = l1.imag();
  } else {
    out.tangent1 = l1.real();
    out.tangent2 = l2.real();
  }
  const Eigen::MatrixXd P = planar_ring(r, quads, 2 * std::numbers::pi);
  const Eigen::Vector2d t1 = P.transpose() * out.tangent1, t2 = P.transpose() * out.tangent2;
  if (std::abs(cross2(t1, t2)) < 1e-9 * t1.norm() * t2.norm())
    throw NumericalError("degenerate limit tangents at a smooth vertex configuration");
  if (cross2(t1, t2) < 0) out.tangent2 = -out.tangent2;
  return out;
}

/// One sector of a crease vertex: the curve rule gives position and curve tangent; the cross
/// tangent is the left eigenvector of the dominant eigenvalue of the interior block
/// (the local matrix is block triangular: curve rows do not see interior points).
RingMasks crease_masks(const VertexRing& r, const std::vector<int>& quads) {
  const int m = static_cast<int>(r.ring.size());
  const int e0 = 1, ek = r.num_spokes;  // ring indices of the two sharp neighbours
  RingMasks out;
  out.position = Eigen::VectorXd::Zero(m);
  out.position(0) = 4.0 / 6;
  out.position(e0) = out.position(ek) = 1.0 / 6;
  out.tangent1 = Eigen::VectorXd::Zero(m);  // along the curve, from ek to e0
  out.tangent1(e0) = 1;
  out.tangent1(ek) = -1;

  std::vector<int> curve = {0, e0, ek}, inner;
  for (int i = 0; i < m; ++i)
    if (i != 0 && i != e0 && i != ek) inner.push_back(i);
  const int ni = static_cast<int>(inner.size());
  Eigen::MatrixXd S_II(ni, ni), S_IC(ni, 3), S_CC(3, 3);
  for (int a = 0; a < ni; ++a) {
    for (int b = 0; b < ni; ++b) S_II(a, b) = r.local(inner[a], inner[b]);
    for (int b = 0; b < 3; ++b) S_IC(a, b) = r.local(inner[a], curve[b]);
  }
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) S_CC(a, b) = r.local(curve[a], curve[b]);
  Eigen::EigenSolver<Eigen::MatrixXd> es(S_II.transpose());
  int best = 0;
  for (int i = 1; i < ni; ++i)
    if (std::abs(es.eigenvalues()(i)) > std::abs(es.eigenvalues()(best))) best = i;
  const double mu = es.eigenvalues()(best).real();
  const Eigen::VectorXd l_I = es.eigenvectors().col(best).real();
  // l_Cᵀ (S_CC − mu I) = −l_Iᵀ S_IC; where mu is also a curve eigenvalue the solution is fixed
  // up to the curve tangent mask, which the cross product ignores.
  const Eigen::MatrixXd A = (S_CC - mu * Eigen::Matrix3d::Identity()).transpose();
  const Eigen::VectorXd l_C = A.completeOrthogonalDecomposition().solve(-S_IC.transpose() * l_I);
  out.tangent2 = Eigen::VectorXd::Zero(m);
  for (int a = 0; a < ni; ++a) out.tangent2(inner[a]) = l_I(a);
  for (int a = 0; a < 3; ++a) out.tangent2(curve[a]) = l_C(a);
  // Orient the cross tangent into the sector, so tangent1 x tangent2 is the ccw normal.
  const Eigen::MatrixXd P = planar_ring(r, quads, std::numbers::pi);
  const Eigen::Vector2d t2 = P.transpose() * out.tangent2;
  if (t2.y() < 0) out.tangent2 = -out.tangent2;
  return out;
}

/// Corner, or a sector with a single face: interpolated, tangents along the two sharp edges.
RingMasks corner_masks(const VertexRing& r, bool interpolate) {
  const int m = static_cast<int>(r.ring.size());
  RingMasks out;
  out.corner = true;
  out.position = Eigen::VectorXd::Zero(m);
  if (interpolate) out.position(0) = 1;
  else { out.position(0) = 4.0 / 6; out.position(1) = out.position(r.num_spokes) = 1.0 / 6; }
  out.tangent1 = Eigen::VectorXd::Zero(m);
  out.tangent2 = Eigen::VectorXd::Zero(m);
  out.tangent1(0) = out.tangent2(0) = -1;
  out.tangent1(1) = 1;
  out.tangent2(r.num_spokes) = 1;
  return out;
}

std::vector<int> quads_of(const Topology& t, std::span<const int> sector) {
  std::vector<int> q;
  for (std::size_t i = 0; i < sector.size(); ++i)
    if (t.face_size(t.face_of(sector[i])) == 4) q.push_back(static_cast<int>(i));
  return q;
}

/// The ring of vertex_ring() without the local matrix, into a reused buffer.
void ring_of(const Topology& t, int v, std::span<const int> sector, bool closed, std::vector<int>& ring) {
  ring.clear();
  ring.push_back(v);
  for (int h : sector) ring.push_back(t.target(h));
  if (!closed) ring.push_back(t.origin(t.prev(sector.back())));
  for (int h : sector)
    if (t.face_size(t.face_of(h)) == 4) ring.push_back(t.target(t.next(h)));
}

}  // namespace

VertexRing vertex_ring(const Topology& t, int v, std::span<const int> sector, bool closed, bool corner) {
  const int num_faces = static_cast<int>(sector.size());
  VertexRing r;
  r.closed = closed;
  r.num_spokes = closed ? num_faces : num_faces + 1;
  r.ring.push_back(v);
  for (int h : sector) r.ring.push_back(t.target(h));
  if (!closed) r.ring.push_back(t.origin(t.prev(sector.back())));
  std::vector<Face> fan;
  fan.reserve(num_faces);
  SharpTags tags;
  for (int i = 0; i < num_faces; ++i) {
    const int h = sector[i];
    const int a = 1 + i, b = 1 + (i + 1) % r.num_spokes;
    if (t.face_size(t.face_of(h)) == 4) {
      r.ring.push_back(t.target(t.next(h)));
      fan.push_back(Face::quad(0, a, static_cast<int>(r.ring.size()) - 1, b));
    } else {
      fan.push_back(Face::tri(0, a, b));
    }
    if (r.closed && t.edge_sharp(t.edge_of(h))) tags.edges.emplace_back(0, a);  // a dart's spoke
  }
  const int m = static_cast<int>(r.ring.size());
  if (corner) tags.corners.push_back(0);
  const Topology local = Topology::build(m, fan, tags);
  const SubdivisionStep step = subdivide(local);
  // Child ring in the same order: the vertex, its spoke edge points, its quads' face points.
  std::vector<int> child(m);
  child[0] = 0;
  for (int i = 0; i < r.num_spokes; ++i) child[1 + i] = m + local.find_edge(0, 1 + i);
  int d = 1 + r.num_spokes;
  for (int f = 0; f < local.num_faces(); ++f)
    if (local.quad_index(f) >= 0) child[d++] = m + local.num_edges() + local.quad_index(f);
  r.local = Eigen::MatrixXd::Zero(m, m);
  for (int i = 0; i < m; ++i)
    for (SparseMatrix::InnerIterator it(step.stencil, child[i]); it; ++it) r.local(i, it.col()) = it.value();
  return r;
}

LimitMasks limit_masks(const Topology& t) {
  const int V = t.num_vertices();
  LimitMasks masks;
  masks.halfedge_sector.assign(t.num_halfedges(), -1);
  SparseRowBuilder pos(V, V, 8 * static_cast<std::size_t>(V));
  SparseRowBuilder tan1(t.num_halfedges(), V, 8 * static_cast<std::size_t>(V));  // at most one sector per corner
  SparseRowBuilder tan2(t.num_halfedges(), V, 8 * static_cast<std::size_t>(V));
  SparseRowBuilder cross(t.num_halfedges(), V);
  std::unordered_map<std::string, RingMasks> cache;  // by configuration signature
  std::vector<int> sector, starts, ring;
  std::string key;

  for (int v = 0; v < V; ++v) {
    const auto out = t.outgoing(v);
    const int n = static_cast<int>(out.size());
    const VertexKind kind = t.kind(v);
    const bool sharp = kind == VertexKind::Crease || kind == VertexKind::Corner;
    // Sectors start at the sharp outgoing edges of a sharp vertex (out[0] on the boundary).
    starts.clear();
    if (sharp)
      for (int i = 0; i < n; ++i)
        if (t.edge_sharp(t.edge_of(out[i]))) starts.push_back(i);
    if (starts.empty()) starts.push_back(0);  // smooth, dart, or a listed corner inside a face fan
    const bool closed = !sharp || (!t.on_boundary(v) && starts.size() == 1);

    for (std::size_t s = 0; s < starts.size(); ++s) {
      const int first = starts[s];
      const int end = s + 1 < starts.size() ? starts[s + 1] : (t.on_boundary(v) ? n : starts[0] + n);
      sector.clear();
      for (int i = first; i < end; ++i) sector.push_back(out[i % n]);

      // Signature: kind, face sizes in order, sharp spokes (darts). Positions never enter.
      key.assign(1, static_cast<char>('0' + static_cast<int>(kind)));
      key += closed ? 'c' : 'o';
      for (int h : sector) {
        key += t.face_size(t.face_of(h)) == 4 ? 'q' : 't';
        if (t.edge_sharp(t.edge_of(h))) key += '!';
      }
      auto it = cache.find(key);
      ring_of(t, v, sector, closed, ring);
      if (it == cache.end()) {
        const VertexRing ring = vertex_ring(t, v, sector, closed);
        const std::vector<int> quads = quads_of(t, sector);
        RingMasks rm;
        if (closed && kind != VertexKind::Corner) rm = smooth_masks(ring, quads);
        else if (closed) {  // a listed corner with no sharp edge around it: interpolated, smooth normal
          rm = smooth_masks(ring, quads);
          rm.position = Eigen::VectorXd::Zero(ring.ring.size());
          rm.position(0) = 1;
        } else if (kind == VertexKind::Corner || sector.size() == 1) {
          rm = corner_masks(ring, kind == VertexKind::Corner);
          // Where the two sharp edges are (nearly) collinear their cross product says nothing;
          // the cross tangent of the sector, as for a crease, takes over (limit_normals).
          if (sector.size() > 1)
            rm.cross = crease_masks(kind == VertexKind::Corner ? vertex_ring(t, v, sector, closed, true) : ring, quads).tangent2;
        } else {
          rm = crease_masks(ring, quads);
        }
        it = cache.emplace(key, std::move(rm)).first;
      }
      const RingMasks& rm = it->second;
      const int sid = masks.num_sectors();
      masks.sector_vertex.push_back(v);
      masks.sector_is_corner.push_back(rm.corner);
      for (int h : sector) masks.halfedge_sector[h] = sid;
      for (std::size_t i = 0; i < ring.size(); ++i) {
        if (s == 0 && rm.position(i) != 0) pos.add(ring[i], rm.position(i));
        if (rm.tangent1(i) != 0) tan1.add(ring[i], rm.tangent1(i));
        if (rm.tangent2(i) != 0) tan2.add(ring[i], rm.tangent2(i));
        if (rm.cross.size() && rm.cross(i) != 0) cross.add(ring[i], rm.cross(i));
      }
      tan1.end_row();
      tan2.end_row();
      cross.end_row();
    }
    pos.end_row();
  }
  masks.position = pos.build();
  masks.tangent1 = tan1.build();
  masks.tangent2 = tan2.build();
  masks.corner_cross = cross.build();
  return masks;
}

Points limit_normals(const LimitMasks& masks, const Topology& t, const Points& X) {
  const Points T1 = masks.tangent1 * X, T2 = masks.tangent2 * X;
  Points N(masks.num_sectors(), 3);
  // Corner tangents run along the sharp edges; a sector wider than pi flips their cross
  // product, so corners take their side from the control faces of the sector.
  std::vector<Eigen::Vector3d> control(masks.sector_is_corner.size(), Eigen::Vector3d::Zero());
  for (int h = 0; h < t.num_halfedges(); ++h) {
    const int s = masks.halfedge_sector[h];
    if (s < 0 || !masks.sector_is_corner[s]) continue;
    const Eigen::Vector3d p = X.row(t.origin(h)), a = X.row(t.target(h)), b = X.row(t.origin(t.prev(h)));
    control[s] += (a - p).cross(b - p);
  }
  const Points TC = masks.corner_cross * X;
  for (int s = 0; s < masks.num_sectors(); ++s) {
    const Eigen::Vector3d t1 = T1.row(s), t2 = T2.row(s);
    Eigen::Vector3d n = t1.cross(t2);
    if (masks.sector_is_corner[s]) {
      // Sharp edges less than ~3 degrees from collinear: the edge along the curve and the
      // sector's cross tangent (oriented into the sector) span the tangent plane instead.
      const Eigen::Vector3d tc = TC.row(s);
      if (n.norm() < 0.05 * t1.norm() * t2.norm() && tc.squaredNorm() > 0) n = t1.cross(tc);
      else if (n.dot(control[s]) < 0) n = -n;
    }
    const double len = n.norm();
    N.row(s) = len > 0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
  }
  return N;
}

}  // namespace subflow
