#include <snowglobe/refine/construction.hpp>
#include <snowglobe/refine/quality.hpp>

#include <algorithm>
#include <cmath>

namespace snowglobe::refine {

namespace {
Point3 sub(const double* p, const double* q) { return {p[0] - q[0], p[1] - q[1], p[2] - q[2]}; }
Point3 cross(const Point3& u, const Point3& v) {
  return {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
}
double dot(const Point3& u, const Point3& v) { return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]; }
double norm(const Point3& u) { return std::sqrt(dot(u, u)); }
double dist2(const double* p, const double* q) {
  const Point3 d = sub(p, q);
  return dot(d, d);
}
double shortest_edge(const double* a, const double* b, const double* c) {
  return std::sqrt(std::min({dist2(a, b), dist2(b, c), dist2(a, c)}));
}
}  // namespace

int smallest_facet(const Point3 p[4]) {
  double l2[6];
  for (int e = 0; e < 6; ++e) l2[e] = dist2(p[kTetEdges[e][0]].data(), p[kTetEdges[e][1]].data());
  // Shortest edge first, then among the four edges sharing a vertex with it the shortest;
  // the facet spanned by the two, deterministic on ties (lowest edge index).
  const int e = static_cast<int>(std::min_element(l2, l2 + 6) - l2);
  const int i = kTetEdges[e][0], j = kTetEdges[e][1];
  int best = -1;
  for (int k = 0; k < 6; ++k) {
    if (k == e) continue;
    const int u = kTetEdges[k][0], v = kTetEdges[k][1];
    const bool adjacent = u == i || u == j || v == i || v == j;
    if (adjacent && (best < 0 || l2[k] < l2[best])) best = k;
  }
  // The facet holds i, j and the third vertex of edge `best`.
  const int u = kTetEdges[best][0], v = kTetEdges[best][1];
  const int third = (u == i || u == j) ? v : u;
  for (int s = 0; s < 4; ++s)
    if (s != i && s != j && s != third) return s;
  return 3;
}

bool triangle_circumcircle(const double* a, const double* b, const double* c, Point3& centre, double& radius) {
  // Relative to a, in the plane: x = (|u|² (v x w) + |v|² (w x u)) / (2 |w|²), w = u x v.
  const Point3 u = sub(b, a), v = sub(c, a), w = cross(u, v);
  const double ww = dot(w, w);
  if (ww == 0.0 || !std::isfinite(ww)) return false;
  const Point3 vw = cross(v, w), wu = cross(w, u);
  const double uu = dot(u, u), vv = dot(v, v), s = 0.5 / ww;
  Point3 r;
  for (int k = 0; k < 3; ++k) r[k] = s * (uu * vw[k] + vv * wu[k]);
  for (int k = 0; k < 3; ++k) centre[k] = a[k] + r[k];
  radius = norm(r);
  return true;
}

std::optional<Ball> snow_globe(const Point3 p[4], int opposite, double rho_bar) {
  const double* f[3];
  for (int s = 0, n = 0; s < 4; ++s)
    if (s != opposite) f[n++] = p[s].data();
  Point3 cc;
  double rf;
  if (!triangle_circumcircle(f[0], f[1], f[2], cc, rf)) return std::nullopt;
  const double lf = shortest_edge(f[0], f[1], f[2]);
  const double big = rho_bar * lf;
  if (rf >= big) return std::nullopt;
  Point3 n = cross(sub(f[1], f[0]), sub(f[2], f[0]));
  const double nn = norm(n);
  for (double& x : n) x /= nn;
  const double side = dot(n, sub(p[opposite].data(), f[0]));
  const double h = std::sqrt(big * big - rf * rf) * (side >= 0 ? 1.0 : -1.0);
  Ball ball;
  for (int k = 0; k < 3; ++k) ball.centre[k] = cc[k] + h * n[k];
  ball.radius = big;
  return ball;
}

std::optional<Ball> picking_region(const Point3 p[4], double gamma, double delta) {
  Ball ball;
  if (!circumcenter(p[0].data(), p[1].data(), p[2].data(), p[3].data(), ball.centre.data())) return std::nullopt;
  const double R = std::sqrt(dist2(ball.centre.data(), p[0].data()));
  double l2 = dist2(p[0].data(), p[1].data());
  for (int e = 1; e < 6; ++e) l2 = std::min(l2, dist2(p[kTetEdges[e][0]].data(), p[kTetEdges[e][1]].data()));
  ball.radius = std::min(R - gamma * std::sqrt(l2), delta * R);
  if (!(ball.radius > 0) || !std::isfinite(ball.radius)) return std::nullopt;
  return ball;
}

std::optional<ForbiddenRegion> forbidden_region(const double* a, const double* b, const double* c, double rho_bar,
                                                double sigma_bar) {
  Point3 cc;
  double rg;
  if (!triangle_circumcircle(a, b, c, cc, rg)) return std::nullopt;
  const double lg = shortest_edge(a, b, c);
  const double big = rho_bar * lg;
  if (rg >= big) return std::nullopt;
  Point3 n = cross(sub(b, a), sub(c, a));
  const double nn = norm(n);
  const double area = 0.5 * nn;
  for (double& x : n) x /= nn;
  const double h = std::sqrt(big * big - rg * rg);
  ForbiddenRegion r;
  for (int k = 0; k < 3; ++k) {
    r.plus.centre[k] = cc[k] + h * n[k];
    r.minus.centre[k] = cc[k] - h * n[k];
  }
  r.plus.radius = r.minus.radius = big;
  r.normal = n;
  r.offset = dot(n, {a[0], a[1], a[2]});
  // V(g, x) = area * dist / 3 < sigma_bar * l_g^3.
  r.half_width = 3.0 * sigma_bar * lg * lg * lg / area;
  r.area = area;
  r.shortest_edge = lg;
  return r;
}

SpindleTorus spindle_torus(const double* a, const double* b, double rho_bar) {
  SpindleTorus t;
  t.a = {a[0], a[1], a[2]};
  t.b = {b[0], b[1], b[2]};
  const double l = std::sqrt(dist2(a, b));
  t.radius = rho_bar * l;
  t.axis_offset = std::sqrt(std::max(0.0, t.radius * t.radius - 0.25 * l * l));
  return t;
}

bool inside_spindle_torus(const SpindleTorus& t, const double* x) {
  // In the meridian plane of x: h along the axis from the midpoint, q the distance to
  // the axis; inside when some generating circle (centre at distance axis_offset from
  // the axis, on x's side) holds x: (q - s)² + h² < radius².
  const Point3 axis = sub(t.b.data(), t.a.data());
  const double l = norm(axis);
  const Point3 m = {0.5 * (t.a[0] + t.b[0]), 0.5 * (t.a[1] + t.b[1]), 0.5 * (t.a[2] + t.b[2])};
  const Point3 d = sub(x, m.data());
  const double h = dot(d, axis) / l;
  const double q = std::sqrt(std::max(0.0, dot(d, d) - h * h));
  return (q - t.axis_offset) * (q - t.axis_offset) + h * h < t.radius * t.radius;
}

std::optional<Ball> torus_meridian_ball(const SpindleTorus& t, const double* towards) {
  const Point3 axis = sub(t.b.data(), t.a.data());
  const double l2 = dot(axis, axis);
  const Point3 m = {0.5 * (t.a[0] + t.b[0]), 0.5 * (t.a[1] + t.b[1]), 0.5 * (t.a[2] + t.b[2])};
  Point3 d = sub(towards, m.data());
  const double h = dot(d, axis) / l2;
  for (int k = 0; k < 3; ++k) d[k] -= h * axis[k];
  const double q = norm(d);
  if (!(q > 0) || !(l2 > 0)) return std::nullopt;  // `towards` on the axis: no meridian
  Ball ball;
  for (int k = 0; k < 3; ++k) ball.centre[k] = m[k] + t.axis_offset * d[k] / q;
  ball.radius = t.radius;
  return ball;
}

}  // namespace snowglobe::refine
