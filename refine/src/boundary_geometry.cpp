#include "boundary_geometry.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <gmp.h>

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
// The triangle form is homogeneous of degree 6 in (u, v, q): scaled by a power of two it
// keeps its sign, and the callers scale the differences to magnitude about 1 so that
// nothing overflows (unscaled, |q|^2 |w|^2 overflows once coordinates pass 2^170, inside
// the predicates' range, and an overflowed interval bound is no bound).
template <class T>
T triangle_form(const std::array<T, 3>& u, const std::array<T, 3>& v, const std::array<T, 3>& q) {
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
  // |q|² |w|² - q.(|u|² (v x w) + |v|² (w x u)) < 0. The differences are scaled by
  // 2^-e, e the exponent of the largest (rounded) one: exact in doubles unless a result is
  // subnormal, which the filter tolerates and the intervals' outward rounding covers.
  P3 u = sub(b, a), v = sub(c, a), q = sub(p, a);
  double m = 0;
  for (int k = 0; k < 3; ++k) m = std::max({m, std::fabs(u[k]), std::fabs(v[k]), std::fabs(q[k])});
  const double scale = m > 0 ? std::ldexp(1.0, -std::ilogb(m)) : 1.0;
  for (P3* d : {&u, &v, &q})
    for (double& x : *d) x *= scale;
  {
    const P3 w = cross(u, v), vw = cross(v, w), wu = cross(w, u);
    const double uu = dot(u, u), vv = dot(v, v), qq = dot(q, q), ww = dot(w, w);
    const double f = triangle_form<double>(u, v, q);
    const double mag = qq * ww + norm(q) * (uu * norm(vw) + vv * norm(wu));
    // (A tiny magnitude means terms that underflowed, whose error is absolute: intervals.)
    if (mag > 0x1p-900 && std::fabs(f) > kLoose * mag) return f < 0;
  }
  using solver::DoubleInterval;
  const DoubleInterval s(scale);
  auto scaled = [&](const double* x, const double* y) {
    const std::array<DoubleInterval, 3> d = sub<DoubleInterval>(x, y, lift_interval);
    return std::array<DoubleInterval, 3>{d[0] * s, d[1] * s, d[2] * s};
  };
  bool inside;
  if (decided(triangle_form<DoubleInterval>(scaled(b, a), scaled(c, a), scaled(p, a)), inside)) return inside;
  return triangle_form<Rational>(rsub(b, a), rsub(c, a), rsub(p, a)) < 0;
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

namespace {
// Integers of the plane search, kept per thread (GMP integers allocate; rationals also
// reduce by a gcd at every operation, which was most of the search's time).
struct PlaneScratch {
  static constexpr int kWindow = 2 * kSnapUlps + 1;
  mpz_t A[3], U[3], V[3], N[3], D, m, t, r1[kWindow], r2[kWindow], rd, R;
  PlaneScratch() {
    for (int k = 0; k < 3; ++k) mpz_inits(A[k], U[k], V[k], N[k], nullptr);
    mpz_inits(D, m, t, rd, R, nullptr);
    for (int i = 0; i < kWindow; ++i) mpz_inits(r1[i], r2[i], nullptr);
  }
  ~PlaneScratch() {
    for (int k = 0; k < 3; ++k) mpz_clears(A[k], U[k], V[k], N[k], nullptr);
    mpz_clears(D, m, t, rd, R, nullptr);
    for (int i = 0; i < kWindow; ++i) mpz_clears(r1[i], r2[i], nullptr);
  }
  PlaneScratch(const PlaneScratch&) = delete;
  PlaneScratch& operator=(const PlaneScratch&) = delete;
};

// x = X 2^E with X an integer of at most 53 bits (x finite; 0 has X = 0).
void split_double(double x, std::int64_t& X, int& E) {
  if (x == 0) {
    X = 0, E = std::numeric_limits<int>::max();
    return;
  }
  int e;
  const double f = std::frexp(x, &e);  // x = f 2^e, |f| in [1/2, 1)
  X = static_cast<std::int64_t>(std::ldexp(f, 53));
  E = e - 53;
}
// out = x 2^-e0 (an integer: e0 is at most x's exponent E).
void scaled(mpz_t out, double x, int e0) {
  std::int64_t X;
  int E;
  split_double(x, X, E);
  mpz_set_si(out, static_cast<long>(X));
  if (X != 0) mpz_mul_2exp(out, out, static_cast<mp_bitcnt_t>(E - e0));
}
// e0 = min(e0, the exponent of x's least significant bit) (0 leaves it).
void lower_exponent(double x, int& e0) {
  std::int64_t X;
  int E;
  split_double(x, X, E);
  e0 = std::min(e0, E);
}
// In units of 2^e0 (e0 at most every coordinate's exponent): A = a, U = b - a, V = c - a
// and the normal N = U x V, exact integers.
void plane_integers(const double* a, const double* b, const double* c, int e0, PlaneScratch& z) {
  for (int q = 0; q < 3; ++q) {
    scaled(z.A[q], a[q], e0);
    scaled(z.U[q], b[q], e0);
    mpz_sub(z.U[q], z.U[q], z.A[q]);
    scaled(z.V[q], c[q], e0);
    mpz_sub(z.V[q], z.V[q], z.A[q]);
  }
  for (int q = 0; q < 3; ++q) {
    const int r = (q + 1) % 3, s = (q + 2) % 3;
    mpz_mul(z.N[q], z.U[r], z.V[s]);
    mpz_mul(z.t, z.U[s], z.V[r]);
    mpz_sub(z.N[q], z.N[q], z.t);
  }
}
}  // namespace

void project_to_plane(const double* a, const double* b, const double* c, P3& p) {
  if (predicates::orient3d(a, b, c, p.data()) == predicates::Sign::Zero) return;
  // The step is -(D / |N|^2) N with N = (b - a) x (c - a) and D = N.(p - a), both exact
  // (integers in units of 2^e0, as in snap_to_plane; rationals reduced by a gcd at every
  // operation cost 4% of refining a surface sample's hull), rounded once each: a normal
  // rounded in doubles is tilted by its triangle's condition times the rounding (thin
  // triangles are common among subfacets), and the point would land on the tilted
  // plane, its distance from p times the tilt away. So p ends within an ulp or so of
  // the plane. In units: N is 2^(2 e0), D 2^(3 e0), |N|^2 2^(4 e0), the step 2^e0.
  int e0 = std::numeric_limits<int>::max();
  for (const double* x : {a, b, c, static_cast<const double*>(p.data())})
    for (int q = 0; q < 3; ++q) lower_exponent(x[q], e0);
  if (e0 == std::numeric_limits<int>::max()) return;  // every coordinate 0
  thread_local PlaneScratch z;
  plane_integers(a, b, c, e0, z);
  mpz_set_ui(z.D, 0);   // D = N.(p - a)
  mpz_set_ui(z.m, 0);   // |N|^2
  for (int q = 0; q < 3; ++q) {
    scaled(z.t, p[static_cast<std::size_t>(q)], e0);
    mpz_sub(z.t, z.t, z.A[q]);
    mpz_addmul(z.D, z.N[q], z.t);
    mpz_addmul(z.m, z.N[q], z.N[q]);
  }
  if (mpz_sgn(z.m) == 0) return;  // (collinear: no plane)
  long ed, em;
  const double d = mpz_get_d_2exp(&ed, z.D), m = mpz_get_d_2exp(&em, z.m);  // (truncated: within an ulp)
  for (int q = 0; q < 3; ++q) {
    if (mpz_sgn(z.N[q]) == 0) continue;
    long en;
    const double n = mpz_get_d_2exp(&en, z.N[q]);
    p[static_cast<std::size_t>(q)] -= std::ldexp(d * n / m, static_cast<int>(std::clamp<long>(ed + en - em + e0, -3000, 3000)));
  }
}

bool snap_to_plane(const double* a, const double* b, const double* c, P3& p) {
  if (predicates::orient3d(a, b, c, p.data()) == predicates::Sign::Zero) return true;
  // Solve the plane equation for the coordinate with the largest normal component,
  // trying the other two at small ulp offsets.
  const P3 nd = cross(sub(b, a), sub(c, a));
  int k = 0;
  for (int i = 1; i < 3; ++i)
    if (std::fabs(nd[i]) > std::fabs(nd[k])) k = i;
  const int i1 = (k + 1) % 3, i2 = (k + 2) % 3;
  constexpr int W = PlaneScratch::kWindow;
  double v1[W], v2[W];
  for (int i = 0; i < W; ++i) v1[i] = step_ulps(p[i1], offset(i)), v2[i] = step_ulps(p[i2], offset(i));
  // Every double involved is an integer times 2^e0 (e0 the least exponent among them):
  // in those units the normal N = (B - A) x (C - A), D = N.A and, for a try (q1, q2),
  // R = D - N1 Q1 - N2 Q2 are integers, and xk = (R / Nk) 2^e0 -- a candidate double
  // only if the odd part m of Nk divides R. Residues modulo m decide that for every
  // try; the division is done only for those that pass. (Exactly the tries, order and
  // answer of the search in rationals it replaces.)
  int e0 = std::numeric_limits<int>::max();
  for (int q = 0; q < 3; ++q) lower_exponent(a[q], e0), lower_exponent(b[q], e0), lower_exponent(c[q], e0);
  for (int i = 0; i < W; ++i) lower_exponent(v1[i], e0), lower_exponent(v2[i], e0);
  if (e0 == std::numeric_limits<int>::max()) e0 = 0;  // every coordinate 0
  thread_local PlaneScratch z;
  plane_integers(a, b, c, e0, z);
  if (mpz_sgn(z.N[k]) == 0) return false;  // (a degenerate triangle)
  mpz_mul(z.D, z.N[0], z.A[0]);
  mpz_addmul(z.D, z.N[1], z.A[1]);
  mpz_addmul(z.D, z.N[2], z.A[2]);
  mpz_abs(z.m, z.N[k]);
  mpz_tdiv_q_2exp(z.m, z.m, mpz_scan1(z.m, 0));
  // A coordinate whose normal component is 0 does not change xk: it stays put (the
  // offsets the loops would try for it repeat the same xk; the first success has offset
  // 0 there anyway). Planes through an axis are common in mechanical parts.
  const int max_i = mpz_sgn(z.N[i1]) == 0 ? 0 : 2 * kSnapUlps, max_j = mpz_sgn(z.N[i2]) == 0 ? 0 : 2 * kSnapUlps;
  const bool filter = mpz_cmp_ui(z.m, 1) != 0;
  if (filter) {
    mpz_mod(z.rd, z.D, z.m);
    for (int i = 0; i <= max_i; ++i) {
      scaled(z.t, v1[i], e0);
      mpz_mul(z.r1[i], z.N[i1], z.t);
      mpz_mod(z.r1[i], z.r1[i], z.m);
    }
    for (int j = 0; j <= max_j; ++j) {
      scaled(z.t, v2[j], e0);
      mpz_mul(z.r2[j], z.N[i2], z.t);
      mpz_mod(z.r2[j], z.r2[j], z.m);
    }
  }
  for (int s = 0; s <= 2 * kSnapUlps; ++s)  // by growing L1 distance of the offsets
    for (int i = 0; i <= max_i; ++i)
      for (int j = 0; j <= max_j; ++j) {
        if (i + j != s) continue;
        if (filter) {
          // rd = r1 + r2 (mod m), with 0 <= r1 + r2 < 2m.
          mpz_add(z.t, z.r1[i], z.r2[j]);
          if (mpz_cmp(z.t, z.rd) != 0) {
            mpz_sub(z.t, z.t, z.m);
            if (mpz_cmp(z.t, z.rd) != 0) continue;
          }
        }
        P3 q;
        q[i1] = v1[i];
        q[i2] = v2[j];
        // R = D - N1 Q1 - N2 Q2; xk = R / Nk 2^e0 must be a double.
        mpz_set(z.R, z.D);
        scaled(z.t, q[i1], e0);
        mpz_submul(z.R, z.N[i1], z.t);
        scaled(z.t, q[i2], e0);
        mpz_submul(z.R, z.N[i2], z.t);
        if (!mpz_divisible_p(z.R, z.m)) continue;
        // Nk = +-m 2^t2, so xk = +-(R / m) 2^(e0 - t2): a double iff the odd part of
        // R / m has at most 53 bits (and it is in range).
        mpz_divexact(z.R, z.R, z.m);
        if (mpz_sgn(z.N[k]) < 0) mpz_neg(z.R, z.R);
        double xk = 0;
        if (mpz_sgn(z.R) != 0) {
          const mp_bitcnt_t low = mpz_scan1(z.R, 0);
          mpz_tdiv_q_2exp(z.t, z.R, low);  // (exact: the low bits are 0)
          if (mpz_sizeinbase(z.t, 2) > 53) continue;
          const long e = static_cast<long>(e0) - static_cast<long>(mpz_scan1(z.N[k], 0)) + static_cast<long>(low);
          // An integer below 2^53 times a power of two is exactly that double when it
          // is a normal one. (A subnormal solution is not taken: the mesh would round
          // it to 0, off the plane.)
          xk = std::ldexp(mpz_get_d(z.t), static_cast<int>(std::clamp<long>(e, -3000, 3000)));
          if (!std::isfinite(xk) || std::fabs(xk) < std::numeric_limits<double>::min()) continue;
        }
        q[k] = xk;
        if (predicates::orient3d(a, b, c, q.data()) == predicates::Sign::Zero) {
          p = q;
          return true;
        }
      }
  return false;
}

}  // namespace snowglobe::refine::detail
