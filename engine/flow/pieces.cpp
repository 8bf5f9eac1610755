#include "engine/flow/pieces.h"

#include <Eigen/Geometry>
#include <cmath>
#include <map>
#include <numeric>
#include <string>

#include "engine/core/errors.h"
#include "engine/fem/quadrature.h"
#include "engine/mesh/build_topology.h"
#include "engine/patch/regular_patch.h"

namespace subflow {
namespace {

int find_root(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

/// The piece of the face on the left of directed edge a -> b, or of the only face if the edge
/// is on the boundary; -1 if (a, b) is not an edge.
int side_piece(const Topology& t, const Pieces& p, int a, int b, bool left) {
  for (int h : t.outgoing(a))
    if (t.target(h) == b) {  // h runs a -> b: its face is on the left
      if (left) return p.face_piece[t.face_of(h)];
      return t.twin(h) >= 0 ? p.face_piece[t.face_of(t.twin(h))] : -1;
    }
  for (int h : t.outgoing(b))
    if (t.target(h) == a) {  // only b -> a exists: its face is on the right of a -> b
      if (!left) return p.face_piece[t.face_of(h)];
      return -1;
    }
  return -1;
}

/// One B-spline chain between corners (or a closed loop): vertex ids and their co-normals.
struct Chain {
  std::vector<int> v;
  std::vector<Eigen::Vector3d> n;
  bool closed;
};

}  // namespace

Pieces surface_pieces(const Topology& t) {
  std::vector<int> parent(t.num_faces());
  std::iota(parent.begin(), parent.end(), 0);
  for (int e = 0; e < t.num_edges(); ++e) {
    if (t.edge_sharp(e)) continue;
    const int h = t.edge_halfedge(e);
    const int a = find_root(parent, t.face_of(h)), b = find_root(parent, t.face_of(t.twin(h)));
    if (a != b) parent[a] = b;
  }
  Pieces p;
  p.face_piece.assign(t.num_faces(), -1);
  std::vector<int> label(t.num_faces(), -1);
  for (int f = 0; f < t.num_faces(); ++f) {
    const int r = find_root(parent, f);
    if (label[r] < 0) label[r] = p.num_pieces++;
    p.face_piece[f] = label[r];
  }
  return p;
}

std::vector<ConormalSide> conormal_sides(const Topology& t, const Pieces& pieces, const std::vector<FeatureCurve>& curves,
                                         const Points& X) {
  std::map<std::pair<int, int>, Eigen::Vector3d> integral;  // (vertex, piece) -> b
  // Corner compatibility: co-normals given at a corner, by piece, with the curve tangents there.
  struct CornerData {
    std::vector<Eigen::Vector3d> tangents, normals;
    std::vector<std::string> pointers;
  };
  std::map<std::pair<int, int>, CornerData> corners;

  for (std::size_t c = 0; c < curves.size(); ++c) {
    const FeatureCurve& curve = curves[c];
    for (int side = 0; side < 2; ++side) {
      const auto& given = side == 0 ? curve.conormals : curve.conormals_right;
      if (given.empty()) continue;
      const int m = static_cast<int>(curve.vertices.size());
      const int segments = curve.closed ? m : m - 1;
      // The piece of this side (the same along the whole curve: it is a chain of sharp edges).
      int piece = -1;
      for (int i = 0; i < segments && piece < 0; ++i)
        piece = side_piece(t, pieces, curve.vertices[i], curve.vertices[(i + 1) % m], side == 0);
      if (piece < 0 && side == 0)  // an outer boundary given against its direction
        for (int i = 0; i < segments && piece < 0; ++i)
          piece = side_piece(t, pieces, curve.vertices[i], curve.vertices[(i + 1) % m], false);
      if (piece < 0) continue;  // no faces on that side
      // Split at corners into B-spline chains (ENGINE.md §2.4); a closed curve without corners is periodic.
      std::vector<int> cut;
      for (int i = 0; i < m; ++i)
        if (t.kind(curve.vertices[i]) == VertexKind::Corner) cut.push_back(i);
      std::vector<Chain> chains;
      const std::string pointer = "/curves/" + std::to_string(c) + (side == 0 ? "/conormals/" : "/conormals_right/");
      if (given.size() != curve.vertices.size())
        throw InvalidInputError(pointer.substr(0, pointer.size() - 1), "expected one co-normal per curve vertex");
      auto unit = [&](int i) { return checked_conormal(given[i], pointer + std::to_string(i)); };
      if (curve.closed && cut.empty()) {
        Chain ch{{}, {}, true};
        for (int i = 0; i < m; ++i) ch.v.push_back(curve.vertices[i]), ch.n.push_back(unit(i));
        chains.push_back(ch);
      } else {
        std::vector<int> bounds = cut;
        if (!curve.closed) {
          if (bounds.empty() || bounds.front() != 0) bounds.insert(bounds.begin(), 0);
          if (bounds.back() != m - 1) bounds.push_back(m - 1);
        } else {
          bounds.push_back(bounds.front() + m);  // wrap to the first corner
        }
        for (std::size_t k = 0; k + 1 < bounds.size(); ++k) {
          Chain ch{{}, {}, false};
          for (int i = bounds[k]; i <= bounds[k + 1]; ++i) ch.v.push_back(curve.vertices[i % m]), ch.n.push_back(unit(i % m));
          if (ch.v.size() >= 2) chains.push_back(ch);
        }
      }
      // Skip a side whose co-normals are all zero: it is Navier everywhere.
      bool any = false;
      for (int i = 0; i < m; ++i) any |= unit(i).norm() > 0;
      if (!any) continue;
      for (const Chain& ch : chains) {
        const int n = static_cast<int>(ch.v.size());
        const int nseg = ch.closed ? n : n - 1;
        // Control point j of the curve as weights on chain vertices (phantoms 2b0 - b1, 2bm - bm-1).
        auto weights = [&](int j, std::vector<std::pair<int, double>>& w) {
          w.clear();
          if (ch.closed) w.emplace_back(((j % n) + n) % n, 1.0);
          else if (j < 0) w = {{0, 2.0}, {1, -1.0}};
          else if (j > n - 1) w = {{n - 1, 2.0}, {n - 2, -1.0}};
          else w.emplace_back(j, 1.0);
        };
        std::vector<std::pair<int, double>> w;
        for (int s = 0; s < nseg; ++s)
          for (const auto& [u, gw] : line_rule()) {
            const CubicBasis b = eval_cubic_bspline(u);
            Eigen::Vector3d dc = Eigen::Vector3d::Zero(), nc = Eigen::Vector3d::Zero();
            std::map<int, double> psi;  // chain vertex -> trace of its basis function
            for (int l = 0; l < 4; ++l) {
              weights(s - 1 + l, w);
              for (auto [idx, x] : w) {
                dc += b.d1[l] * x * X.row(ch.v[idx]).transpose();
                nc += b.f[l] * x * ch.n[idx];
                psi[idx] += b.f[l] * x;
              }
            }
            if (nc.norm() == 0) continue;
            nc.normalize();
            const double ds = dc.norm() * gw;
            for (auto [idx, value] : psi) {
              if (ch.n[idx].norm() == 0) continue;  // a zero co-normal: Navier at that vertex
              auto& slot = integral.try_emplace({ch.v[idx], piece}, Eigen::Vector3d::Zero()).first->second;
              slot += value * ds * nc;
            }
          }
        // Corner data for the compatibility check.
        for (int end : {0, n - 1}) {
          if (ch.closed || t.kind(ch.v[end]) != VertexKind::Corner || ch.n[end].norm() == 0) continue;
          const int other = end == 0 ? 1 : n - 2;
          auto& cd = corners[{ch.v[end], piece}];
          cd.tangents.push_back((X.row(ch.v[other]) - X.row(ch.v[end])).transpose());
          cd.normals.push_back(ch.n[end]);
          cd.pointers.push_back("/curves/" + std::to_string(c) + (side == 0 ? "/conormals" : "/conormals_right"));
        }
      }
    }
  }
  for (const auto& [key, cd] : corners) {
    if (cd.tangents.size() < 2) continue;
    const Eigen::Vector3d plane = cd.tangents[0].cross(cd.tangents[1]);
    if (plane.norm() < 1e-12 * cd.tangents[0].norm() * cd.tangents[1].norm()) continue;
    const Eigen::Vector3d nplane = plane.normalized();
    for (std::size_t i = 0; i < cd.normals.size(); ++i) {
      const double out = std::asin(std::min(1.0, std::abs(cd.normals[i].dot(nplane))));
      if (out > M_PI / 180)
        throw InvalidInputError(cd.pointers[i], "the co-normal at corner vertex " + std::to_string(key.first) + " lies " +
                                                    std::to_string(out * 180 / M_PI) +
                                                    " degrees out of the plane of the two curves meeting there: the "
                                                    "co-normals of curves meeting at a corner must lie in that plane");
    }
  }
  std::vector<ConormalSide> out;
  for (const auto& [key, b] : integral) out.push_back({key.first, key.second, b});
  return out;
}

}  // namespace subflow
