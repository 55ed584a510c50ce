#include "boundary_geometry.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <snowglobe/predicates/orient.hpp>
#include <snowglobe/solver/number.hpp>

namespace snowglobe::refine::detail {

namespace {
using solver::Rational;
using solver::to_rational;
using RV = std::array<Rational, 3>;

// Vector algebra in any arithmetic T: double (rounded, for the filters), double
// intervals (enclosed) and rationals (exact), the points lifted from doubles by lift.
template <class T>
T dot(const std::array<T, 3>& u, const std::array<T, 3>& v) {
  return u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
}
template <class T>
std::array<T, 3> cross(const std::array<T, 3>& u, const std::array<T, 3>& v) {
  return {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
}
template <class T, class Lift>
std::array<T, 3> sub(const double* p, const double* q, Lift lift) {
  return {lift(p[0]) - lift(q[0]), lift(p[1]) - lift(q[1]), lift(p[2]) - lift(q[2])};
}
const auto lift_double = [](double x) { return x; };
const auto lift_interval = [](double x) { return solver::DoubleInterval(x); };
const auto lift_rational = [](double x) { return to_rational(x); };
P3 sub(const double* p, const double* q) { return sub<double>(p, q, lift_double); }
RV rsub(const double* p, const double* q) { return sub<Rational>(p, q, lift_rational); }
double norm(const P3& u) { return std::sqrt(dot(u, u)); }

// The filters below use a deliberately loose relative bound (1e-9, about 10^7 times the
// rounding error of these few operations) instead of a derived one; the near-zero
// cases go to outward-rounded double intervals, and only those still undecided to
// rationals. (Snow-globe points sit a relative 1e-9 outside the diametral balls they
// avoid: every one used to reach the rationals, a fiftieth of a refinement's time.)
constexpr double kLoose = 1e-9;

// The diametral-ball forms, in any arithmetic T built from doubles by lift: negative iff
// p is strictly inside. Edge ab: (p - a).(p - b). Triangle abc: with u = b - a,
// v = c - a, w = u x v, q = p - a, the circumcentre is a + (|u|² (v x w) + |v|² (w x u))
// / (2 |w|²), and p is inside iff |q|² |w|² - q.(|u|² (v x w) + |v|² (w x u)) < 0.
template <class T, class Lift>
T edge_form(const double* a, const double* b, const double* p, Lift lift) {
  return dot<T>(sub<T>(p, a, lift), sub<T>(p, b, lift));
}
template <class T, class Lift>
T triangle_form(const double* a, const double* b, const double* c, const double* p, Lift lift) {
  const std::array<T, 3> u = sub<T>(b, a, lift), v = sub<T>(c, a, lift), q = sub<T>(p, a, lift);
  const std::array<T, 3> w = cross(u, v), vw = cross(v, w), wu = cross(w, u);
  const T uu = dot(u, u), vv = dot(v, v);
  std::array<T, 3> s;
  for (int k = 0; k < 3; ++k) s[k] = uu * vw[k] + vv * wu[k];
  return dot(q, q) * dot(w, w) - dot(q, s);
}
// Whether the form's enclosure lies strictly on one side of 0; `inside` then tells which.
bool decided(const solver::DoubleInterval& f, bool& inside) {
  if (f.hi() >= 0 && f.lo() <= 0) return false;
  inside = f.hi() < 0;
  return true;
}

// The double x as an exact rational test: whether r is a double, and which.
bool exact_double(const Rational& r, double& out) {
  out = solver::to_double(r);
  return std::isfinite(out) && to_rational(out) == r;
}

// Offsets in ulps, nearest first: 0, 1, -1, 2, -2, ...
constexpr int kSnapUlps = 4;
double step_ulps(double x, int k) {
  if (x == 0) return x;  // the ulps of 0 are subnormal, outside the predicates' range
  for (; k > 0; --k) x = std::nextafter(x, INFINITY);
  for (; k < 0; ++k) x = std::nextafter(x, -INFINITY);
  return x;
}
int offset(int i) { return (i % 2 == 1) ? (i + 1) / 2 : -(i / 2); }
}  // namespace

bool in_diametral_ball(const double* a, const double* b, const double* p) {
  const P3 u = sub(p, a), v = sub(p, b);
  const double f = dot(u, v);
  const double mag = std::fabs(u[0] * v[0]) + std::fabs(u[1] * v[1]) + std::fabs(u[2] * v[2]);
  if (std::fabs(f) > kLoose * mag) return f < 0;
  bool inside;
  if (decided(edge_form<solver::DoubleInterval>(a, b, p, lift_interval), inside)) return inside;
  return edge_form<Rational>(a, b, p, lift_rational) < 0;
}

bool in_diametral_ball(const double* a, const double* b, const double* c, const double* p) {
  // With u = b - a, v = c - a, w = u x v, q = p - a, the circumcentre is
  // a + (|u|² (v x w) + |v|² (w x u)) / (2 |w|²), and p is inside iff
  // |q|² |w|² - q.(|u|² (v x w) + |v|² (w x u)) < 0.
  {
    const P3 u = sub(b, a), v = sub(c, a), q = sub(p, a), w = cross(u, v);
    const P3 vw = cross(v, w), wu = cross(w, u);
    const double uu = dot(u, u), vv = dot(v, v), qq = dot(q, q), ww = dot(w, w);
    P3 s;
    for (int k = 0; k < 3; ++k) s[k] = uu * vw[k] + vv * wu[k];
    const double f = qq * ww - dot(q, s);
    const double mag = qq * ww + norm(q) * (uu * norm(vw) + vv * norm(wu));
    if (std::fabs(f) > kLoose * mag) return f < 0;
  }
  bool inside;
  if (decided(triangle_form<solver::DoubleInterval>(a, b, c, p, lift_interval), inside)) return inside;
  return triangle_form<Rational>(a, b, c, p, lift_rational) < 0;
}

// Coordinate j of the point of line ab whose coordinate k is x: the double c with
// (b_k - a_k)(c - a_j) = (x - a_k)(b_j - a_j) exactly, if there is one. Its estimate
// c0 = a_j + (x - a_k)(b_j - a_j) / (b_k - a_k) in doubles is off by at most
// 5.02u |P| + 1.01u |c0| (P the quotient, five roundings; u = 2^-53), and every double
// in that window is tried with the exact orient2d of the points projected on (k, j).
// 1: found (in c); 0: there is none; -1: the window holds too many doubles (the
// estimate cancelled), or leaves the predicates' range -- the caller decides exactly.
int line_coordinate(const double* a, const double* b, int k, int j, double x, double& c) {
  constexpr double u = 0x1p-53;
  constexpr int kMaxTries = 16;
  const double P = (x - a[k]) * (b[j] - a[j]) / (b[k] - a[k]);
  const double c0 = a[j] + P;
  const double E = (5.1 * u * std::fabs(P) + 1.1 * u * std::fabs(c0)) * 1.01;
  const double lo = c0 - E * 1.01, hi = c0 + E * 1.01;
  auto admissible = [](double y) { return y == 0 || (std::fabs(y) >= 0x1p-130 && std::fabs(y) <= 0x1p+170); };
  if (!std::isfinite(c0) || !admissible(x) || !admissible(lo) || !admissible(hi) || (lo < 0 && hi > 0)) return -1;
  const double A[2] = {a[k], a[j]}, B[2] = {b[k], b[j]};
  auto on_line = [&](double y) {
    const double C[2] = {x, y};
    return predicates::orient2d(A, B, C) == predicates::Sign::Zero;
  };
  int tries = 0;
  for (double y = c0; y >= lo; y = std::nextafter(y, -INFINITY)) {
    if (++tries > kMaxTries) return -1;
    if (on_line(y)) return c = y, 1;
  }
  for (double y = std::nextafter(c0, INFINITY); y <= hi; y = std::nextafter(y, INFINITY)) {
    if (++tries > kMaxTries) return -1;
    if (on_line(y)) return c = y, 1;
  }
  return 0;
}

bool snap_to_line(const double* a, const double* b, P3& p) {
  if (predicates::collinear(a, b, p.data())) return true;
  // Parametrise by the coordinate along which ab moves most; the others follow exactly
  // (a double when line_coordinate finds one, in rationals when it cannot tell: the
  // rational search alone was 6% of refining the knot hull, and finds the same point).
  const P3 d = sub(b, a);
  int k = 0;
  for (int i = 1; i < 3; ++i)
    if (std::fabs(d[i]) > std::fabs(d[k])) k = i;
  for (int i = 0; i < 2 * kSnapUlps + 1; ++i) {
    const double xk = step_ulps(p[k], offset(i));
    P3 q;
    q[k] = xk;
    bool ok = true;
    for (int j = 0; j < 3 && ok; ++j) {
      if (j == k) continue;
      const int found = line_coordinate(a, b, k, j, xk, q[j]);
      if (found >= 0) {
        ok = found == 1;
      } else {
        const RV rd = rsub(b, a);
        const Rational t = (to_rational(xk) - to_rational(a[k])) / rd[k];
        ok = exact_double(to_rational(a[j]) + t * rd[j], q[j]);
      }
    }
    if (ok && predicates::collinear(a, b, q.data())) {
      p = q;
      return true;
    }
  }
  return false;
}

bool snap_to_plane(const double* a, const double* b, const double* c, P3& p) {
  if (predicates::orient3d(a, b, c, p.data()) == predicates::Sign::Zero) return true;
  // Solve the plane equation for the coordinate with the largest normal component,
  // trying the other two at small ulp offsets.
  const P3 n = cross(sub(b, a), sub(c, a));
  int k = 0;
  for (int i = 1; i < 3; ++i)
    if (std::fabs(n[i]) > std::fabs(n[k])) k = i;
  const int i1 = (k + 1) % 3, i2 = (k + 2) % 3;
  const RV rn = cross(rsub(b, a), rsub(c, a));
  const RV ra = {to_rational(a[0]), to_rational(a[1]), to_rational(a[2])};
  const Rational d = dot(rn, ra);
  // A coordinate whose normal component is 0 does not change xk: it stays put (the
  // offsets the loops would try for it repeat the same xk; the first success has offset
  // 0 there anyway). Planes through an axis are common in mechanical parts.
  const int max_i = rn[i1] == 0 ? 0 : 2 * kSnapUlps, max_j = rn[i2] == 0 ? 0 : 2 * kSnapUlps;
  double v1[2 * kSnapUlps + 1], v2[2 * kSnapUlps + 1];
  for (int i = 0; i <= max_i; ++i) v1[i] = step_ulps(p[i1], offset(i));
  for (int j = 0; j <= max_j; ++j) v2[j] = step_ulps(p[i2], offset(j));
  // xk = (d - n1 x1 - n2 x2) / nk is dyadic (a double candidate) only if the odd part m
  // of nk's numerator divides d - n1 x1 - n2 x2 scaled to an integer: residues modulo m
  // rule out most tries before their rational division (for a plane in general
  // position all of them; the search was 28% of refining the knot hull).
  using boost::multiprecision::mpz_int;
  mpz_int m = abs(mpz_int(boost::multiprecision::numerator(rn[k])));
  m >>= static_cast<unsigned>(boost::multiprecision::lsb(m));
  mpz_int rd, r1[2 * kSnapUlps + 1], r2[2 * kSnapUlps + 1];
  if (m != 1) {
    // Every term times 2^S is an integer for S the largest denominator exponent.
    std::vector<Rational> terms{d};
    for (int i = 0; i <= max_i; ++i) terms.push_back(rn[i1] * to_rational(v1[i]));
    for (int j = 0; j <= max_j; ++j) terms.push_back(rn[i2] * to_rational(v2[j]));
    unsigned S = 0;
    for (const Rational& t : terms)
      S = std::max(S, static_cast<unsigned>(boost::multiprecision::msb(mpz_int(boost::multiprecision::denominator(t)))));
    auto residue = [&](const Rational& t) {
      const mpz_int scaled = mpz_int(boost::multiprecision::numerator(t)) << (S - static_cast<unsigned>(boost::multiprecision::msb(
                                                                                mpz_int(boost::multiprecision::denominator(t)))));
      mpz_int r = scaled % m;
      if (r < 0) r += m;
      return r;
    };
    rd = residue(terms[0]);
    for (int i = 0; i <= max_i; ++i) r1[i] = residue(terms[static_cast<std::size_t>(1 + i)]);
    for (int j = 0; j <= max_j; ++j) r2[j] = residue(terms[static_cast<std::size_t>(2 + max_i + j)]);
  }
  for (int s = 0; s <= 2 * kSnapUlps; ++s)  // by growing L1 distance of the offsets
    for (int i = 0; i <= max_i; ++i)
      for (int j = 0; j <= max_j; ++j) {
        if (i + j != s) continue;
        if (m != 1) {
          mpz_int r = rd - r1[i] - r2[j];
          if (r % m != 0) continue;
        }
        P3 q;
        q[i1] = v1[i];
        q[i2] = v2[j];
        const Rational xk = (d - rn[i1] * to_rational(q[i1]) - rn[i2] * to_rational(q[i2])) / rn[k];
        if (!exact_double(xk, q[k])) continue;
        if (predicates::orient3d(a, b, c, q.data()) == predicates::Sign::Zero) {
          p = q;
          return true;
        }
      }
  return false;
}

}  // namespace snowglobe::refine::detail
