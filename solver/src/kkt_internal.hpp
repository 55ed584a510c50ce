#pragma once
// Shared internals of the KKT optimizers (kkt_enumerator.cpp, branch_and_bound.cpp):
// interval and exact arithmetic for one active set, its linear system and candidates,
// and the Enumerator that decides candidates and keeps the certified best. Not installed.

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <vector>

#include <snowglobe/solver/kkt_enumerator.hpp>
#include <snowglobe/solver/number.hpp>

namespace snowglobe::solver::detail {


using DI = DoubleInterval;
template <class T>
using V3 = std::array<T, 3>;

template <class T>
SNOWGLOBE_HOT_INLINE T dot(const V3<T>& a, const V3<T>& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
template <class T>
SNOWGLOBE_HOT_INLINE V3<T> sub(const V3<T>& a, const V3<T>& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
template <class T>
SNOWGLOBE_HOT_INLINE V3<T> cross(const V3<T>& a, const V3<T>& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

// A fixed-capacity vector: combinations have at most 4 rows, so no heap traffic.
template <class T, std::size_t N>
class Small {
 public:
  void push_back(const T& x) { data_[size_++] = x; }
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  T& operator[](std::size_t i) { return data_[i]; }
  const T& operator[](std::size_t i) const { return data_[i]; }
  T& back() { return data_[size_ - 1]; }
  const T* begin() const { return data_.data(); }
  const T* end() const { return data_.data() + size_; }

 private:
  std::array<T, N> data_{};
  std::size_t size_ = 0;
};

// What is known about a sign: exact for rationals; intervals may not know.
enum class Sgn { Neg, Zero, Pos, Unknown };
inline Sgn sgn(const Rational& x) { return x.sign() < 0 ? Sgn::Neg : (x.sign() > 0 ? Sgn::Pos : Sgn::Zero); }
inline Sgn sgn(const DI& x) {
  if (x.lo() > 0) return Sgn::Pos;
  if (x.hi() < 0) return Sgn::Neg;
  if (x.lo() == 0 && x.hi() == 0) return Sgn::Zero;
  return Sgn::Unknown;
}
inline int as_int(Sgn s) { return s == Sgn::Neg ? -1 : (s == Sgn::Pos ? 1 : 0); }

// The problem's numbers in arithmetic T: sites, primitive data, and for each primitive
// g(x) = alpha |x|² + beta . x + gamma (ball: |x - c|² - r², halfspace: n.x - d).
template <class T>
struct Inputs {
  bool planes = false;  // the objective: weighted planes (true) or sites
  std::vector<V3<T>> N;  // objective planes, scaled by their weights: w n, w d
  std::vector<T> Nd;
  std::vector<V3<T>> P, C;
  std::vector<T> P2;     // |p|²
  std::vector<T> Cterm;  // ball: |c|² - r²; halfspace: d
  std::vector<char> ball;  // (char, not bool: read in the inner loops)
  // Spindle tori (problem.hpp): midpoint m, axis w = b - a, |w|², s² = r² - |w|²/4,
  // indexed like the primitives (unused entries for the others).
  std::vector<char> torus;
  std::vector<V3<T>> TM, TW;
  std::vector<T> TWW, TS2;
};

template <class T>
T lift(double x);
template <>
inline Rational lift<Rational>(double x) {
  return to_rational(x);
}
template <>
inline DI lift<DI>(double x) {
  return DI(x);
}

// The problem's sizes with every entry zero: fill_objective / fill_primitive fill entries
// one at a time, so the exact inputs can be built only where a solve needs them.
template <class T>
Inputs<T> empty_inputs(const Problem& pr) {
  Inputs<T> in;
  in.planes = !pr.weighted_planes().empty();
  const std::size_t n = in.planes ? pr.weighted_planes().size() : pr.sites().size(), np = pr.primitives().size();
  if (in.planes) {
    in.N.resize(n);
    in.Nd.resize(n);
  } else {
    in.P.resize(n);
    in.P2.resize(n);
  }
  in.C.resize(np);
  in.Cterm.resize(np);
  in.ball.resize(np);
  in.torus.resize(np);
  in.TM.resize(np);
  in.TW.resize(np);
  in.TWW.resize(np);
  in.TS2.resize(np);
  return in;
}
template <class T>
void fill_objective(Inputs<T>& in, const Problem& pr, std::size_t i) {
  if (in.planes) {
    const Problem::WeightedPlane& wp = pr.weighted_planes()[i];
    const T w = lift<T>(wp.w);
    in.N[i] = {w * lift<T>(wp.n[0]), w * lift<T>(wp.n[1]), w * lift<T>(wp.n[2])};
    in.Nd[i] = w * lift<T>(wp.d);
    return;
  }
  const Vec3& p = pr.sites()[i];
  in.P[i] = {lift<T>(p[0]), lift<T>(p[1]), lift<T>(p[2])};
  in.P2[i] = dot(in.P[i], in.P[i]);
}
template <class T>
void fill_primitive(Inputs<T>& in, const Problem& pr, std::size_t j) {
  const Primitive& q = pr.primitives()[j];
  in.C[j] = {lift<T>(q.v[0]), lift<T>(q.v[1]), lift<T>(q.v[2])};
  const bool ball = q.kind == Primitive::Kind::Ball, torus = q.kind == Primitive::Kind::Torus;
  in.ball[j] = ball;
  in.torus[j] = torus;
  const T s = lift<T>(q.s);
  in.Cterm[j] = ball ? dot(in.C[j], in.C[j]) - s * s : s;
  if (!torus) return;  // the torus data stays zero for the others
  const T half = lift<T>(0.5), quarter = lift<T>(0.25);
  const V3<T> a = in.C[j], b = {lift<T>(q.w[0]), lift<T>(q.w[1]), lift<T>(q.w[2])};
  in.TM[j] = {half * (a[0] + b[0]), half * (a[1] + b[1]), half * (a[2] + b[2])};
  in.TW[j] = sub(b, a);
  in.TWW[j] = dot(in.TW[j], in.TW[j]);
  in.TS2[j] = s * s - quarter * in.TWW[j];
}
template <class T>
Inputs<T> make_inputs(const Problem& pr) {
  Inputs<T> in = empty_inputs<T>(pr);
  const std::size_t n = in.planes ? in.N.size() : in.P.size();
  for (std::size_t i = 0; i < n; ++i) fill_objective(in, pr, i);
  for (std::size_t j = 0; j < in.C.size(); ++j) fill_primitive(in, pr, j);
  return in;
}

// The sign of n.x - d over the box [lo, hi] (a point when lo == hi) in plain doubles:
// the extreme corners per axis, whose rounding error is below 4u of the sum of the
// terms' magnitudes, against a relative margin of 1e-15 (> 8u) and an absolute one for
// underflow; 0 when the margin cannot tell. abs_d = |d| (branch and bound keeps it).
SNOWGLOBE_HOT_INLINE int halfspace_box_sign(const double* n, double d, double abs_d, const double* lo, const double* hi) {
  double mn = -d, mx = -d, mag = abs_d;
  for (int k = 0; k < 3; ++k) {
    const double a = n[k] * lo[k], b = n[k] * hi[k];
    mn += std::min(a, b);
    mx += std::max(a, b);
    mag += std::max(std::fabs(a), std::fabs(b));
  }
  const double err = mag * 1e-15 + 1e-300;
  return static_cast<int>(mn - err > 0) - static_cast<int>(mx + err < 0);
}

// The double-interval inputs in a frame centred at o (x_local = x - o), enclosed
// outward. Every quantity the filter decides is invariant under the shift, and the
// region's bounding ball centred at o puts its coordinates at the scale of the ball:
// the sums and differences of the systems then lose precision relative to the ball's
// radius instead of to the coordinates' magnitude -- for a globe of radius 1e-3 at
// distance 1 from the origin, enclosures a thousand to a million times narrower.
// Fills `in` (whatever it held: every entry a solve reads is overwritten, and its
// vectors keep their capacity, so storage reused between solves costs no allocation).
inline void shifted_inputs(Inputs<DI>& in, const Problem& pr, const Vec3& o) {
  in.planes = !pr.weighted_planes().empty();
  const std::size_t n = in.planes ? pr.weighted_planes().size() : pr.sites().size(), np = pr.primitives().size();
  in.N.resize(in.planes ? n : 0);
  in.Nd.resize(in.planes ? n : 0);
  in.P.resize(in.planes ? 0 : n);
  in.P2.resize(in.planes ? 0 : n);
  for (auto* v : {&in.C, &in.TM, &in.TW}) v->resize(np);
  for (auto* v : {&in.Cterm, &in.TWW, &in.TS2}) v->resize(np);
  in.ball.resize(np);
  in.torus.resize(np);
  const V3<DI> O{DI(o[0]), DI(o[1]), DI(o[2])};
  for (std::size_t i = 0; i < in.N.size(); ++i) {
    fill_objective(in, pr, i);
    in.Nd[i] = in.Nd[i] - dot(in.N[i], O);
  }
  for (std::size_t i = 0; i < in.P.size(); ++i) {
    const Vec3& p = pr.sites()[i];
    in.P[i] = sub(V3<DI>{DI(p[0]), DI(p[1]), DI(p[2])}, O);
    in.P2[i] = dot(in.P[i], in.P[i]);
  }
  for (std::size_t j = 0; j < np; ++j) {
    const Primitive& q = pr.primitives()[j];
    if (q.kind == Primitive::Kind::Torus) {
      fill_primitive(in, pr, j);
      in.C[j] = sub(in.C[j], O);
      in.TM[j] = sub(in.TM[j], O);
      continue;
    }
    // (The torus entries of the others are never read.)
    const V3<DI> c{DI(q.v[0]), DI(q.v[1]), DI(q.v[2])};
    const bool ball = q.kind == Primitive::Kind::Ball;
    in.ball[j] = ball;
    in.torus[j] = 0;
    if (ball) {
      in.C[j] = sub(c, O);
      in.Cterm[j] = dot(in.C[j], in.C[j]) - sqr(DI(q.s));
    } else {
      in.C[j] = c;
      in.Cterm[j] = DI(q.s) - dot(c, O);  // n.(x - o) <= d - n.o
    }
  }
}
// Storage for the double-interval inputs, kept per thread between solves: refinement
// runs thousands of small solves, and allocating and zeroing a dozen vectors for each
// was about a twentieth of one.
inline Inputs<DI>& spare_inputs() {
  thread_local Inputs<DI> spare;
  return spare;
}

// The torus's two polynomials at x (d = x - m): E = |d|² - |w|²/4 and
// G = |w|² E² - 4 s² (|w|² |d|² - (d.w)²); inside iff E < 0 or G < 0 (problem.hpp).
// dd and dw are |d|² and d.w, passed so that box evaluation can use tighter ranges.
template <class T>
std::pair<T, T> torus_polynomials(const Inputs<T>& in, std::size_t j, const T& dd, const T& dw) {
  const T E = dd - lift<T>(0.25) * in.TWW[j];
  const T G = in.TWW[j] * E * E - lift<T>(4.0) * in.TS2[j] * (in.TWW[j] * dd - dw * dw);
  return {E, G};
}
// The side of a torus from the signs of E and G: Unknown when they cannot tell.
inline Sgn torus_side(Sgn e, Sgn g) {
  if (e == Sgn::Neg || g == Sgn::Neg) return Sgn::Neg;  // inside either way
  if (e == Sgn::Unknown || g == Sgn::Unknown) return Sgn::Unknown;
  return g;  // E >= 0: the sign of G (0 on the surface)
}
template <class T>
Sgn torus_sign(const Inputs<T>& in, std::size_t j, const V3<T>& x) {
  const V3<T> d = sub(x, in.TM[j]);
  const auto [E, G] = torus_polynomials(in, j, dot(d, d), dot(d, in.TW[j]));
  return torus_side(sgn(E), sgn(G));
}

// The linear equations of a combination and the point or line they define.
template <class T>
struct Solved {
  // RankDeficient: the stationarity span is degenerate (e.g. a site at a ball's centre),
  // so the KKT points form a continuum; solving again with a completion picks
  // representatives of it.
  enum Kind { Point, Line, Degenerate, Unknown, RankDeficient } kind = Degenerate;
  V3<T> x0, d;
  int quadric = -1;
};

template <class T>
Sgn vector_zero(const V3<T>& v) {  // Zero: all exactly 0; Pos: certainly nonzero
  bool unknown = false;
  for (const T& c : v) {
    const Sgn s = sgn(c);
    if (s == Sgn::Pos || s == Sgn::Neg) return Sgn::Pos;
    unknown |= s == Sgn::Unknown;
  }
  return unknown ? Sgn::Unknown : Sgn::Zero;
}

// The bounding ball of the region, for recognising solutions that lie outside it.
struct Bound {
  Vec3 centre{};
  double radius = 0;
};

// Whether x = numerator / det, with det possibly 0, certainly lies outside the bound:
// |x_k| >= |N_k| / max|det| > |c_k| + r for some k. Then the system is singular (no
// isolated solution) or its solution is infeasible; either way there is no candidate.
inline bool far_outside(const DI& det, const V3<DI>& numerator, const Bound& b) {
  const double dmax = std::max(std::fabs(det.lo()), std::fabs(det.hi()));
  for (std::size_t k = 0; k < 3; ++k) {
    const DI& n = numerator[k];
    const double nmin = n.lo() > 0 ? n.lo() : (n.hi() < 0 ? -n.hi() : 0.0);
    if (nmin > 0 && nmin > (std::fabs(b.centre[k]) + b.radius) * dmax * (1 + 1e-12)) return true;
  }
  return false;
}
inline bool far_outside(const Rational&, const V3<Rational>&, const Bound&) { return false; }

// Whether the line a1.x = b1, a2.x = b2 certainly misses the bounding ball. On the
// line F(x) = (a2.x - b2)|a1|² - (a1.x - b1)(a1.a2) vanishes; F is affine with gradient
// G = a2|a1|² - a1(a1.a2), the part of a2 orthogonal to a1, small for nearly parallel
// planes. |F(c)| > |G| r means F has no zero in the ball, so neither has the line.
inline bool line_misses(const V3<DI>& a1, const DI& b1, const V3<DI>& a2, const DI& b2, const Bound& b) {
  const V3<DI> c{DI(b.centre[0]), DI(b.centre[1]), DI(b.centre[2])};
  const DI n11 = dot(a1, a1), n12 = dot(a1, a2);
  const DI F = (dot(a2, c) - b2) * n11 - (dot(a1, c) - b1) * n12;
  const V3<DI> G{a2[0] * n11 - a1[0] * n12, a2[1] * n11 - a1[1] * n12, a2[2] * n11 - a1[2] * n12};
  return (sqr(F) - dot(G, G) * DI(b.radius * b.radius)).lo() > 0 && b.radius >= 0;
}
inline bool line_misses(const V3<Rational>&, const Rational&, const V3<Rational>&, const Rational&, const Bound&) {
  return false;
}

// The side of objective plane i in a combination: bit i of signs set means the active
// value is -(w n.x - w d).
template <class T>
T side(unsigned signs, std::size_t i, const T& x) {
  return (signs >> i) & 1u ? T(-x) : x;
}

template <class T>
Solved<T> solve_linear(const Inputs<T>& in, const std::vector<int>& K, const std::vector<int>& M, const Bound& bound,
                       unsigned signs, int completion = -1) {
  Solved<T> out;
  Small<V3<T>, 6> rows;
  Small<T, 6> rhs;
  const T two = lift<T>(2.0);
  if (!in.planes) {
    const V3<T>& p0 = in.P[static_cast<std::size_t>(K[0])];
    for (std::size_t i = 1; i < K.size(); ++i) {  // bisector planes
      const auto I = static_cast<std::size_t>(K[i]);
      const V3<T> d = sub(in.P[I], p0);
      rows.push_back({two * d[0], two * d[1], two * d[2]});
      rhs.push_back(in.P2[I] - in.P2[static_cast<std::size_t>(K[0])]);
    }
  } else {
    // Equal weighted distances: s_i (w_i n_i.x - w_i d_i) = s_0 (w_0 n_0.x - w_0 d_0).
    const auto I0 = static_cast<std::size_t>(K[0]);
    for (std::size_t i = 1; i < K.size(); ++i) {
      const auto I = static_cast<std::size_t>(K[i]);
      V3<T> row;
      for (std::size_t k = 0; k < 3; ++k) row[k] = side(signs, i, in.N[I][k]) - side(signs, 0, in.N[I0][k]);
      rows.push_back(row);
      rhs.push_back(side(signs, i, in.Nd[I]) - side(signs, 0, in.Nd[I0]));
    }
  }
  for (int j : M) {
    const auto J = static_cast<std::size_t>(j);
    if (!in.ball[J]) {
      rows.push_back(in.C[J]);
      rhs.push_back(in.Cterm[J]);
    } else if (out.quadric < 0) {
      out.quadric = j;
    } else {  // radical plane of two spheres
      const auto Q = static_cast<std::size_t>(out.quadric);
      const V3<T> d = sub(in.C[J], in.C[Q]);
      rows.push_back({two * d[0], two * d[1], two * d[2]});
      rhs.push_back(in.Cterm[J] - in.Cterm[Q]);
    }
  }
  if (K.size() + M.size() < 4) {
    // Stationarity: the gradients are dependent, so x lies in base + the span of the
    // other points' offsets and the constant gradients. Sites: base p0, offsets p_i - p0
    // and ball centres - p0. Weighted planes: constant gradients n_i, base the first
    // active ball's centre (without a ball, only degenerate data is stationary).
    Small<V3<T>, 4> span;
    V3<T> p0;
    if (!in.planes) {
      p0 = in.P[static_cast<std::size_t>(K[0])];
      for (std::size_t i = 1; i < K.size(); ++i) span.push_back(sub(in.P[static_cast<std::size_t>(K[i])], p0));
    } else {
      if (out.quadric < 0) {
        out.kind = Solved<T>::Degenerate;
        return out;
      }
      p0 = in.C[static_cast<std::size_t>(out.quadric)];
      for (int i : K) span.push_back(in.N[static_cast<std::size_t>(i)]);
    }
    for (int j : M) {
      if (in.planes && j == out.quadric) continue;
      span.push_back(in.ball[static_cast<std::size_t>(j)] ? sub(in.C[static_cast<std::size_t>(j)], p0) : in.C[static_cast<std::size_t>(j)]);
    }
    Small<V3<T>, 3> normals;
    const T zero = lift<T>(0.0), one = lift<T>(1.0);
    if (completion >= 0) {
      // On a continuum of KKT points the objective is constant (a connected set of
      // critical points of one active set), so any of its points represents it: replace
      // the span by its nonzero vectors plus coordinate axes, starting at `completion`,
      // up to the span's intended dimension. Each completion is one representative.
      const std::size_t want = span.size();
      Small<V3<T>, 4> full;
      for (const V3<T>& v : span) {
        const bool independent =
            full.empty() ? vector_zero(v) == Sgn::Pos : vector_zero(cross(full[0], v)) == Sgn::Pos;
        if (independent && full.size() < want) full.push_back(v);
      }
      const V3<T> axes[3] = {{one, zero, zero}, {zero, one, zero}, {zero, zero, one}};
      for (int a = 0; a < 3 && full.size() < want; ++a) {
        const V3<T>& e = axes[(completion + a) % 3];
        const bool independent = full.empty() ? true : vector_zero(cross(full[0], e)) == Sgn::Pos;
        if (independent) full.push_back(e);
      }
      span = full;
    }
    if (span.empty()) {
      normals.push_back({one, zero, zero});
      normals.push_back({zero, one, zero});
      normals.push_back({zero, zero, one});
    } else if (span.size() == 1) {
      const Sgn z = vector_zero(span[0]);
      if (z != Sgn::Pos) {
        out.kind = z == Sgn::Zero ? Solved<T>::RankDeficient : Solved<T>::Unknown;
        return out;
      }
      // Two independent normals: cross with the axis of the smallest component's
      // magnitude... any axis whose cross product is certainly nonzero works.
      const V3<T> axes[3] = {{one, zero, zero}, {zero, one, zero}, {zero, zero, one}};
      V3<T> w1{};
      bool found = false;
      for (const V3<T>& e : axes) {
        w1 = cross(span[0], e);
        if (vector_zero(w1) == Sgn::Pos) {
          found = true;
          break;
        }
      }
      if (!found) {
        out.kind = Solved<T>::Unknown;
        return out;
      }
      normals.push_back(w1);
      normals.push_back(cross(span[0], w1));
    } else if (span.size() == 2) {
      const V3<T> w = cross(span[0], span[1]);
      const Sgn z = vector_zero(w);
      if (z != Sgn::Pos) {
        out.kind = z == Sgn::Zero ? Solved<T>::RankDeficient : Solved<T>::Unknown;
        return out;
      }
      normals.push_back(w);
    } else {
      const Sgn z = sgn(dot(span[0], cross(span[1], span[2])));
      if (z == Sgn::Zero || z == Sgn::Unknown) {
        out.kind = z == Sgn::Zero ? Solved<T>::Degenerate : Solved<T>::Unknown;
        return out;
      }
    }
    for (const V3<T>& w : normals) {
      rows.push_back(w);
      rhs.push_back(dot(w, p0));
    }
  }
  // Cramer's rule on three rows (a line adds the direction d with right side 0).
  auto cramer = [&](const V3<T>& a, const V3<T>& b, const V3<T>& c, const T& ra, const T& rb, const T& rc,
                    V3<T>& x) -> Sgn {
    const T det = dot(a, cross(b, c));
    const Sgn s = sgn(det);
    if (s == Sgn::Zero) return s;
    // x = (ra (b x c) + rb (c x a) + rc (a x b)) / det
    const V3<T> bc = cross(b, c), ca = cross(c, a), ab = cross(a, b);
    V3<T> num;
    for (std::size_t k = 0; k < 3; ++k) num[k] = ra * bc[k] + rb * ca[k] + rc * ab[k];
    if (s == Sgn::Unknown) return far_outside(det, num, bound) ? Sgn::Zero : s;
    for (std::size_t k = 0; k < 3; ++k) x[k] = num[k] / det;
    return Sgn::Pos;
  };
  if (out.quadric < 0 && rows.size() == 3) {
    const Sgn s = cramer(rows[0], rows[1], rows[2], rhs[0], rhs[1], rhs[2], out.x0);
    out.kind = s == Sgn::Pos ? Solved<T>::Point : (s == Sgn::Zero ? Solved<T>::Degenerate : Solved<T>::Unknown);
    return out;
  }
  if (out.quadric >= 0 && rows.size() == 2) {
    out.d = cross(rows[0], rows[1]);
    Sgn s = cramer(rows[0], rows[1], out.d, rhs[0], rhs[1], lift<T>(0.0), out.x0);
    // Nearly parallel planes (a lens's radical plane and its slab): the intervals cannot
    // solve, but can show the line far from the region.
    if (s == Sgn::Unknown && line_misses(rows[0], rhs[0], rows[1], rhs[1], bound)) s = Sgn::Zero;
    out.kind = s == Sgn::Pos ? Solved<T>::Line : (s == Sgn::Zero ? Solved<T>::Degenerate : Solved<T>::Unknown);
    return out;
  }
  out.kind = Solved<T>::Degenerate;
  return out;
}

// Exact candidate X + Y sqrt(D).
struct Exact {
  V3<Rational> X, Y;
  Rational D;
};

inline int sign_with_root(const Rational& u, const Rational& v, const Rational& D) {
  const int su = u.sign(), sv = (D == 0) ? 0 : v.sign();
  if (sv == 0) return su;
  if (su == 0) return sv;
  if (su == sv) return su;
  const Rational uu = u * u, vv = v * v * D;
  const int c = uu.compare(vv);
  return c > 0 ? su : (c < 0 ? sv : 0);
}
inline int sign_two_roots(const Rational& A, const Rational& B, const Rational& D1, const Rational& C, const Rational& D2) {
  const int sw = sign_with_root(A, B, D1);
  const int sc = (D2 == 0) ? 0 : C.sign();
  if (sc == 0) return sw;
  if (sw == 0) return sc;
  if (sw == sc) return sw;
  const int c = sign_with_root(A * A + B * B * D1 - C * C * D2, 2 * A * B, D1);
  return c > 0 ? sw : (c < 0 ? sc : 0);
}
inline std::pair<Rational, Rational> quadratic_at(const Exact& c, const Rational& alpha, const V3<Rational>& beta,
                                           const Rational& gamma) {
  return {alpha * (dot(c.X, c.X) + c.D * dot(c.Y, c.Y)) + dot(beta, c.X) + gamma,
          2 * alpha * dot(c.X, c.Y) + dot(beta, c.Y)};
}

inline std::vector<Exact> exact_candidates(const Solved<Rational>& s, const Inputs<Rational>& in) {
  if (s.kind == Solved<Rational>::Point) return {{s.x0, {0, 0, 0}, 0}};
  const auto Q = static_cast<std::size_t>(s.quadric);
  const V3<Rational> w = sub(s.x0, in.C[Q]);
  const Rational A = dot(s.d, s.d), B = 2 * dot(s.d, w);
  // |x0 + s d - c|² = r² with r² = |c|² - Cterm.
  const Rational r2 = dot(in.C[Q], in.C[Q]) - in.Cterm[Q];
  const Rational Cc = dot(w, w) - r2;
  const Rational D = B * B - 4 * A * Cc;
  if (D < 0) return {};
  Exact e;
  for (std::size_t k = 0; k < 3; ++k) {
    e.X[k] = s.x0[k] - s.d[k] * B / (2 * A);
    e.Y[k] = D == 0 ? Rational(0) : s.d[k] / (2 * A);
  }
  e.D = D;
  if (D == 0) return {e};
  Exact f = e;
  for (auto& y : f.Y) y = -y;
  return {e, f};  // s = (-B + sqrt D) / 2A first, as in interval_candidates
}

// Interval candidates, same order as exact_candidates; nullopt when unknown. At most two
// (a line meets a sphere twice), held inline: every combination computes them.
using IntervalCandidates = Small<V3<DI>, 2>;
inline std::optional<IntervalCandidates> interval_candidates(const Solved<DI>& s, const Inputs<DI>& in) {
  IntervalCandidates out;
  if (s.kind == Solved<DI>::Point) {
    out.push_back(s.x0);
    return out;
  }
  const auto Q = static_cast<std::size_t>(s.quadric);
  const V3<DI> w = sub(s.x0, in.C[Q]);
  const DI r2 = dot(in.C[Q], in.C[Q]) - in.Cterm[Q];
  const DI A = dot(s.d, s.d), B = DI(2.0) * dot(s.d, w), Cc = dot(w, w) - r2;
  const DI D = B * B - DI(4.0) * A * Cc;
  const Sgn sd = sgn(D), sa = sgn(A);
  if (sa != Sgn::Pos) return std::nullopt;
  if (sd == Sgn::Neg) return out;
  if (sd != Sgn::Pos) return std::nullopt;
  const DI root = sqrt(D), den = DI(2.0) * A;
  for (const DI& sroot : {root, -root}) {
    const DI t = (-B + sroot) / den;
    out.push_back({s.x0[0] + t * s.d[0], s.x0[1] + t * s.d[1], s.x0[2] + t * s.d[2]});
  }
  return out;
}

// Whether the formula confines x to a ball: the first Inside(ball) under a chain of Ands.
inline int bounding_ball(const Problem& p, int node) {
  if (node < 0) return -1;
  const Formula& f = p.nodes()[static_cast<std::size_t>(node)];
  if (f.op == Formula::Op::Inside)
    return p.primitives()[static_cast<std::size_t>(f.primitive)].kind == Primitive::Kind::Ball ? f.primitive : -1;
  if (f.op == Formula::Op::And)
    for (int c : f.children)
      if (const int b = bounding_ball(p, c); b >= 0) return b;
  return -1;
}

// --- Active sets with a spindle-torus surface -------------------------------------------
// The torus is quartic and the stationarity conditions raise the systems' degree to 20:
// no closed form in Q(sqrt D) here. Each such active set instead becomes a square system
// F(x) = 0 of three polynomial equations whose solutions contain its KKT points, solved
// by interval Newton (Krawczyk) with bisection inside a search box. A box the Krawczyk
// operator maps into its own interior holds exactly one solution, which the iteration
// then encloses to a few ulps; a box on which F excludes 0, or which the operator maps
// beside itself, holds none. A box that shrinks to `tiny` undecided -- a singular
// solution: a tangency, a continuum of KKT points -- leaves the active set unresolved:
// branch and bound splits its leaf, and where that ends, the box bounds the answer,
// which is then approximate. Everything is evaluated in double intervals over
// the inputs' own enclosures, so an enclosure holds the solution for the exact inputs.

// Value, gradient and the gradient's derivatives of one function over an interval box.
struct Jet {
  DI f;
  V3<DI> g;
  std::array<V3<DI>, 3> h;  // h[l] = d(gradient) / dx_l
};

inline V3<DI> scaled(const DI& a, const V3<DI>& v) { return {a * v[0], a * v[1], a * v[2]}; }
inline V3<DI> add(const V3<DI>& a, const V3<DI>& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
inline DI det3(const V3<DI>& a, const V3<DI>& b, const V3<DI>& c) { return dot(a, cross(b, c)); }
inline V3<DI> axis_vector(std::size_t l, double v = 1.0) {
  V3<DI> e{DI(0.0), DI(0.0), DI(0.0)};
  e[l] = DI(v);
  return e;
}

// g of primitive j over X (ball |x - c|² - r², halfspace n.x - d, torus G of problem.hpp).
inline Jet surface_jet(const Inputs<DI>& in, std::size_t j, const V3<DI>& X) {
  Jet J;
  if (in.torus[j]) {
    // G = W E² - 4 S2 (W |d|² - (d.w)²), E = |d|² - W/4, d = x - m, W = |w|².
    const V3<DI> d = sub(X, in.TM[j]);
    const V3<DI>& w = in.TW[j];
    const DI W = in.TWW[j], S2 = in.TS2[j];
    const DI dd = dot(d, d), dw = dot(d, w);
    const DI E = dd - DI(0.25) * W;
    J.f = W * sqr(E) - DI(4.0) * S2 * (W * dd - sqr(dw));
    const DI a = DI(4.0) * W * E - DI(8.0) * S2 * W, b = DI(8.0) * S2 * dw;
    J.g = {a * d[0] + b * w[0], a * d[1] + b * w[1], a * d[2] + b * w[2]};
    const DI w8 = DI(8.0) * W, s8 = DI(8.0) * S2;
    for (std::size_t l = 0; l < 3; ++l)
      for (std::size_t k = 0; k < 3; ++k) J.h[l][k] = w8 * d[k] * d[l] + s8 * w[k] * w[l] + (k == l ? a : DI(0.0));
    return J;
  }
  if (in.ball[j]) {
    const V3<DI> d = sub(X, in.C[j]);
    J.f = dot(d, d) - (dot(in.C[j], in.C[j]) - in.Cterm[j]);
    J.g = scaled(DI(2.0), d);
    for (std::size_t l = 0; l < 3; ++l) J.h[l] = axis_vector(l, 2.0);
    return J;
  }
  J.f = dot(in.C[j], X) - in.Cterm[j];
  J.g = in.C[j];
  for (std::size_t l = 0; l < 3; ++l) J.h[l] = {DI(0.0), DI(0.0), DI(0.0)};
  return J;
}

// The system of active set (K, M) -- M holding a torus -- at X: F and its Jacobian's rows.
// k + m = 4: the k - 1 equal objective values and the m surfaces. k + m = 3: the same
// and the stationarity condition det[v_1, v_2, v_3] = 0 of the objective directions
// (x - p_i, or the plane normals) and the surface gradients. k = 1, m = 1: the torus,
// and, for a site p, the plane through the axis and p (a surface of revolution's
// normals lie in its meridian planes) with (x - p) x grad G having no component along
// that plane's normal; for a plane objective, grad G orthogonal to two directions
// orthogonal to its normal. False when there is no such system.
inline bool torus_equations(const Inputs<DI>& in, const std::vector<int>& K, const std::vector<int>& M, unsigned signs,
                            const V3<DI>& X, std::array<DI, 3>& F, std::array<V3<DI>, 3>& J) {
  std::size_t n = 0;
  auto push = [&](const DI& f, const V3<DI>& g) {
    if (n < 3) F[n] = f, J[n] = g;
    ++n;
  };
  const auto I0 = static_cast<std::size_t>(K[0]);
  for (std::size_t i = 1; i < K.size(); ++i) {
    const auto I = static_cast<std::size_t>(K[i]);
    if (!in.planes) {
      // |x - p_i|² - |x - p_0|² = 2 (p_0 - p_i).x + |p_i|² - |p_0|²
      const V3<DI> g = scaled(DI(2.0), sub(in.P[I0], in.P[I]));
      push(dot(g, X) + in.P2[I] - in.P2[I0], g);
    } else {
      V3<DI> g;
      for (std::size_t k = 0; k < 3; ++k) g[k] = side(signs, i, in.N[I][k]) - side(signs, 0, in.N[I0][k]);
      push(dot(g, X) - (side(signs, i, in.Nd[I]) - side(signs, 0, in.Nd[I0])), g);
    }
  }
  Small<Jet, 3> surf;
  int torus = -1;
  for (int j : M) {
    if (surf.size() == 3) return false;
    if (in.torus[static_cast<std::size_t>(j)]) torus = static_cast<int>(surf.size());
    surf.push_back(surface_jet(in, static_cast<std::size_t>(j), X));
  }
  if (torus < 0) return false;
  for (const Jet& s : surf) push(s.f, s.g);
  const std::size_t km = K.size() + M.size();
  if (km == 4) return n == 3;
  // Sites on the axis see the torus symmetrically about it: with nothing else active,
  // the critical points form circles about the axis, of which one meridian plane holds
  // representatives (as for one site below).
  auto on_axis = [&](std::size_t i) {
    const std::size_t t = static_cast<std::size_t>(M[static_cast<std::size_t>(torus)]);
    const V3<DI> c = cross(in.TW[t], sub(in.P[i], in.TM[t]));
    return c[0].contains(0.0) && c[1].contains(0.0) && c[2].contains(0.0);
  };
  auto representative_normal = [&]() {  // of one meridian plane
    const V3<DI>& w = in.TW[static_cast<std::size_t>(M[static_cast<std::size_t>(torus)])];
    std::size_t k = 0;
    for (std::size_t q = 1; q < 3; ++q)
      if (std::fabs(w[q].lo() + w[q].hi()) < std::fabs(w[k].lo() + w[k].hi())) k = q;
    return cross(w, axis_vector(k));
  };
  if (km == 3 && !in.planes && K.size() == 2 && M.size() == 1 && on_axis(I0) && on_axis(static_cast<std::size_t>(K[1]))) {
    const V3<DI> normal = representative_normal();
    push(dot(normal, sub(X, in.TM[static_cast<std::size_t>(M[0])])), normal);
    return n == 3;
  }
  if (km == 3) {
    Small<V3<DI>, 3> v;
    Small<std::array<V3<DI>, 3>, 3> dv;
    for (int i : K) {
      const auto I = static_cast<std::size_t>(i);
      if (in.planes) {
        v.push_back(in.N[I]);
        dv.push_back({V3<DI>{DI(0.0), DI(0.0), DI(0.0)}, V3<DI>{DI(0.0), DI(0.0), DI(0.0)}, V3<DI>{DI(0.0), DI(0.0), DI(0.0)}});
      } else {
        v.push_back(sub(X, in.P[I]));
        dv.push_back({axis_vector(0), axis_vector(1), axis_vector(2)});
      }
    }
    for (const Jet& s : surf) {
      v.push_back(s.g);
      dv.push_back(s.h);
    }
    V3<DI> g;
    for (std::size_t l = 0; l < 3; ++l)
      g[l] = det3(dv[0][l], v[1], v[2]) + det3(v[0], dv[1][l], v[2]) + det3(v[0], v[1], dv[2][l]);
    push(det3(v[0], v[1], v[2]), g);
    return n == 3;
  }
  if (km != 2) return false;
  const Jet& T = surf[0];
  if (in.planes) {
    const V3<DI>& N = in.N[I0];
    std::size_t k = 0;  // the axis least aligned with N
    for (std::size_t q = 1; q < 3; ++q)
      if (std::fabs(N[q].lo() + N[q].hi()) < std::fabs(N[k].lo() + N[k].hi())) k = q;
    const V3<DI> u1 = cross(N, axis_vector(k)), u2 = cross(N, u1);
    for (const V3<DI>& u : {u1, u2}) push(dot(T.g, u), {dot(T.h[0], u), dot(T.h[1], u), dot(T.h[2], u)});
    return n == 3;
  }
  const auto t = static_cast<std::size_t>(M[0]);
  const V3<DI>& p = in.P[I0];
  // The meridian plane through p; p on the axis: the critical points form circles
  // about it, and one meridian plane's are their representatives (a circle's value is
  // the same everywhere on it, and where only an arc is feasible its ends are solutions
  // with one more surface).
  const V3<DI> normal = on_axis(I0) ? representative_normal() : cross(in.TW[t], sub(p, in.TM[t]));
  push(dot(normal, sub(X, in.TM[t])), normal);
  const V3<DI> xp = sub(X, p);
  V3<DI> g;
  for (std::size_t l = 0; l < 3; ++l) g[l] = det3(axis_vector(l), T.g, normal) + det3(xp, T.h[l], normal);
  push(det3(xp, T.g, normal), g);
  return n == 3;
}

inline double midpoint(const DI& x) { return 0.5 * x.lo() + 0.5 * x.hi(); }
inline double width(const DI& x) { return x.hi() - x.lo(); }
inline double max_width(const V3<DI>& x) { return std::max({width(x[0]), width(x[1]), width(x[2])}); }
inline bool boxes_overlap(const V3<DI>& a, const V3<DI>& b) {
  for (std::size_t k = 0; k < 3; ++k)
    if (a[k].hi() < b[k].lo() || b[k].hi() < a[k].lo()) return false;
  return true;
}

// The inverse of a 3x3 double matrix (rows); false when it is singular or not finite.
inline bool invert3(const std::array<std::array<double, 3>, 3>& a, std::array<std::array<double, 3>, 3>& inv) {
  const double c00 = a[1][1] * a[2][2] - a[1][2] * a[2][1], c01 = a[1][2] * a[2][0] - a[1][0] * a[2][2],
               c02 = a[1][0] * a[2][1] - a[1][1] * a[2][0];
  const double det = a[0][0] * c00 + a[0][1] * c01 + a[0][2] * c02;
  if (!(std::fabs(det) > 0) || !std::isfinite(det)) return false;
  const double r = 1.0 / det;
  inv[0] = {c00 * r, (a[0][2] * a[2][1] - a[0][1] * a[2][2]) * r, (a[0][1] * a[1][2] - a[0][2] * a[1][1]) * r};
  inv[1] = {c01 * r, (a[0][0] * a[2][2] - a[0][2] * a[2][0]) * r, (a[0][2] * a[1][0] - a[0][0] * a[1][2]) * r};
  inv[2] = {c02 * r, (a[0][1] * a[2][0] - a[0][0] * a[2][1]) * r, (a[0][0] * a[1][1] - a[0][1] * a[1][0]) * r};
  for (const auto& row : inv)
    for (double v : row)
      if (!std::isfinite(v)) return false;
  return true;
}

struct TorusRoots {
  std::vector<V3<DI>> roots;  // disjoint enclosures, one solution each
  bool unresolved = false;
  bool excused = false;  // boxes near a singular point were dropped (krawczyk_roots)
  std::uint64_t boxes = 0;
};

// The cube of half-width h around the point enclosure c.
inline V3<DI> cube_around(const V3<DI>& c, double h) {
  return {DI(c[0].lo() - h, c[0].hi() + h), DI(c[1].lo() - h, c[1].hi() + h), DI(c[2].lo() - h, c[2].hi() + h)};
}
inline bool box_within(const V3<DI>& x, const V3<DI>& b) {
  for (std::size_t k = 0; k < 3; ++k)
    if (x[k].lo() < b[k].lo() || x[k].hi() > b[k].hi()) return false;
  return true;
}

// Every solution of sys in box (see above). sys(X, F, J) evaluates the system over X
// and returns false when there is none. At most budget boxes are examined.
// Boxes inside the cube of half-width `excuse` around one of the singular points (the
// torus's tips, where its gradient vanishes and no Newton method converges: boxes pile
// up along the surface's two sheets meeting there) are dropped, and excused set: the
// caller bounds what those cubes may hold.
template <class Sys>
TorusRoots krawczyk_roots(Sys&& sys, const V3<DI>& box, double tiny, std::uint64_t budget,
                          const std::array<V3<DI>, 2>& singular, double excuse) {
  TorusRoots out;
  std::array<DI, 3> F, Fm;
  std::array<V3<DI>, 3> J, Jm;
  // The Krawczyk operator over X: m - Y F(m) + (I - Y J(X)) (X - m), Y ~ J(m)^-1.
  auto krawczyk = [&](const V3<DI>& X, V3<DI>& K) {
    if (!sys(X, F, J)) return false;
    V3<DI> m;
    for (std::size_t k = 0; k < 3; ++k) m[k] = DI(midpoint(X[k]));
    if (!sys(m, Fm, Jm)) return false;
    std::array<std::array<double, 3>, 3> A, Y;
    for (std::size_t r = 0; r < 3; ++r)
      for (std::size_t c = 0; c < 3; ++c) A[r][c] = midpoint(Jm[r][c]);
    if (!invert3(A, Y)) return false;
    for (std::size_t k = 0; k < 3; ++k) {
      DI acc = m[k];
      for (std::size_t r = 0; r < 3; ++r) acc = acc - DI(Y[k][r]) * Fm[r];
      for (std::size_t l = 0; l < 3; ++l) {
        DI c(k == l ? 1.0 : 0.0);
        for (std::size_t r = 0; r < 3; ++r) c = c - DI(Y[k][r]) * J[r][l];
        acc = acc + c * (X[l] - m[l]);
      }
      K[k] = acc;
    }
    return true;
  };
  auto strictly_inside = [](const V3<DI>& K, const V3<DI>& X) {
    for (std::size_t k = 0; k < 3; ++k)
      if (!(K[k].lo() > X[k].lo() && K[k].hi() < X[k].hi())) return false;
    return true;
  };
  // A certified box: tighten it (each step's image holds the solution) and keep it.
  auto record = [&](V3<DI> R) {
    for (int it = 0; it < 12; ++it) {
      V3<DI> K;
      if (!krawczyk(R, K)) break;
      V3<DI> next;
      for (std::size_t k = 0; k < 3; ++k) next[k] = DI(std::max(R[k].lo(), K[k].lo()), std::min(R[k].hi(), K[k].hi()));
      if (!(max_width(next) < 0.5 * max_width(R))) {
        R = next;
        break;
      }
      R = next;
    }
    for (const V3<DI>& q : out.roots)
      if (boxes_overlap(q, R)) return;  // unique in either box: the same solution
    out.roots.push_back(R);
  };
  std::vector<V3<DI>> stack{box};
  const double inflate_below = 1e-3 * max_width(box);
  const std::array<V3<DI>, 2> near = {cube_around(singular[0], excuse), cube_around(singular[1], excuse)};
  while (!stack.empty()) {
    V3<DI> X = stack.back();
    stack.pop_back();
    if (box_within(X, near[0]) || box_within(X, near[1])) {
      out.excused = true;
      continue;
    }
    if (++out.boxes > budget) {
      out.unresolved = true;
      break;
    }
    if (!sys(X, F, J)) {
      out.unresolved = true;
      break;
    }
    bool excluded = false;
    for (const DI& f : F) excluded |= f.lo() > 0 || f.hi() < 0;
    if (excluded) continue;
    V3<DI> K;
    const double w0 = max_width(X);
    if (krawczyk(X, K)) {
      if (strictly_inside(K, X)) {
        record(K);
        continue;
      }
      bool disjoint = false;
      for (std::size_t k = 0; k < 3; ++k) disjoint |= K[k].lo() > X[k].hi() || K[k].hi() < X[k].lo();
      if (disjoint) continue;
      for (std::size_t k = 0; k < 3; ++k) X[k] = DI(std::max(X[k].lo(), K[k].lo()), std::min(X[k].hi(), K[k].hi()));
      if (w0 < inflate_below) {
        // A solution near the box's faces is never strictly inside: try a box around it.
        V3<DI> Z, KZ;
        for (std::size_t k = 0; k < 3; ++k) {
          const double pad = 0.1 * width(X[k]) + tiny;
          Z[k] = DI(X[k].lo() - pad, X[k].hi() + pad);
        }
        if (krawczyk(Z, KZ) && strictly_inside(KZ, Z)) {
          record(KZ);  // Z, which contains X, holds exactly this solution
          continue;
        }
      }
    }
    const double w = max_width(X);
    if (w < tiny) {
      out.unresolved = true;
      continue;
    }
    if (w < 0.7 * w0) {
      stack.push_back(X);
      continue;
    }
    std::size_t axis = 0;
    for (std::size_t k = 1; k < 3; ++k)
      if (width(X[k]) > width(X[axis])) axis = k;
    // Off the middle, so that symmetric instances' solutions do not sit on the cut.
    const double cut = X[axis].lo() + 0.4993 * width(X[axis]);
    V3<DI> lower = X, upper = X;
    lower[axis] = DI(X[axis].lo(), cut);
    upper[axis] = DI(cut, X[axis].hi());
    stack.push_back(lower);
    stack.push_back(upper);
  }
  return out;
}

class Enumerator {
 public:
  Enumerator(const Problem& p, const SolverOptions& o, int bounding)
      : pr_(p), opt_(o), din_(std::move(spare_inputs())) {
    shifted_inputs(din_, p, p.primitives()[static_cast<std::size_t>(bounding)].v);
    const Primitive& b = p.primitives()[static_cast<std::size_t>(bounding)];
    bound_ = {b.v, b.s};
    origin_ = b.v;
    local_bound_ = {{0, 0, 0}, b.s};
  }
  Enumerator(const Enumerator&) = delete;
  Enumerator& operator=(const Enumerator&) = delete;
  ~Enumerator() {
    if (din_.C.capacity() <= 4096 && din_.P.capacity() <= 4096) spare_inputs() = std::move(din_);
  }

  // One active set; for weighted planes, once per choice of the sides of the active planes.
  void consider(const std::vector<int>& K, const std::vector<int>& M) {
    const unsigned sides = din_.planes ? 1u << K.size() : 1u;
    for (unsigned signs = 0; signs < sides; ++signs) consider(K, M, signs);
  }

  SolverResult finish() {
    SolverResult r = finish_candidates();
    // The small cubes about the torus tips the searches skipped: harmless when they
    // cannot beat the answer (a tip is a candidate itself, so only a near tie is lost),
    // otherwise they widen it.
    if (excused_ub_ > -INFINITY && r.status == SolverResult::Status::Optimal) {
      const double hi = din_.planes ? excused_ub_ : std::sqrt(excused_ub_);
      if (hi > r.value_hi) {
        r.value_hi = next_up(hi);
        r.approximate = true;
      }
    }
    return r;
  }

  SolverResult finish_candidates() {
    SolverResult r;
    r.stats = stats;
    if (!best_.found) return r;
    r.status = SolverResult::Status::Optimal;
    r.active_sites = best_.K;
    r.active_primitives = best_.M;
    r.tie = best_.tie;
    // An optimum the double intervals decided is answered from them when they are tight
    // (a few ulps): rebuilding it exactly would cost more than the whole solve.
    // (An exact optimum already built -- for an exact comparison -- costs nothing more.)
    if (!opt_.tight_answer && !best_.exact && finish_from_intervals(r)) return r;
    if (best_.torus) {
      // No exact form to rebuild: the enclosure answers (and when it is too wide to
      // round from, its midpoint, flagged).
      if (finish_from_intervals(r)) return r;
      const V3<DI> x = to_world(*best_.point);
      for (std::size_t k = 0; k < 3; ++k) r.point[k] = midpoint(x[k]);
      const DI value = din_.planes ? best_.score : sqrt(best_.score);
      r.value_lo = value.lo();
      r.value_hi = value.hi();
      r.approximate = true;
      return r;
    }
    const Exact& e = best_exact();
    r.exact_answer = true;
    const MpfrInterval sd = sqrt(MpfrInterval(e.D, 256));
    for (std::size_t k = 0; k < 3; ++k) {
      const MpfrInterval v = MpfrInterval(e.X[k], 256) + MpfrInterval(e.Y[k], 256) * sd;
      r.point[k] = 0.5 * v.lo_double() + 0.5 * v.hi_double();
    }
    r.point = feasible_rounding(r.point, best_.M);
    const auto [su, sv] = score_exact(e, best_.K, best_.signs);
    const MpfrInterval score = MpfrInterval(su, 256) + MpfrInterval(sv, 256) * sd;
    const MpfrInterval value = din_.planes ? score : sqrt(score);  // sites score t², planes t
    r.value_lo = value.lo_double();
    r.value_hi = value.hi_double();
    return r;
  }

  mutable SolverStats stats;  // const queries count their precision use too

  // Whether an active set with a torus surface was left unresolved since the last call
  // (torus_combination), and the flag cleared.
  bool take_torus_unresolved() {
    const bool u = torus_unresolved_;
    torus_unresolved_ = false;
    return u;
  }

  // A certain lower bound on the optimal score so far (t² for sites, t for planes), or
  // -infinity before any feasible candidate.
  double incumbent() const { return best_.found ? best_.score.lo() : -INFINITY; }
  // A certain lower bound on the optimal score from elsewhere (branch and bound's
  // feasible box centres): candidates certainly below it are neither the optimum nor a
  // tie, and are dropped before any decision -- notably a lone site's own position
  // (score 0), which often lies exactly on a constraint sphere and would escalate.
  void raise_floor(double score) { floor_ = std::max(floor_, score); }

  // Branch and bound's current leaf box. A candidate certainly inside it needs only the
  // box's own sites for minimality (the others are certainly farther anywhere in it) and
  // only the surfaces of its undecided conjuncts for feasibility (every other conjunct
  // certainly holds on it); candidates outside it are checked against everything.
  struct LocalBox {
    double lo[3], hi[3];
    const std::vector<int>* sites;      // the sites that can be nearest in the box
    const std::vector<int>* surfaces;   // the undecided conjuncts' surfaces crossing it
    const int* signs;                   // every primitive's sign on the box (0: crossing)
    const std::vector<int>* conjuncts;  // formula nodes of the undecided conjuncts
  };
  void set_local(const LocalBox* box) { local_ = box; }
  // The problem's inputs in double intervals, in the frame centred at origin()
  // (shifted_inputs; shared with branch and bound's box bounds).
  const Inputs<DI>& inputs() const { return din_; }
  const Vec3& origin() const { return origin_; }
  // A world point (or box corner) in the inputs' frame, enclosed.
  V3<DI> to_local(const V3<DI>& x) const {
    return {x[0] - DI(origin_[0]), x[1] - DI(origin_[1]), x[2] - DI(origin_[2])};
  }
  V3<DI> to_world(const V3<DI>& x) const {
    return {x[0] + DI(origin_[0]), x[1] + DI(origin_[1]), x[2] + DI(origin_[2])};
  }

 private:
  void consider(const std::vector<int>& K, const std::vector<int>& M, unsigned signs) {
    ++stats.combinations;
    // Parallel halfspace surfaces (a slab's two sides) never meet in one point: exact on
    // the doubles, and cheaper than letting the intervals fail on it.
    for (std::size_t a = 0; a < M.size(); ++a)
      for (std::size_t b = 0; b < a; ++b)
        if (parallel_planes(M[a], M[b])) {
          ++stats.degenerate;
          ++stats.decided_in_double;
          return;
        }
    for (int j : M)
      if (din_.torus[static_cast<std::size_t>(j)]) {
        torus_combination(K, M, signs);
        return;
      }
    if (!opt_.exact_only && try_intervals(K, M, signs)) {
      ++stats.decided_in_double;
      return;
    }
    ++stats.escalated;
    exact_combination(K, M, signs);
  }

  // The answer from the best combination's interval candidate, when every coordinate's
  // enclosure is at most kAnswerWidth times the scale of the region's bounding ball
  // (radius plus its centre's largest coordinate; typically 1e-16..1e-13 of it: the
  // enclosure of a line's sphere intersection passes through a square root, and
  // near-parallel planes amplify); false (answer exactly) otherwise.
  static constexpr double kAnswerWidth = 1e-11;
  bool finish_from_intervals(SolverResult& r) const {
    if (!best_.point) return false;
    const V3<DI> x = to_world(*best_.point);
    const double scale =
        bound_.radius + std::max({std::fabs(bound_.centre[0]), std::fabs(bound_.centre[1]), std::fabs(bound_.centre[2])});
    for (std::size_t k = 0; k < 3; ++k) {
      if (!(x[k].hi() - x[k].lo() <= kAnswerWidth * scale)) return false;
      r.point[k] = 0.5 * x[k].lo() + 0.5 * x[k].hi();
    }
    r.point = feasible_rounding(r.point, best_.M);
    const DI value = din_.planes ? best_.score : sqrt(best_.score);  // sites score t², planes t
    r.value_lo = value.lo();
    r.value_hi = value.hi();
    return true;
  }

  bool parallel_planes(int a, int b) const {
    const Primitive& p = pr_.primitives()[static_cast<std::size_t>(a)];
    const Primitive& q = pr_.primitives()[static_cast<std::size_t>(b)];
    if (p.kind != Primitive::Kind::Halfspace || q.kind != Primitive::Kind::Halfspace) return false;
    const bool same = p.v == q.v;
    const bool opposite = p.v[0] == -q.v[0] && p.v[1] == -q.v[1] && p.v[2] == -q.v[2];
    return same || opposite;
  }

  // The score maximised: t² = |x - p_0|² for sites, t = s_0 (w_0 n_0.x - w_0 d_0) for planes.
  DI score_interval(const V3<DI>& x, const std::vector<int>& K, unsigned signs) const {
    const auto I = static_cast<std::size_t>(K[0]);
    if (din_.planes) return side(signs, 0, dot(din_.N[I], x) - din_.Nd[I]);
    return dot(sub(x, din_.P[I]), sub(x, din_.P[I]));
  }
  std::pair<Rational, Rational> score_exact(const Exact& x, const std::vector<int>& K, unsigned signs) const {
    const auto I = static_cast<std::size_t>(K[0]);
    const Inputs<Rational>& q = qobj(I);
    if (q.planes) {
      const Rational s = side(signs, 0, Rational(1));
      return quadratic_at(x, 0, {s * q.N[I][0], s * q.N[I][1], s * q.N[I][2]}, -s * q.Nd[I]);
    }
    const V3<Rational>& p0 = q.P[I];
    return quadratic_at(x, 1, {-2 * p0[0], -2 * p0[1], -2 * p0[2]}, q.P2[I]);
  }

  // Whether the active functions are the minimum at x (score = their common value).
  Sgn minimal_interval(const V3<DI>& x, const std::vector<int>& K, const DI& score) const {
    auto in_K = [&](std::size_t i) { return std::find(K.begin(), K.end(), static_cast<int>(i)) != K.end(); };
    if (!din_.planes) {
      // Most sites are decided by the range of |x - p|² from the endpoints in plain
      // doubles (three rounded squares of rounded differences, summed: relative error
      // below 6u, covered by the margin), the interval arithmetic only for the rest
      // (each candidate outside a leaf box is checked against every site).
      constexpr double kRel = 4e-15, kAbs = 1e-300;
      for (std::size_t i = 0; i < din_.P.size(); ++i) {
        if (in_K(i)) continue;
        double lo2 = 0, hi2 = 0;
        for (std::size_t k = 0; k < 3; ++k) {
          // The difference's range; a rounded difference keeps its exact sign.
          const double a = x[k].lo() - din_.P[i][k].hi(), b = x[k].hi() - din_.P[i][k].lo();
          const double a2 = a * a, b2 = b * b;
          hi2 += std::max(a2, b2);
          lo2 += a > 0 ? a2 : (b < 0 ? b2 : 0.0);
        }
        if (hi2 * (1 + kRel) + kAbs < score.lo()) return Sgn::Neg;
        if (lo2 * (1 - kRel) - kAbs > score.hi()) continue;
        const Sgn sg = sgn(dot(sub(x, din_.P[i]), sub(x, din_.P[i])) - score);
        if (sg != Sgn::Pos) return sg == Sgn::Neg ? Sgn::Neg : Sgn::Unknown;
      }
      return Sgn::Pos;
    }
    const Sgn st = sgn(score);  // the chosen sides must be the actual ones
    if (st != Sgn::Pos) return st == Sgn::Neg ? Sgn::Neg : Sgn::Unknown;
    for (std::size_t j = 0; j < din_.N.size(); ++j) {
      if (in_K(j)) continue;
      const DI a = dot(din_.N[j], x) - din_.Nd[j];  // w_j |a| >= t iff a - t >= 0 or -a - t >= 0
      const Sgn up = sgn(a - score), down = sgn(-a - score);
      if (up == Sgn::Pos || down == Sgn::Pos) continue;
      if (up == Sgn::Neg && down == Sgn::Neg) return Sgn::Neg;
      return Sgn::Unknown;
    }
    return Sgn::Pos;
  }
  // The sign of primitive j's g over the double-interval point x (Unknown when the
  // intervals cannot tell).
  Sgn interval_sign(std::size_t j, const V3<DI>& x) const {
    if (din_.torus[j]) return torus_sign(din_, j, x);
    if (din_.ball[j]) return sgn(dot(sub(x, din_.C[j]), sub(x, din_.C[j])) - (dot(din_.C[j], din_.C[j]) - din_.Cterm[j]));
    return sgn(dot(din_.C[j], x) - din_.Cterm[j]);
  }
  // The sign of primitive j's g over the world box [lo, hi] (a point when lo == hi), in
  // plain doubles with relative margins (Unknown when they cannot tell): a ball by the
  // range of |x - c|² (three rounded squares of rounded differences, whose signs are
  // exact: relative error below 6u) against r² (one rounding), a halfspace by
  // halfspace_box_sign, a torus by intervals.
  // A few times cheaper than interval_sign's outward rounding of every operation; the
  // answer's rounding asks it for every primitive.
  Sgn box_sign(std::size_t j, const double* lo, const double* hi) const {
    if (din_.torus[j]) {
      const V3<DI> x = to_local({DI(lo[0], hi[0]), DI(lo[1], hi[1]), DI(lo[2], hi[2])});
      return interval_sign(j, x);
    }
    constexpr double kRel = 1e-15, kAbs = 1e-300;  // kRel > 8u
    const Primitive& q = pr_.primitives()[j];
    if (q.kind == Primitive::Kind::Ball) {
      double mn = 0, mx = 0;
      for (int k = 0; k < 3; ++k) {
        const double a = lo[k] - q.v[k], b = hi[k] - q.v[k];
        const double a2 = a * a, b2 = b * b;
        mx += std::max(a2, b2);
        mn += a > 0 ? a2 : (b < 0 ? b2 : 0.0);
      }
      const double r2 = q.s * q.s;
      if (mn * (1 - kRel) - kAbs > r2 * (1 + kRel) + kAbs) return Sgn::Pos;
      if (mx * (1 + kRel) + kAbs < r2 * (1 - kRel) - kAbs) return Sgn::Neg;
      return Sgn::Unknown;
    }
    const int side = halfspace_box_sign(q.v.data(), q.s, std::fabs(q.s), lo, hi);
    return side > 0 ? Sgn::Pos : (side < 0 ? Sgn::Neg : Sgn::Unknown);
  }
  // Whether the double point x lies in closure(S): intervals first, exact for the
  // primitives they cannot decide.
  bool feasible_point(const Vec3& x) const {
    const V3<DI> xi = to_local({DI(x[0]), DI(x[1]), DI(x[2])});
    return holds_memo([&](int j) {
      const Sgn s = interval_sign(static_cast<std::size_t>(j), xi);
      return (s == Sgn::Pos || s == Sgn::Neg) ? as_int(s) : pr_.primitive_sign(j, x);
    });
  }
  // Problem::holds with each primitive's sign computed at most once.
  template <class F>
  bool holds_memo(F&& compute) const {
    memo_.assign(din_.C.size(), 2);
    return pr_.holds([&](int j) {
      signed char& m = memo_[static_cast<std::size_t>(j)];
      if (m == 2) m = static_cast<signed char>(compute(j));
      return static_cast<int>(m);
    });
  }
  // Every primitive's exact sign at the double point x, 0 for those listed in on.
  std::vector<int> point_signs(const Vec3& x, const std::vector<int>& on) const {
    const V3<DI> xi = to_local({DI(x[0]), DI(x[1]), DI(x[2])});
    std::vector<int> sg(din_.C.size());
    for (std::size_t j = 0; j < din_.C.size(); ++j) {
      if (std::find(on.begin(), on.end(), static_cast<int>(j)) != on.end()) continue;
      const Sgn s = interval_sign(j, xi);
      sg[j] = (s == Sgn::Pos || s == Sgn::Neg) ? as_int(s) : pr_.primitive_sign(static_cast<int>(j), x);
    }
    return sg;
  }
  // The optimum rounded to doubles may fall just outside the region (it usually lies on
  // its active surfaces M): first a walk off those surfaces to their feasible sides,
  // 1, 2, 4, ... 4096 ulps per coordinate (the interval answer may sit that far from the
  // exact optimum), then the 26 neighbouring double points; the rounded point itself
  // when none is feasible.
  Vec3 feasible_rounding(const Vec3& x, const std::vector<int>& M) const {
    // Every point tried lies within 4096 ulps (of x's largest coordinate) of x, plus
    // two: the primitives the intervals decide on that box are decided once, and the
    // formula's verdict is memoised by the pattern of the other signs (the active
    // surfaces' as a rule), so it is walked once per pattern met, not once per point
    // and once per side of every active surface.
    const std::size_t np = din_.C.size();
    double reach = 0;
    for (std::size_t k = 0; k < 3; ++k) reach = std::max(reach, next_up(std::fabs(x[k])) - std::fabs(x[k]));
    reach *= 4096;
    double hull_lo[3], hull_hi[3];
    for (std::size_t k = 0; k < 3; ++k) hull_lo[k] = next_down(next_down(x[k] - reach)), hull_hi[k] = next_up(next_up(x[k] + reach));
    std::vector<signed char>& sg = known_;
    sg.assign(np, 0);
    constexpr int kFree = 7;
    int free[kFree], n_free = 0;
    bool fits = true;
    for (std::size_t j = 0; j < np && fits; ++j) {
      const bool active = std::find(M.begin(), M.end(), static_cast<int>(j)) != M.end();
      if (!active) {
        const Sgn s = box_sign(j, hull_lo, hull_hi);
        if (s == Sgn::Pos || s == Sgn::Neg) {
          sg[j] = static_cast<signed char>(as_int(s));
          continue;
        }
      }
      if (n_free == kFree) fits = false;
      else free[n_free++] = static_cast<int>(j);
    }
    // Only the conjuncts (the root's children when it is an And) that test a free
    // primitive depend on the pattern; the others hold or fail with the known signs.
    std::vector<int>& relevant = relevant_;
    std::vector<int>& signs = pattern_signs_;
    std::vector<int>& zeros = pattern_zeros_;
    relevant.clear();
    bool rest_hold = true;
    if (fits && pr_.root() >= 0) {
      signs.assign(sg.begin(), sg.end());
      const auto& nodes = pr_.nodes();
      const Formula& root = nodes[static_cast<std::size_t>(pr_.root())];
      const bool conjunction = root.op == Formula::Op::And;
      const std::size_t count = conjunction ? root.children.size() : 1;
      std::vector<int>& stack = pattern_stack_;
      std::vector<int>& one = pattern_one_;
      const std::vector<int> none;
      for (std::size_t i = 0; i < count; ++i) {
        const int c = conjunction ? root.children[i] : pr_.root();
        bool tests_free = false;
        stack.assign(1, c);
        while (!stack.empty() && !tests_free) {
          const Formula& f = nodes[static_cast<std::size_t>(stack.back())];
          stack.pop_back();
          if (f.op == Formula::Op::Inside || f.op == Formula::Op::Outside) tests_free = sg[static_cast<std::size_t>(f.primitive)] == 0;
          else stack.insert(stack.end(), f.children.begin(), f.children.end());
        }
        if (tests_free) {
          relevant.push_back(c);
        } else if (rest_hold) {
          one.assign(1, c);
          rest_hold = pr_.all_hold(one, signs, none);
        }
      }
    }
    std::array<signed char, 2187> verdicts;  // 3^kFree
    verdicts.fill(-1);
    auto verdict = [&] {
      std::size_t index = 0;
      for (int q = 0; q < n_free; ++q) index = 3 * index + static_cast<std::size_t>(sg[static_cast<std::size_t>(free[q])] + 1);
      signed char& v = verdicts[index];
      if (v < 0) {
        if (pr_.root() < 0) v = 1;
        else if (!rest_hold) v = 0;
        else {
          // holds() over the relevant conjuncts: some side for each zero makes all hold.
          zeros.clear();
          for (int q = 0; q < n_free; ++q) {
            const auto j = static_cast<std::size_t>(free[q]);
            signs[j] = sg[j];
            if (sg[j] == 0) zeros.push_back(free[q]);
          }
          v = pr_.all_hold(relevant, signs, zeros) ? 1 : 0;
        }
      }
      return v == 1;
    };
    auto feasible = [&](const Vec3& y) {
      if (!fits) return feasible_point(y);
      for (int q = 0; q < n_free; ++q) {
        const Sgn s = box_sign(static_cast<std::size_t>(free[q]), y.data(), y.data());
        sg[static_cast<std::size_t>(free[q])] =
            static_cast<signed char>((s == Sgn::Pos || s == Sgn::Neg) ? as_int(s) : pr_.primitive_sign(free[q], y));
      }
      return verdict();
    };
    if (feasible(x)) return x;
    auto step = [](double v, int dir, int k) {
      for (; k > 0; --k) v = dir > 0 ? next_up(v) : next_down(v);
      return v;
    };
    // The signs at x (M's on their surfaces) with one active surface's side chosen.
    V3<double> dir;
    if (fits) {
      for (int j : M) sg[static_cast<std::size_t>(j)] = 0;
      dir = inward_direction(x, M, [&](int j, int side) {
        sg[static_cast<std::size_t>(j)] = static_cast<signed char>(side);
        const bool in = verdict();
        sg[static_cast<std::size_t>(j)] = 0;
        return in;
      });
    } else {
      std::vector<int> at_x = point_signs(x, M);
      dir = inward_direction(x, M, [&](int j, int side) {
        at_x[static_cast<std::size_t>(j)] = side;
        const bool in = pr_.contains(at_x);
        at_x[static_cast<std::size_t>(j)] = 0;
        return in;
      });
    }
    // Along the direction itself, its largest component moving by 1, 2, 4, ... ulps.
    std::size_t big = 0;
    for (std::size_t k = 1; k < 3; ++k)
      if (std::fabs(dir[k]) > std::fabs(dir[big])) big = k;
    if (dir[big] != 0) {
      const double ulp = next_up(std::fabs(x[big])) - std::fabs(x[big]);
      for (int ulps = 1; ulps <= 4096; ulps *= 2) {
        const double t = ulps * ulp / std::fabs(dir[big]);
        Vec3 y;
        for (std::size_t k = 0; k < 3; ++k) y[k] = x[k] + t * dir[k];
        if (feasible(y)) return y;
      }
    }
    for (int i = -1; i <= 1; ++i)
      for (int j = -1; j <= 1; ++j)
        for (int k = -1; k <= 1; ++k) {
          const Vec3 y{step(x[0], i, std::abs(i)), step(x[1], j, std::abs(j)), step(x[2], k, std::abs(k))};
          if ((i != 0 || j != 0 || k != 0) && feasible(y)) return y;
        }
    return x;
  }
  // Sum over the active surfaces of the unit normal towards the side the region takes
  // there (the side with which the formula holds, the other signs as at x); surfaces
  // with the region on both sides contribute nothing. holds_with(j, side): whether the
  // formula holds with the signs at x, surface j's taken as side.
  template <class HoldsWith>
  V3<double> inward_direction(const Vec3& x, const std::vector<int>& M, HoldsWith&& holds_with) const {
    V3<double> d{0, 0, 0};
    for (int j : M) {
      const auto J = static_cast<std::size_t>(j);
      const bool inside_ok = holds_with(j, -1);
      const bool outside_ok = holds_with(j, 1);
      if (inside_ok == outside_ok) continue;
      const Primitive& q = pr_.primitives()[J];
      const double side = outside_ok ? 1.0 : -1.0;  // g increases outwards
      V3<double> g{};
      if (q.kind == Primitive::Kind::Torus) {
        // grad G = (4 W E - 8 S2 W) d + 8 S2 (d.w) w (torus_equations)
        V3<double> u, w;  // u = x - m
        for (std::size_t k = 0; k < 3; ++k) u[k] = x[k] - 0.5 * (q.v[k] + q.w[k]), w[k] = q.w[k] - q.v[k];
        const double W = w[0] * w[0] + w[1] * w[1] + w[2] * w[2], S2 = q.s * q.s - 0.25 * W;
        const double uu = u[0] * u[0] + u[1] * u[1] + u[2] * u[2], uw = u[0] * w[0] + u[1] * w[1] + u[2] * w[2];
        const double a = 4 * W * (uu - 0.25 * W) - 8 * S2 * W, b = 8 * S2 * uw;
        for (std::size_t k = 0; k < 3; ++k) g[k] = a * u[k] + b * w[k];
      } else {
        for (std::size_t k = 0; k < 3; ++k) g[k] = q.kind == Primitive::Kind::Ball ? x[k] - q.v[k] : q.v[k];
      }
      const double len = std::hypot(g[0], g[1], g[2]);
      if (len > 0)
        for (std::size_t k = 0; k < 3; ++k) d[k] += side * g[k] / len;
    }
    return d;
  }

  // The torus's side at the exact point X + Y sqrt(D): E and G in Q(sqrt D).
  int torus_sign_exact(const Exact& x, std::size_t j) const {
    const Inputs<Rational>& q = qprim(j);
    struct QD {  // u + v sqrt(D)
      Rational u, v;
    };
    const Rational& D = x.D;
    auto mul = [&](const QD& a, const QD& b) { return QD{a.u * b.u + a.v * b.v * D, a.u * b.v + a.v * b.u}; };
    QD dd{0, 0}, dw{0, 0};
    for (std::size_t k = 0; k < 3; ++k) {
      const QD d{x.X[k] - q.TM[j][k], x.Y[k]};
      const QD sq = mul(d, d);
      dd.u += sq.u, dd.v += sq.v;
      dw.u += d.u * q.TW[j][k], dw.v += d.v * q.TW[j][k];
    }
    const QD E{dd.u - q.TWW[j] / 4, dd.v};
    const QD E2 = mul(E, E), dw2 = mul(dw, dw);
    const QD G{q.TWW[j] * E2.u - 4 * q.TS2[j] * (q.TWW[j] * dd.u - dw2.u),
               q.TWW[j] * E2.v - 4 * q.TS2[j] * (q.TWW[j] * dd.v - dw2.v)};
    auto s = [&](const QD& a) {
      const int v = sign_with_root(a.u, a.v, D);
      return v < 0 ? Sgn::Neg : (v > 0 ? Sgn::Pos : Sgn::Zero);
    };
    return as_int(torus_side(s(E), s(G)));
  }

  // The precision-doubling stage between the double intervals and exact arithmetic: the
  // sign of g_j at the exact point X + Y sqrt(D) in MPFR intervals of 128, then 512
  // bits; 0 when neither decides. Also records the largest precision a decision needed.
  static constexpr mpfr_prec_t kPrecisions[2] = {128, 512};
  struct MpfrPoint {
    std::array<MpfrInterval, 3> x;
  };
  MpfrPoint mpfr_point(const Exact& e, mpfr_prec_t prec) const {
    const MpfrInterval sd = sqrt(MpfrInterval(e.D, prec));
    MpfrPoint out{{MpfrInterval(prec), MpfrInterval(prec), MpfrInterval(prec)}};
    for (std::size_t k = 0; k < 3; ++k) out.x[k] = MpfrInterval(e.X[k], prec) + MpfrInterval(e.Y[k], prec) * sd;
    return out;
  }
  // The current exact candidate in MPFR at each precision, built once per candidate
  // (exact_combination starts each candidate with ++mpfr_generation_).
  const MpfrPoint& cached_point(const Exact& e, std::size_t level) const {
    if (mpfr_cache_generation_[level] != mpfr_generation_ || !mpfr_cache_[level]) {
      mpfr_cache_[level] = mpfr_point(e, kPrecisions[level]);
      mpfr_cache_generation_[level] = mpfr_generation_;
    }
    return *mpfr_cache_[level];
  }
  mutable std::uint64_t mpfr_generation_ = 0;
  mutable std::uint64_t mpfr_cache_generation_[2] = {~0ull, ~0ull};
  mutable std::optional<MpfrPoint> mpfr_cache_[2];
  void note_precision(mpfr_prec_t prec) const {
    ++stats.decided_in_mpfr;
    stats.max_precision_bits = std::max<std::uint32_t>(stats.max_precision_bits, static_cast<std::uint32_t>(prec));
  }
  int decided(const MpfrInterval& v, mpfr_prec_t prec) const {
    const int sg = v.certain_sign();
    if (sg != 0) note_precision(prec);
    return sg;
  }
  int primitive_sign_mpfr(const Exact& e, std::size_t j) const {
    const Primitive& p = pr_.primitives()[j];
    for (std::size_t level = 0; level < 2; ++level) {
      const mpfr_prec_t prec = kPrecisions[level];
      const MpfrPoint& xm = cached_point(e, level);
      auto md = [&](double v) { return MpfrInterval(v, prec); };
      if (p.kind == Primitive::Kind::Torus) {
        const Inputs<Rational>& q = qprim(j);
        auto mi = [&](const Rational& r) { return MpfrInterval(r, prec); };
        MpfrInterval dd = mi(0), dw = mi(0);
        for (std::size_t k = 0; k < 3; ++k) {
          const MpfrInterval d = xm.x[k] - mi(q.TM[j][k]);
          dd = dd + d * d;
          dw = dw + d * mi(q.TW[j][k]);
        }
        const MpfrInterval E = dd - mi(q.TWW[j] / 4);
        const MpfrInterval G = mi(q.TWW[j]) * E * E - mi(4 * q.TS2[j]) * (mi(q.TWW[j]) * dd - dw * dw);
        auto as_sgn = [](int v) { return v < 0 ? Sgn::Neg : (v > 0 ? Sgn::Pos : Sgn::Unknown); };
        const Sgn side = torus_side(as_sgn(E.certain_sign()), as_sgn(G.certain_sign()));
        if (side != Sgn::Unknown) {
          note_precision(prec);
          return as_int(side);
        }
        continue;
      }
      // The primitive's data are doubles: exact in MPFR without rationals.
      if (p.kind == Primitive::Kind::Ball) {
        const MpfrInterval r = md(p.s);
        MpfrInterval g = MpfrInterval(prec) - r * r;
        for (std::size_t k = 0; k < 3; ++k) {
          const MpfrInterval d = xm.x[k] - md(p.v[k]);
          g = g + d * d;
        }
        if (const int sg = decided(g, prec); sg != 0) return sg;
      } else {
        MpfrInterval g = MpfrInterval(prec) - md(p.s);
        for (std::size_t k = 0; k < 3; ++k) g = g + md(p.v[k]) * xm.x[k];
        if (const int sg = decided(g, prec); sg != 0) return sg;
      }
    }
    return 0;
  }
  // The sign of |x - p_i|² - |x - p_k0|² at the exact point, in MPFR; 0 when undecided.
  int site_difference_mpfr(const Exact& e, std::size_t i, std::size_t k0) const {
    const Vec3& pi = pr_.sites()[i];
    const Vec3& p0 = pr_.sites()[k0];
    for (std::size_t level = 0; level < 2; ++level) {
      const mpfr_prec_t prec = kPrecisions[level];
      const MpfrPoint& xm = cached_point(e, level);
      // 2 (p0 - p_i).x + |p_i|² - |p0|², linear in x; the sites are doubles.
      MpfrInterval g(prec);
      for (std::size_t k = 0; k < 3; ++k) {
        const MpfrInterval a(pi[k], prec), b(p0[k], prec);
        g = g + MpfrInterval(2.0, prec) * (b - a) * xm.x[k] + (a * a - b * b);
      }
      if (const int sg = decided(g, prec); sg != 0) return sg;
    }
    return 0;
  }

  // Double-interval enclosures of an exact point X + Y sqrt(D) and of a value u + v sqrt(D)
  // (through MPFR at 128 bits, then outward to doubles).
  static DI enclose(const std::pair<Rational, Rational>& uv, const Rational& D) {
    const MpfrInterval m = MpfrInterval(uv.first, 128) + MpfrInterval(uv.second, 128) * sqrt(MpfrInterval(D, 128));
    return DI(m.lo_double(), m.hi_double());
  }
  static V3<DI> enclose(const Exact& x) {
    V3<DI> out;
    for (std::size_t k = 0; k < 3; ++k) out[k] = enclose({x.X[k], x.Y[k]}, x.D);
    return out;
  }
  // Whether the active functions are the minimum at the exact point x, each other
  // function compared in intervals first and exactly only when they cannot tell.
  bool minimal_mixed(const Exact& x, const V3<DI>& xi, const std::vector<int>& K,
                     const std::pair<Rational, Rational>& score, const DI& score_i) const {
    auto in_K = [&](std::size_t i) { return std::find(K.begin(), K.end(), static_cast<int>(i)) != K.end(); };
    const auto& [su, sv] = score;
    if (!din_.planes) {
      const auto k0 = static_cast<std::size_t>(K[0]);
      const V3<Rational>& p0 = qobj(k0).P[k0];
      for (std::size_t i = 0; i < din_.P.size(); ++i) {
        if (in_K(i)) continue;
        const Sgn sg = sgn(dot(sub(xi, din_.P[i]), sub(xi, din_.P[i])) - score_i);
        if (sg == Sgn::Pos) continue;
        if (sg == Sgn::Neg) return false;
        if (const int m = site_difference_mpfr(x, i, k0); m != 0) {
          if (m < 0) return false;
          continue;
        }
        ++stats.exact_signs;
        const Inputs<Rational>& q = qobj(i);
        const V3<Rational> beta = {2 * (p0[0] - q.P[i][0]), 2 * (p0[1] - q.P[i][1]), 2 * (p0[2] - q.P[i][2])};
        const auto [u, v] = quadratic_at(x, 0, beta, q.P2[i] - q.P2[k0]);
        if (sign_with_root(u, v, x.D) < 0) return false;
      }
      return true;
    }
    if (sign_with_root(su, sv, x.D) < 0) return false;
    for (std::size_t j = 0; j < din_.N.size(); ++j) {
      if (in_K(j)) continue;
      const DI a = dot(din_.N[j], xi) - din_.Nd[j];
      if (sgn(a - score_i) == Sgn::Pos || sgn(-a - score_i) == Sgn::Pos) continue;
      if (sgn(a - score_i) == Sgn::Neg && sgn(-a - score_i) == Sgn::Neg) return false;
      const auto [au, av] = quadratic_at(x, 0, qobj(j).N[j], -qobj(j).Nd[j]);
      if (sign_with_root(au - su, av - sv, x.D) < 0 && sign_with_root(-au - su, -av - sv, x.D) < 0) return false;
    }
    return true;
  }

  struct Best {
    bool found = false;
    std::vector<int> K, M;
    unsigned signs = 0;
    int branch = 0;
    DI score;
    std::optional<Exact> exact;
    std::optional<V3<DI>> point;  // the interval candidate, when the intervals decided it
    bool tie = false;
    int completion = -1;  // solve_linear's completion for a rank-deficient active set
    bool torus = false;   // an interval Newton solution: point only, no exact form
  };

  // All decisions in double intervals; false when any is unknown.
  bool try_intervals(const std::vector<int>& K, const std::vector<int>& M, unsigned signs) {
    const Solved<DI> s = solve_linear(din_, K, M, local_bound_, signs);
    if (s.kind == Solved<DI>::Unknown || s.kind == Solved<DI>::RankDeficient) return false;
    if (s.kind == Solved<DI>::Degenerate) {
      ++stats.degenerate;
      return true;
    }
    const auto cands = interval_candidates(s, din_);
    if (!cands) return false;
    // Decide everything first, then commit, so an escalation never double counts.
    struct Decided {
      int branch;
      DI score;
      V3<DI> x;
    };
    Small<Decided, 2> keep;
    for (std::size_t b = 0; b < cands->size(); ++b) {
      const V3<DI>& x = (*cands)[b];
      // A candidate certainly below the incumbent can be neither the optimum nor a tie,
      // whatever its feasibility: drop it before any decision that might need exactness.
      const DI score = score_interval(x, K, signs);
      if (score.hi() < floor_ || (best_.found && score.hi() < best_.score.lo())) continue;
      const Sgn decision = interval_decision(x, K, M, score);
      if (decision == Sgn::Unknown) return false;
      if (decision == Sgn::Pos) keep.push_back({static_cast<int>(b), score, x});
    }
    auto overlap = [](const DI& a, const DI& b) { return a.lo() <= b.hi() && a.hi() >= b.lo(); };
    for (std::size_t i = 0; i < keep.size(); ++i) {  // too close to call: exact comparison
      if (best_.found && overlap(keep[i].score, best_.score)) return false;
      for (std::size_t j = 0; j < i; ++j)
        if (overlap(keep[i].score, keep[j].score)) return false;
    }
    stats.candidates += cands->size();
    for (const Decided& d : keep) {
      ++stats.feasible;
      if (!best_.found || d.score.lo() > best_.score.hi()) {
        set_best(K, M, signs, d.branch, d.score, std::nullopt);
        best_.point = d.x;
      }
    }
    return true;
  }

  // Whether the candidate x of (K, M) with this score is minimal and feasible, in double
  // intervals: Pos keep, Neg drop, Unknown when they cannot tell. Inside the local box
  // the box's own sites and surfaces decide (local_decision); elsewhere minimality
  // first (most candidates are nearer some other function, a cheap rejection), then
  // feasibility with the signs the formula asks for (short circuits) -- an undecided
  // one is Unknown whether or not the answer would have needed it.
  Sgn interval_decision(const V3<DI>& x, const std::vector<int>& K, const std::vector<int>& M, const DI& score) {
    if (local_ && !din_.planes && inside(to_world(x), *local_)) return local_decision(x, K, M, score);
    const Sgn minimal = minimal_interval(x, K, score);
    if (minimal != Sgn::Pos) return minimal;
    bool unknown = false;
    const bool feasible = holds_memo([&](int j) {
      if (std::find(M.begin(), M.end(), j) != M.end()) return 0;  // on it
      const Sgn sg = interval_sign(static_cast<std::size_t>(j), x);
      if (sg == Sgn::Unknown || sg == Sgn::Zero) {
        unknown = true;
        return 1;
      }
      return as_int(sg);
    });
    if (unknown) return Sgn::Unknown;
    return feasible ? Sgn::Pos : Sgn::Neg;
  }

  static bool inside(const V3<DI>& x, const LocalBox& b) {
    for (std::size_t k = 0; k < 3; ++k)
      if (x[k].lo() < b.lo[k] || x[k].hi() > b.hi[k]) return false;
    return true;
  }
  // For a candidate certainly inside the local box: Pos keep (minimal and feasible), Neg
  // drop, Unknown when the intervals cannot tell.
  Sgn local_decision(const V3<DI>& x, const std::vector<int>& K, const std::vector<int>& M, const DI& score) {
    for (int i : *local_->sites) {
      if (std::find(K.begin(), K.end(), i) != K.end()) continue;
      const auto I = static_cast<std::size_t>(i);
      const Sgn sg = sgn(dot(sub(x, din_.P[I]), sub(x, din_.P[I])) - score);
      if (sg == Sgn::Neg) return Sgn::Neg;
      if (sg != Sgn::Pos) return Sgn::Unknown;
    }
    signs_.assign(local_->signs, local_->signs + din_.C.size());
    for (int jj : *local_->surfaces) {
      if (std::find(M.begin(), M.end(), jj) != M.end()) continue;  // on it: either side
      const auto j = static_cast<std::size_t>(jj);
      const Sgn sg = interval_sign(j, x);
      if (sg == Sgn::Unknown || sg == Sgn::Zero) return Sgn::Unknown;
      signs_[j] = as_int(sg);
    }
    return pr_.all_hold(*local_->conjuncts, signs_, M) ? Sgn::Pos : Sgn::Neg;
  }

  void exact_combination(const std::vector<int>& K, const std::vector<int>& M, unsigned signs, int completion = -1) {
    const Solved<Rational> s = solve_linear(qin(K, M), K, M, bound_, signs, completion);
    if (s.kind == Solved<Rational>::RankDeficient && completion < 0) {
      ++stats.degenerate;
      for (int c = 0; c < 3; ++c) exact_combination(K, M, signs, c);
      return;
    }
    if (s.kind != Solved<Rational>::Point && s.kind != Solved<Rational>::Line) {
      ++stats.degenerate;
      return;
    }
    const std::vector<Exact> cands = exact_candidates(s, qin());
    for (std::size_t b = 0; b < cands.size(); ++b) {
      ++stats.candidates;
      ++mpfr_generation_;
      const Exact& x = cands[b];
      // The exact candidate enclosed in double intervals: every sign those decide needs no
      // rational arithmetic (most of them: the combination escalated for one hard sign).
      const V3<DI> xi = to_local(enclose(x));
      const auto score = score_exact(x, K, signs);
      const DI score_i = enclose(score, x.D);
      if (score_i.hi() < floor_ || (best_.found && score_i.hi() < best_.score.lo())) continue;  // cannot be the optimum nor a tie
      if (!minimal_mixed(x, xi, K, score, score_i)) continue;
      std::vector<int> primitive_signs(din_.C.size());
      for (std::size_t j = 0; j < din_.C.size(); ++j) {
        if (std::find(M.begin(), M.end(), static_cast<int>(j)) == M.end()) {
          const Sgn sg = interval_sign(j, xi);
          if (sg == Sgn::Pos || sg == Sgn::Neg) {
            primitive_signs[j] = as_int(sg);
            continue;
          }
          if (const int m = primitive_sign_mpfr(x, j); m != 0) {
            primitive_signs[j] = m;
            continue;
          }
          ++stats.exact_signs;
        }
        const Inputs<Rational>& q = qprim(j);
        if (q.torus[j]) {
          primitive_signs[j] = torus_sign_exact(x, j);
          continue;
        }
        Rational alpha = 0, gamma;
        V3<Rational> beta;
        if (q.ball[j]) {
          alpha = 1;
          beta = {-2 * q.C[j][0], -2 * q.C[j][1], -2 * q.C[j][2]};
          gamma = q.Cterm[j];
        } else {
          beta = q.C[j];
          gamma = -q.Cterm[j];
        }
        const auto [u, v] = quadratic_at(x, alpha, beta, gamma);
        primitive_signs[j] = sign_with_root(u, v, x.D);
      }
      if (!pr_.contains(primitive_signs)) continue;
      ++stats.feasible;
      const auto& [tu, tv] = score;
      if (!best_.found) {
        set_best(K, M, signs, static_cast<int>(b), score_i, x, completion);
        continue;
      }
      int cmp;
      if (score_i.lo() > best_.score.hi()) cmp = 1;
      else if (score_i.hi() < best_.score.lo()) cmp = -1;
      else if (best_.torus) {
        widen_tie(score_i);  // no exact form to compare with
        continue;
      } else {
        ++stats.exact_comparisons;
        const auto [bu, bv] = score_exact(best_exact(), best_.K, best_.signs);
        cmp = sign_two_roots(tu - bu, tv, x.D, -bv, best_exact().D);
      }
      if (cmp > 0) {
        set_best(K, M, signs, static_cast<int>(b), score_i, x, completion);
      } else if (cmp == 0) {
        // Equal optima: the lexicographically smallest point answers, so that the answer
        // does not depend on the order the combinations are met in (branch and bound's
        // boxes, the brute force's loops).
        const Exact& y = best_exact();
        int order = 0;
        for (std::size_t k = 0; k < 3 && order == 0; ++k) order = sign_two_roots(x.X[k] - y.X[k], x.Y[k], x.D, -y.Y[k], y.D);
        if (order < 0) set_best(K, M, signs, static_cast<int>(b), score_i, x, completion);
        if (order != 0) best_.tie = true;
      }
    }
  }

  // An upper bound on the objective's score over the box X (local frame): the smallest
  // over the functions of their largest value there.
  double score_upper_bound(const V3<DI>& X) const {
    double ub = INFINITY;
    if (!din_.planes) {
      for (std::size_t i = 0; i < din_.P.size(); ++i) ub = std::min(ub, dot(sub(X, din_.P[i]), sub(X, din_.P[i])).hi());
    } else {
      for (std::size_t i = 0; i < din_.N.size(); ++i) {
        const DI a = dot(din_.N[i], X) - din_.Nd[i];
        ub = std::min(ub, std::max(std::fabs(a.lo()), std::fabs(a.hi())));
      }
    }
    return ub;
  }

  // A feasible candidate whose score the intervals cannot order against the best one's
  // (and that no exact comparison can settle, a torus solution being on one side): the
  // optimum's value is the larger of the two, so the enclosure becomes the hull of the
  // larger bounds, and the answer a tie.
  void widen_tie(const DI& score) {
    best_.score = DI(std::max(best_.score.lo(), score.lo()), std::max(best_.score.hi(), score.hi()));
    best_.tie = true;
  }

  // An active set with a torus surface: its KKT points by interval Newton (above) in the
  // leaf box (widened a little: solutions on its faces are found again from the
  // neighbouring leaf, and dropped as duplicates) or, without one, in the bounding
  // ball's box; each decided in double intervals like try_intervals' candidates. Any
  // undecided step sets torus_unresolved_.
  // In a leaf the search stops at a millionth of the leaf (a solution that needs more is
  // singular or nearly so: the leaf is split and searched again, down to torus_leaf);
  // without one, at 1e-12 of the bounding ball.
  void torus_combination(const std::vector<int>& K, const std::vector<int>& M, unsigned signs) {
    const double R = local_bound_.radius;
    double tiny = 1e-12 * R;
    V3<DI> box;
    double excuse = 1e-3 * R;
    if (local_) {
      const double size = std::max({local_->hi[0] - local_->lo[0], local_->hi[1] - local_->lo[1], local_->hi[2] - local_->lo[2]});
      tiny = std::max(tiny, 1e-6 * size);
      excuse = std::min(excuse, 1e-3 * size);
      for (std::size_t k = 0; k < 3; ++k) {
        const double pad = 1e-6 * (local_->hi[k] - local_->lo[k]) + tiny;
        box[k] = DI(local_->lo[k] - pad, local_->hi[k] + pad) - DI(origin_[k]);
      }
    } else {
      for (std::size_t k = 0; k < 3; ++k) box[k] = DI(-R, R);
    }
    std::size_t t = 0;
    for (int j : M)
      if (din_.torus[static_cast<std::size_t>(j)]) t = static_cast<std::size_t>(j);
    const V3<DI> half = scaled(DI(0.5), din_.TW[t]);
    const std::array<V3<DI>, 2> tips = {sub(din_.TM[t], half), add(din_.TM[t], half)};
    TorusRoots found = krawczyk_roots(
        [&](const V3<DI>& X, std::array<DI, 3>& F, std::array<V3<DI>, 3>& J) {
          return torus_equations(din_, K, M, signs, X, F, J);
        },
        box, tiny, local_ ? kTorusLeafSearchBoxes : kTorusSearchBoxes, tips, excuse);
    bool unresolved = found.unresolved;
    if (found.excused)
      for (const V3<DI>& tip : tips) excused_ub_ = std::max(excused_ub_, score_upper_bound(cube_around(tip, excuse)));
    stats.torus_search_boxes += found.boxes;
    stats.candidates += found.roots.size();
    // The tips are singular points of the surface, where an optimum needs no KKT
    // conditions: candidates of every (one function, the torus) active set.
    const std::size_t roots = found.roots.size();
    if (K.size() == 1 && M.size() == 1)
      for (const V3<DI>& tip : tips) found.roots.push_back(tip);
    for (std::size_t c = 0; c < found.roots.size(); ++c) {
      const V3<DI>& x = found.roots[c];
      // The solid's surface is G = 0 where E >= 0; G vanishes inside it too (E < 0).
      const V3<DI> d = sub(x, din_.TM[t]);
      const Sgn e = c >= roots ? Sgn::Zero : sgn(dot(d, d) - DI(0.25) * din_.TWW[t]);
      if (e == Sgn::Neg) continue;
      if (e == Sgn::Unknown) {
        unresolved = true;
        continue;
      }
      const DI score = score_interval(x, K, signs);
      if (score.hi() < floor_ || (best_.found && score.hi() < best_.score.lo())) continue;
      const Sgn keep = interval_decision(x, K, M, score);
      if (keep == Sgn::Unknown) {
        // A tip often lies on other surfaces too (in refinement it is a site, and
        // forbidden regions' spheres pass through it): what it may score is bounded.
        if (c >= roots) excused_ub_ = std::max(excused_ub_, score.hi());
        else unresolved = true;
      }
      if (keep != Sgn::Pos) continue;
      bool seen = false;
      for (const TorusSolution& q : torus_solutions_)
        seen |= q.signs == signs && q.K == K && q.M == M && boxes_overlap(q.x, x);
      if (seen) continue;
      torus_solutions_.push_back({K, M, signs, x});
      ++stats.feasible;
      if (!best_.found || score.lo() > best_.score.hi()) {
        set_best(K, M, signs, 0, score, std::nullopt);
        best_.point = x;
        best_.torus = true;
      } else if (score.hi() >= best_.score.lo()) {
        widen_tie(score);
      }
    }
    if (unresolved) {
      ++stats.unsupported;
      torus_unresolved_ = true;
    } else {
      ++stats.decided_in_double;
    }
  }

  void set_best(const std::vector<int>& K, const std::vector<int>& M, unsigned signs, int branch, DI score,
                std::optional<Exact> e, int completion = -1) {
    best_.completion = completion;
    best_.found = true;
    best_.K = K;
    best_.M = M;
    best_.signs = signs;
    best_.branch = branch;
    best_.score = score;
    best_.exact = std::move(e);
    best_.point.reset();
    best_.tie = false;
    best_.torus = false;
  }

  const Exact& best_exact() {
    if (!best_.exact)
      best_.exact = exact_candidates(solve_linear(qin(best_.K, best_.M), best_.K, best_.M, bound_, best_.signs, best_.completion), qin())
          [static_cast<std::size_t>(best_.branch)];
    return *best_.exact;
  }

  const Problem& pr_;
  SolverOptions opt_;
  Inputs<DI> din_;
  // The exact inputs, entry by entry on first use: most solves never leave the
  // intervals, and even the ones that do need only the few entries of one active set;
  // converting every input would cost more than the whole interval pass.
  const Inputs<Rational>& qin() const {
    if (!qin_) {
      qin_ = empty_inputs<Rational>(pr_);
      objective_ready_.assign(din_.planes ? din_.N.size() : din_.P.size(), false);
      primitive_ready_.assign(din_.C.size(), false);
    }
    return *qin_;
  }
  const Inputs<Rational>& qobj(std::size_t i) const {
    qin();
    if (!objective_ready_[i]) {
      fill_objective(*qin_, pr_, i);
      objective_ready_[i] = true;
    }
    return *qin_;
  }
  const Inputs<Rational>& qprim(std::size_t j) const {
    qin();
    if (!primitive_ready_[j]) {
      fill_primitive(*qin_, pr_, j);
      primitive_ready_[j] = true;
    }
    return *qin_;
  }
  // The entries one active set's linear system reads.
  const Inputs<Rational>& qin(const std::vector<int>& K, const std::vector<int>& M) const {
    for (int i : K) qobj(static_cast<std::size_t>(i));
    for (int j : M) qprim(static_cast<std::size_t>(j));
    return *qin_;
  }
  mutable std::optional<Inputs<Rational>> qin_;
  mutable std::vector<bool> objective_ready_, primitive_ready_;
  Bound bound_;        // the region's bounding ball, in world coordinates
  Vec3 origin_{};      // the frame of din_: its centre
  Bound local_bound_;  // the bounding ball in that frame
  Best best_;
  double floor_ = -INFINITY;
  const LocalBox* local_ = nullptr;
  // Torus active sets: the interval Newton search's box budget, the solutions accepted
  // (a leaf's neighbour finds those on their common face again), and whether any step
  // was left undecided since take_torus_unresolved.
  static constexpr std::uint64_t kTorusSearchBoxes = 20000, kTorusLeafSearchBoxes = 600;
  struct TorusSolution {
    std::vector<int> K, M;
    unsigned signs;
    V3<DI> x;
  };
  std::vector<TorusSolution> torus_solutions_;
  bool torus_unresolved_ = false;
  double excused_ub_ = -INFINITY;  // what the cubes about the torus tips the searches skipped may score
  std::vector<int> signs_;  // scratch
  mutable std::vector<signed char> memo_;  // holds_memo's: 2 = not yet computed
  mutable std::vector<signed char> known_;  // feasible_rounding's signs around the point
  mutable std::vector<int> relevant_, pattern_signs_, pattern_zeros_, pattern_stack_, pattern_one_;  // ... and its verdicts' scratch
};

// Calls f(chosen) for chosen extended by every subset of items[from..] of at most
// max_size elements, in lexicographic order, the empty extension first.
template <class F>
void for_each_subset(const std::vector<int>& items, std::size_t max_size, std::vector<int>& chosen, F&& f,
                     std::size_t from = 0) {
  f(chosen);
  if (max_size == 0) return;
  for (std::size_t i = from; i < items.size(); ++i) {
    chosen.push_back(items[i]);
    for_each_subset(items, max_size - 1, chosen, f, i + 1);
    chosen.pop_back();
  }
}

// Enumerates every active set: site_sets calls visit(K, surfaces) for each objective
// set K with the surfaces that may be active with it.
template <class SiteSets>
SolverResult run(const Problem& problem, const SolverOptions& options, SiteSets&& site_sets) {
  const auto start = std::chrono::steady_clock::now();
  Enumerator e(problem, options, bounding_ball(problem, problem.root()));
  std::vector<int> M;
  site_sets(
      [&](const std::vector<int>& K, const std::vector<int>& allowed) {
        for_each_subset(allowed, 4 - K.size(), M, [&](const std::vector<int>& m) { e.consider(K, m); });
      },
      [&] { return e.incumbent(); });
  SolverResult r = e.finish();
  r.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

inline std::size_t objective_count(const Problem& p) {
  if (!p.sites().empty() && !p.weighted_planes().empty())
    throw std::invalid_argument("a problem's objective is either distances to sites or weighted plane distances, not both");
  return p.sites().size() + p.weighted_planes().size();
}

// Problems far from unit size are solved scaled by a power of two, which is exact and
// changes no decision, and their answer scaled back. The double-interval filter's
// polynomials reach degree 8 and more in the lengths: with a bounding ball of radius
// 2^140 (a domain of size 2^150) they overflowed, every combination went to MPFR (7x
// slower), and the answers -- exact, but rounded from MPFR instead of from the
// intervals -- moved by ulps, so the meshes parted from the same input at unit scale;
// likewise below 2^-100 through underflow. Within 2^-32..2^32 nothing is scaled (the
// answers there are the same at every scale: Refiner.ScalingByAPowerOfTwo...).
// Weighted planes get the same treatment for their weights (a problem has no sites
// then, so a common factor changes no decision): the angle strategy's weights, area /
// (3 l^3), are the inverse of a length, and at 2^170 their products underflowed.
struct UnitScaled {
  Problem problem;
  int k;       // problem = the original with lengths scaled by 2^-k ...
  int kw = 0;  // ... and weights by 2^-kw: F scaled by 2^-(k + kw)
};
inline std::optional<UnitScaled> unit_scaled(const Problem& p) {
  const int b = bounding_ball(p, p.root());
  if (b < 0) return std::nullopt;
  constexpr int kLimit = 32;
  auto far = [](int e) { return e < -kLimit || e > kLimit; };
  int e = std::ilogb(p.primitives()[static_cast<std::size_t>(b)].s);
  if (!far(e)) e = 0;
  int ew = 0;
  if (p.sites().empty() && !p.weighted_planes().empty()) {
    double wmax = 0;
    for (const auto& w : p.weighted_planes()) wmax = std::max(wmax, w.w);
    ew = std::ilogb(wmax);
    if (!far(ew)) ew = 0;
  }
  if (e == 0 && ew == 0) return std::nullopt;
  std::optional<Problem> q = p.scaled(-e, -ew);
  // (Weights too far apart to scale exactly together: the lengths alone.)
  if (!q && ew != 0 && e != 0) ew = 0, q = p.scaled(-e);
  if (!q) return std::nullopt;
  return UnitScaled{std::move(*q), e, ew};
}
inline SolverResult scaled_back(SolverResult r, const UnitScaled& u) {
  for (double& x : r.point) x = std::ldexp(x, u.k);
  // (A value past the doubles keeps a true lower bound: the largest double, not inf.)
  r.value_lo = std::min(std::ldexp(r.value_lo, u.k + u.kw), std::numeric_limits<double>::max());
  r.value_hi = std::ldexp(r.value_hi, u.k + u.kw);
  return r;
}

inline SolverResult trivial(const Problem& problem) {
  SolverResult r;
  r.status = objective_count(problem) == 0 ? SolverResult::Status::Infeasible : SolverResult::Status::Unbounded;
  return r;
}


}  // namespace snowglobe::solver::detail
