#include <snowglobe/refine/quality.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include <snowglobe/solver/number.hpp>

namespace snowglobe::refine {

namespace {
using V3 = std::array<double, 3>;
V3 sub(const double* p, const double* q) { return {p[0] - q[0], p[1] - q[1], p[2] - q[2]}; }
V3 cross(const V3& u, const V3& v) {
  return {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
}
double dot(const V3& u, const V3& v) { return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]; }
double norm(const V3& u) { return std::sqrt(dot(u, u)); }

// The dihedral angle at edge e (kTetEdges order) is atan2(y[e], x[e]), y >= 0: between
// the faces opposite k and l, with the faces' area vectors n (all outward or all
// inward: each face taken in the order that makes it, with its opposite vertex first,
// an even permutation of the tet), |n_k x n_l| = 6 |V| |e| and
// n_k . n_l = -|n_k| |n_l| cos(angle) -- four cross products. det: 6 V; l2: the squared
// edge lengths. Returns the sum of the faces' areas.
double dihedral_terms(const double* const p[4], double det, const double l2[6], double y[6], double x[6]) {
  static constexpr int kFace[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  V3 n[4];
  double area = 0;
  for (int f = 0; f < 4; ++f) {
    n[f] = cross(sub(p[kFace[f][1]], p[kFace[f][0]]), sub(p[kFace[f][2]], p[kFace[f][0]]));
    area += 0.5 * norm(n[f]);
  }
  for (int e = 0; e < 6; ++e) {
    const int i = kTetEdges[e][0], j = kTetEdges[e][1];
    int others[2], m = 0;
    for (int k = 0; k < 4; ++k)
      if (k != i && k != j) others[m++] = k;
    y[e] = std::fabs(det) * std::sqrt(l2[e]);
    x[e] = -dot(n[others[0]], n[others[1]]);
  }
  return area;
}
}  // namespace

bool circumcenter(const double* a, const double* b, const double* c, const double* d, double centre[3]) {
  // Relative to a: x = (|u|² (v x w) + |v|² (w x u) + |w|² (u x v)) / (2 u . (v x w)).
  const V3 u = sub(b, a), v = sub(c, a), w = sub(d, a);
  const V3 vw = cross(v, w), wu = cross(w, u), uv = cross(u, v);
  const double det = dot(u, vw);
  const double mag = std::fabs(u[0] * vw[0]) + std::fabs(u[1] * vw[1]) + std::fabs(u[2] * vw[2]);
  if (std::isfinite(det) && std::fabs(det) > 1e-10 * mag) {
    const double uu = dot(u, u), vv = dot(v, v), ww = dot(w, w), s = 0.5 / det;
    for (int k = 0; k < 3; ++k) centre[k] = a[k] + s * (uu * vw[k] + vv * wu[k] + ww * uv[k]);
    return true;
  }
  // Nearly flat: the double determinant has no correct digit left (or is 0 for a tet
  // that is not flat), so the same formula in exact rationals, rounded once.
  using solver::Rational;
  using RV = std::array<Rational, 3>;
  auto rsub = [](const double* p, const double* q) {
    return RV{solver::to_rational(p[0]) - solver::to_rational(q[0]), solver::to_rational(p[1]) - solver::to_rational(q[1]),
              solver::to_rational(p[2]) - solver::to_rational(q[2])};
  };
  auto rcross = [](const RV& x, const RV& y) {
    return RV{x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0]};
  };
  auto rdot = [](const RV& x, const RV& y) { return Rational(x[0] * y[0] + x[1] * y[1] + x[2] * y[2]); };
  const RV U = rsub(b, a), V = rsub(c, a), W = rsub(d, a);
  const RV VW = rcross(V, W), WU = rcross(W, U), UV = rcross(U, V);
  const Rational D = rdot(U, VW);
  if (D == 0) return false;
  const Rational UU = rdot(U, U), VV = rdot(V, V), WW = rdot(W, W);
  double out[3];
  for (int k = 0; k < 3; ++k) {
    out[k] = solver::to_double(solver::to_rational(a[k]) + (UU * VW[k] + VV * WU[k] + WW * UV[k]) / (2 * D));
    if (!std::isfinite(out[k])) return false;
  }
  for (int k = 0; k < 3; ++k) centre[k] = out[k];
  return true;
}

TetQuality tet_quality(const double* a, const double* b, const double* c, const double* d) {
  const double* p[4] = {a, b, c, d};
  TetQuality q;
  double l2[6];
  for (int e = 0; e < 6; ++e) {
    const V3 x = sub(p[kTetEdges[e][1]], p[kTetEdges[e][0]]);
    l2[e] = dot(x, x);
  }
  const int emin = static_cast<int>(std::min_element(l2, l2 + 6) - l2);
  q.shortest_edge_index = emin;
  q.shortest_edge = std::sqrt(l2[emin]);
  q.longest_edge = std::sqrt(*std::max_element(l2, l2 + 6));

  const V3 u = sub(b, a), v = sub(c, a), w = sub(d, a);
  const double det = dot(u, cross(v, w));
  q.volume = det / 6.0;
  const double inf = std::numeric_limits<double>::infinity();
  double centre[3];
  q.circumradius = circumcenter(a, b, c, d, centre) ? norm(sub(centre, a)) : inf;
  q.rho = q.shortest_edge > 0 ? q.circumradius / q.shortest_edge : inf;
  q.sigma = volume_edge_ratio(q.volume, l2[emin]);
  q.sigma_normalized = q.sigma / kRegularSigma;

  // atan2 is accurate near 0 and pi, where acos is not.
  double y[6], x[6];
  const double area = dihedral_terms(p, det, l2, y, x);
  for (int e = 0; e < 6; ++e) q.dihedral[e] = std::atan2(y[e], x[e]);
  q.min_dihedral = *std::min_element(q.dihedral.begin(), q.dihedral.end());
  q.max_dihedral = *std::max_element(q.dihedral.begin(), q.dihedral.end());
  const double inradius = area > 0 ? 3.0 * std::fabs(q.volume) / area : 0.0;
  q.aspect_ratio = inradius > 0 ? q.circumradius / (3.0 * inradius) : inf;
  return q;
}

bool has_dihedral_below(const double* a, const double* b, const double* c, const double* d, double angle) {
  return has_dihedral_below(a, b, c, d, std::cos(angle), std::sin(angle));
}

bool has_dihedral_below(const double* a, const double* b, const double* c, const double* d, double cos_angle,
                        double sin_angle) {
  const double* p[4] = {a, b, c, d};
  double l2[6];
  for (int e = 0; e < 6; ++e) {
    const V3 u = sub(p[kTetEdges[e][1]], p[kTetEdges[e][0]]);
    l2[e] = dot(u, u);
  }
  const double det = dot(sub(b, a), cross(sub(c, a), sub(d, a)));
  double y[6], x[6];
  dihedral_terms(p, det, l2, y, x);
  // atan2(y, x) < angle, for y >= 0 and angle in (0, pi): (x, y) turns clockwise from
  // the direction (cos angle, sin angle).
  for (int e = 0; e < 6; ++e)
    if (y[e] * cos_angle < x[e] * sin_angle) return true;
  return false;
}

}  // namespace snowglobe::refine
