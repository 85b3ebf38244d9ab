#include "lib/numerics/tet_measures.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "lib/core/tet_mesh.h"

namespace isotet {

namespace {

constexpr double kDegrees = 180.0 / 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();

// The two faces meeting at edge e are those opposite the other two vertices: (k, l).
constexpr int kEdgeFaces[6][2] = {{2, 3}, {1, 3}, {1, 2}, {0, 3}, {0, 2}, {0, 1}};

// Shared geometry of one tet.
struct TetGeometry {
  Eigen::Vector3d normal[4];  // face f opposite vertex f, |n_f| = 2·area, outward if positive
  double normal_length[4];
  double six_signed_volume;
  bool degenerate;          // six_signed_volume exactly 0
  Eigen::Vector3d u, v, w;  // b−a, c−a, d−a

  TetGeometry(const Eigen::Vector3d* p[4]) {
    u = *p[1] - *p[0];
    v = *p[2] - *p[0];
    w = *p[3] - *p[0];
    six_signed_volume = u.dot(v.cross(w));
    degenerate = six_signed_volume == 0.0;
    // kTetFaces orders each face so n_f points out of a positively oriented tet; for an inverted
    // tet all four point in, which leaves every angle between two of them unchanged.
    for (int f = 0; f < 4; ++f) {
      const Eigen::Vector3d& p0 = *p[kTetFaces[f][0]];
      normal[f] = (*p[kTetFaces[f][1]] - p0).cross(*p[kTetFaces[f][2]] - p0);
      normal_length[f] = normal[f].norm();
    }
  }

  // θ = π − angle(n_k, n_l) = angle(n_k, −n_l), via atan2 for accuracy near 0 and π. A zero-volume
  // tet gets 180 where the (non-zero) normals agree and 0 otherwise (contract in the header).
  double dihedral_deg(int e) const {
    const Eigen::Vector3d& nk = normal[kEdgeFaces[e][0]];
    const Eigen::Vector3d& nl = normal[kEdgeFaces[e][1]];
    if (degenerate) {
      const bool zero_face = normal_length[kEdgeFaces[e][0]] == 0.0 || normal_length[kEdgeFaces[e][1]] == 0.0;
      return !zero_face && nk.dot(nl) > 0 ? 180.0 : 0.0;
    }
    return std::atan2(nk.cross(nl).norm(), -nk.dot(nl)) * kDegrees;
  }

  // Longest edge / shortest altitude, shortest altitude = 3|V| / largest face area = |6V| / max |n_f|.
  double aspect_ratio(double max_edge2) const {
    if (degenerate) return kInf;
    const double max_normal = std::max({normal_length[0], normal_length[1], normal_length[2], normal_length[3]});
    return std::sqrt(max_edge2) * max_normal / std::abs(six_signed_volume);
  }

  // Circumcentre relative to a: (|u|² v×w + |v|² w×u + |w|² u×v) / (2 u·(v×w)).
  double radius_edge(double min_edge2) const {
    if (degenerate) return kInf;
    const Eigen::Vector3d centre =
        (u.squaredNorm() * v.cross(w) + v.squaredNorm() * w.cross(u) + w.squaredNorm() * u.cross(v)) /
        (2.0 * six_signed_volume);
    return centre.norm() / std::sqrt(min_edge2);
  }
};

void edge_extremes(const Eigen::Vector3d* p[4], double& min_edge2, double& max_edge2) {
  min_edge2 = kInf;
  max_edge2 = 0;
  for (const auto& edge : kTetEdges) {
    const double length2 = (*p[edge[1]] - *p[edge[0]]).squaredNorm();
    min_edge2 = std::min(min_edge2, length2);
    max_edge2 = std::max(max_edge2, length2);
  }
}

}  // namespace

TetShape tet_shape(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                   const Eigen::Vector3d& d) {
  const Eigen::Vector3d* p[4] = {&a, &b, &c, &d};
  const TetGeometry g(p);
  TetShape s;
  s.six_signed_volume = g.six_signed_volume;
  // θ_e = acos(−n̂_k·n̂_l) decreases with cos_e = −n̂_k·n̂_l: the smallest angle has the largest
  // cosine. Cosines are accurate to ~1e-15 but cannot separate angles near 0° or 180° (1 − θ²/2),
  // so every edge within 1e-12 of the extreme cosine gets the accurate atan2 evaluation: the
  // result is exactly min/max over the six atan2 angles, usually at the cost of two.
  if (!g.degenerate) {
    double inverse[4], cosine[6];
    for (int f = 0; f < 4; ++f) inverse[f] = 1.0 / g.normal_length[f];
    double c_max = -kInf, c_min = kInf;
    for (int e = 0; e < 6; ++e) {
      const int k = kEdgeFaces[e][0], l = kEdgeFaces[e][1];
      cosine[e] = -g.normal[k].dot(g.normal[l]) * (inverse[k] * inverse[l]);
      c_max = std::max(c_max, cosine[e]);
      c_min = std::min(c_min, cosine[e]);
    }
    constexpr double kSlack = 1e-12;
    s.min_dihedral_deg = kInf;
    s.max_dihedral_deg = -kInf;
    for (int e = 0; e < 6; ++e) {
      const bool small = cosine[e] >= c_max - kSlack, large = cosine[e] <= c_min + kSlack;
      if (!small && !large) continue;
      const double angle = g.dihedral_deg(e);
      if (small) s.min_dihedral_deg = std::min(s.min_dihedral_deg, angle);
      if (large) s.max_dihedral_deg = std::max(s.max_dihedral_deg, angle);
    }
  } else {
    s.min_dihedral_deg = kInf;
    s.max_dihedral_deg = -kInf;
    for (int e = 0; e < 6; ++e) {
      s.min_dihedral_deg = std::min(s.min_dihedral_deg, g.dihedral_deg(e));
      s.max_dihedral_deg = std::max(s.max_dihedral_deg, g.dihedral_deg(e));
    }
  }
  double min_edge2, max_edge2;
  edge_extremes(p, min_edge2, max_edge2);
  s.aspect_ratio = g.aspect_ratio(max_edge2);
  s.radius_edge = g.radius_edge(min_edge2);
  return s;
}

TetMeasures tet_measures(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                         const Eigen::Vector3d& d) {
  const Eigen::Vector3d* p[4] = {&a, &b, &c, &d};
  const TetGeometry g(p);
  TetMeasures m;
  for (int e = 0; e < 6; ++e) m.dihedral_deg[e] = g.dihedral_deg(e);
  const TetShape s = tet_shape(a, b, c, d);
  m.min_dihedral_deg = s.min_dihedral_deg;
  m.max_dihedral_deg = s.max_dihedral_deg;
  m.aspect_ratio = s.aspect_ratio;
  m.radius_edge = s.radius_edge;
  m.six_signed_volume = s.six_signed_volume;
  return m;
}

void dihedral_angles_with_gradients(const Eigen::Vector3d p[4], double angle[6], Eigen::Vector3d gradient[6][4]) {
  for (int e = 0; e < 6; ++e) {
    const int i = kTetEdges[e][0], j = kTetEdges[e][1], k = kEdgeFaces[e][0], l = kEdgeFaces[e][1];
    const Eigen::Vector3d& a = p[i];
    const Eigen::Vector3d edge = p[j] - a;
    const double length2 = edge.squaredNorm();
    const Eigen::Vector3d u = edge / std::sqrt(length2);
    const Eigen::Vector3d ck = p[k] - a, cl = p[l] - a;
    const Eigen::Vector3d hk = ck - ck.dot(u) * u, hl = cl - cl.dot(u) * u;
    angle[e] = std::atan2(hk.cross(hl).norm(), hk.dot(hl));
    // In-plane unit normals of the two faces, each pointing toward the other face's corner.
    Eigen::Vector3d mk = u.cross(hk), ml = u.cross(hl);
    if (mk.dot(hl) < 0) mk = -mk;
    if (ml.dot(hk) < 0) ml = -ml;
    const double nk = hk.norm(), nl = hl.norm();
    const Eigen::Vector3d gk = -mk / (nk * nk), gl = -ml / (nl * nl);  // mk has length |hk|
    const double sk = ck.dot(edge) / length2, sl = cl.dot(edge) / length2;
    gradient[e][k] = gk;
    gradient[e][l] = gl;
    gradient[e][i] = -(1 - sk) * gk - (1 - sl) * gl;
    gradient[e][j] = -sk * gk - sl * gl;
  }
}

void ratios_with_gradients(const Eigen::Vector3d p[4], double& aspect_ratio, Eigen::Vector3d aspect_gradient[4],
                           double& radius_edge, Eigen::Vector3d radius_edge_gradient[4]) {
  int longest = 0, shortest = 0;
  double max_edge2 = 0, min_edge2 = std::numeric_limits<double>::infinity();
  for (int e = 0; e < 6; ++e) {
    const double l2 = (p[kTetEdges[e][1]] - p[kTetEdges[e][0]]).squaredNorm();
    if (l2 > max_edge2) max_edge2 = l2, longest = e;
    if (l2 < min_edge2) min_edge2 = l2, shortest = e;
  }
  int largest = 0;
  Eigen::Vector3d normal[4];
  for (int f = 0; f < 4; ++f) {
    normal[f] = (p[kTetFaces[f][1]] - p[kTetFaces[f][0]]).cross(p[kTetFaces[f][2]] - p[kTetFaces[f][0]]);
    if (normal[f].squaredNorm() > normal[largest].squaredNorm()) largest = f;
  }
  const Eigen::Vector3d u = p[1] - p[0], v = p[2] - p[0], w = p[3] - p[0];
  const double S = u.dot(v.cross(w)), L = std::sqrt(max_edge2), N = normal[largest].norm();
  aspect_ratio = L * N / S;
  Eigen::Vector3d dL[4], dN[4], dS[4];
  for (int c = 0; c < 4; ++c) dL[c] = dN[c] = Eigen::Vector3d::Zero();
  const int i = kTetEdges[longest][0], j = kTetEdges[longest][1];
  dL[j] = (p[j] - p[i]) / L;
  dL[i] = -dL[j];
  const Eigen::Vector3d n = normal[largest] / N;
  const int x0 = kTetFaces[largest][0], x1 = kTetFaces[largest][1], x2 = kTetFaces[largest][2];
  dN[x0] = n.cross(p[x2] - p[x1]);
  dN[x1] = n.cross(p[x0] - p[x2]);
  dN[x2] = n.cross(p[x1] - p[x0]);
  dS[1] = v.cross(w);
  dS[2] = w.cross(u);
  dS[3] = u.cross(v);
  dS[0] = -(dS[1] + dS[2] + dS[3]);
  for (int c = 0; c < 4; ++c) aspect_gradient[c] = (N * dL[c] + L * dN[c]) / S - L * N / (S * S) * dS[c];
  // RE = R/l: the circumcentre o (relative to p0) solves [u v w]ᵀ o = ½(|u|², |v|², |w|²), so
  // ∂o/∂u = (v×w/S)(u − o)ᵀ (and cyclically), ∂R = (o/R)ᵀ∂o; p0 by translation invariance.
  const Eigen::Vector3d vw = v.cross(w), wu = w.cross(u), uv = u.cross(v);
  const Eigen::Vector3d o = (u.squaredNorm() * vw + v.squaredNorm() * wu + w.squaredNorm() * uv) / (2.0 * S);
  const double R = o.norm();
  const double l = std::sqrt(min_edge2);
  radius_edge = R / l;
  Eigen::Vector3d dR[4];
  dR[1] = o.dot(vw) / (R * S) * (u - o);
  dR[2] = o.dot(wu) / (R * S) * (v - o);
  dR[3] = o.dot(uv) / (R * S) * (w - o);
  dR[0] = -(dR[1] + dR[2] + dR[3]);
  for (int c = 0; c < 4; ++c) radius_edge_gradient[c] = dR[c] / l;
  const int si = kTetEdges[shortest][0], sj = kTetEdges[shortest][1];
  const Eigen::Vector3d dl = (p[sj] - p[si]) / l;
  radius_edge_gradient[sj] -= R / (l * l) * dl;
  radius_edge_gradient[si] += R / (l * l) * dl;
}

}  // namespace isotet
