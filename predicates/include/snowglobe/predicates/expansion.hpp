#pragma once
// Floating-point expansions (Shewchuk 1997): a real number held exactly as a sum of
// doubles ordered by increasing magnitude, pairwise nonoverlapping. The error-free
// transforms below are exact under IEEE 754 binary64 round-to-nearest-even with no
// excess precision and no contraction (the build passes -ffp-contract=off; two_product
// uses std::fma on purpose). Exactness also needs the absence of underflow and
// overflow, which the coordinate range of range.hpp guarantees for the predicates.
//
// Conventions: an expansion is (length, pointer); zero is the empty expansion (all
// routines eliminate zero components). Output buffers must hold the documented bound.

#include <cmath>
#include <span>
#include <vector>

#include <snowglobe/predicates/sign.hpp>

namespace snowglobe::predicates::expansion {

// x + y == a + b exactly, x = fl(a + b).
inline void two_sum(double a, double b, double& x, double& y) noexcept {
  x = a + b;
  const double bv = x - a;
  const double av = x - bv;
  y = (a - av) + (b - bv);
}

// Same as two_sum when |a| >= |b| (or a == 0), three operations cheaper.
inline void fast_two_sum(double a, double b, double& x, double& y) noexcept {
  x = a + b;
  y = b - (x - a);
}

// x + y == a - b exactly, x = fl(a - b).
inline void two_diff(double a, double b, double& x, double& y) noexcept {
  x = a - b;
  const double bv = a - x;
  const double av = x + bv;
  y = (a - av) + (bv - b);
}

// The roundoff of x = fl(a - b), so that x + tail == a - b.
inline double two_diff_tail(double a, double b, double x) noexcept {
  const double bv = a - x;
  const double av = x + bv;
  return (a - av) + (bv - b);
}

// x + y == a * b exactly. With hardware FMA (the build targets it, e.g.
// SNOWGLOBE_NATIVE=ON) the fused multiply-add yields the roundoff in one instruction;
// without it std::fma is a slow library routine, so the product is split instead
// (Veltkamp–Dekker, exact for |a|, |b| < 2^995, far beyond the admissible range).
inline void two_product(double a, double b, double& x, double& y) noexcept {
  x = a * b;
#if defined(__FMA__) || defined(__FP_FAST_FMA) || defined(__ARM_FEATURE_FMA)
  y = std::fma(a, b, -x);
#else
  constexpr double kSplitter = 134217729.0;  // 2^27 + 1
  const double ca = kSplitter * a, cb = kSplitter * b;
  const double ahi = ca - (ca - a), alo = a - ahi;
  const double bhi = cb - (cb - b), blo = b - bhi;
  y = alo * blo - (((x - ahi * bhi) - alo * bhi) - ahi * blo);
#endif
}

// h = a*b - c*d as an expansion of at most 4 components; returns the length.
int two_products_diff(double a, double b, double c, double d, double* h) noexcept;

// h = e + f (both expansions); h holds elen + flen components at most.
int sum(int elen, const double* e, int flen, const double* f, double* h) noexcept;

// h = e * b; h holds 2 * elen components at most.
int scale(int elen, const double* e, double b, double* h) noexcept;

// Rewrites e in place as an equal expansion with as few components as its value
// needs (Shewchuk's Compress); keeps products of products small. Returns the length.
int compress(int elen, double* e) noexcept;

// h = -e in place.
inline void negate(int elen, double* e) noexcept {
  for (int i = 0; i < elen; ++i) e[i] = -e[i];
}

// The exact sign: the sign of the largest (last) component.
inline Sign sign(int elen, const double* e) noexcept {
  return elen == 0 ? Sign::Zero : sign_of(e[elen - 1]);
}

// An approximation of the value (sum of the components, smallest first).
double estimate(int elen, const double* e) noexcept;

// A heap-backed expansion for the rare exact paths (adaptive stage D, symbolic
// perturbation), where clarity matters more than speed. Values are exact.
class Expansion {
 public:
  Expansion() = default;
  explicit Expansion(double x) {
    if (x != 0.0) c_.push_back(x);
  }
  // The exact difference a - b.
  static Expansion difference(double a, double b);

  Sign sign() const noexcept { return expansion::sign(size(), c_.data()); }
  double estimate() const noexcept { return expansion::estimate(size(), c_.data()); }
  int size() const noexcept { return static_cast<int>(c_.size()); }
  std::span<const double> components() const noexcept { return c_; }

  friend Expansion operator+(const Expansion& a, const Expansion& b);
  friend Expansion operator-(const Expansion& a, const Expansion& b);
  friend Expansion operator*(const Expansion& a, const Expansion& b);
  friend Expansion operator-(Expansion a) {
    negate(a.size(), a.c_.data());
    return a;
  }

 private:
  std::vector<double> c_;
};

}  // namespace snowglobe::predicates::expansion
