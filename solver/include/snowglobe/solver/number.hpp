#pragma once
// The solver's number layer: exact integers and rationals (GMP through
// Boost.Multiprecision), and two interval types for certified sign decisions — one over
// doubles for the fast filter, one over MPFR whose precision can be raised until a
// sign is decided. Intervals round outward, so the true value is always inside.

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include <boost/multiprecision/gmp.hpp>
#include <mpfr.h>

namespace snowglobe::solver {

using Integer = boost::multiprecision::mpz_int;
using Rational = boost::multiprecision::mpq_rational;

// Exact: every finite double is a dyadic rational. Precondition: x finite.
Rational to_rational(double x);
// The double nearest to x (round to nearest even), and the bracketing doubles.
double to_double(const Rational& x);
double to_double_down(const Rational& x);
double to_double_up(const Rational& x);
// Sign of an exact number: -1, 0, 1.
int sign(const Rational& x);
int sign(const Integer& x);

// Interval arithmetic runs in the solver's innermost loops, where a call per operation
// costs more than the operation (GCC declines to inline these on its own).
#if defined(__GNUC__)
#define SNOWGLOBE_HOT_INLINE [[gnu::always_inline]] inline
#else
#define SNOWGLOBE_HOT_INLINE inline
#endif

namespace detail {
// The neighbouring doubles, by bit arithmetic (std::nextafter is a library call, and
// interval arithmetic calls this twice per operation). Finite x.
SNOWGLOBE_HOT_INLINE double next_up(double x) noexcept {
  if (x == 0.0) return std::numeric_limits<double>::denorm_min();
  auto bits = std::bit_cast<std::uint64_t>(x);
  bits = x > 0 ? bits + 1 : bits - 1;
  return std::bit_cast<double>(bits);
}
SNOWGLOBE_HOT_INLINE double next_down(double x) noexcept { return -next_up(-x); }
// Outward bounds of a round-to-nearest result x, branch-free and cheaper than the bit
// steps above: the true value is within ulp(x)/2 <= 2^-53 |x| of a normal x, so x plus
// 2^-52 |x| (exact scaling; its sum rounds to at least the next double) bounds it;
// the smallest subnormal covers zero and subnormal results. At most 2 ulps wide.
SNOWGLOBE_HOT_INLINE double bound_up(double x) noexcept {
  return (x + std::fabs(x) * std::numeric_limits<double>::epsilon()) + std::numeric_limits<double>::denorm_min();
}
SNOWGLOBE_HOT_INLINE double bound_down(double x) noexcept {
  return (x - std::fabs(x) * std::numeric_limits<double>::epsilon()) - std::numeric_limits<double>::denorm_min();
}
}  // namespace detail

// [lo, hi] over doubles with outward rounding (each result widened by detail::bound_up /
// bound_down, sound under round-to-nearest without changing the rounding mode). Finite inputs.
class DoubleInterval {
 public:
  DoubleInterval() = default;
  explicit DoubleInterval(double x) : lo_(x), hi_(x) {}
  DoubleInterval(double lo, double hi) : lo_(lo), hi_(hi) {}
  double lo() const noexcept { return lo_; }
  double hi() const noexcept { return hi_; }
  // +1 / -1 when the interval lies strictly right / left of 0; 0 when it contains 0.
  int certain_sign() const noexcept { return lo_ > 0 ? 1 : (hi_ < 0 ? -1 : 0); }
  bool contains(double x) const noexcept { return lo_ <= x && x <= hi_; }

  SNOWGLOBE_HOT_INLINE friend DoubleInterval operator+(DoubleInterval a, DoubleInterval b) noexcept {
    return {detail::bound_down(a.lo_ + b.lo_), detail::bound_up(a.hi_ + b.hi_)};
  }
  SNOWGLOBE_HOT_INLINE friend DoubleInterval operator-(DoubleInterval a, DoubleInterval b) noexcept {
    return {detail::bound_down(a.lo_ - b.hi_), detail::bound_up(a.hi_ - b.lo_)};
  }
  SNOWGLOBE_HOT_INLINE friend DoubleInterval operator*(DoubleInterval a, DoubleInterval b) noexcept {
    const double p0 = a.lo_ * b.lo_, p1 = a.lo_ * b.hi_, p2 = a.hi_ * b.lo_, p3 = a.hi_ * b.hi_;
    const double lo = std::min(std::min(p0, p1), std::min(p2, p3));
    const double hi = std::max(std::max(p0, p1), std::max(p2, p3));
    return {detail::bound_down(lo), detail::bound_up(hi)};
  }
  // Precondition: b does not contain 0 (b.certain_sign() != 0).
  SNOWGLOBE_HOT_INLINE friend DoubleInterval operator/(DoubleInterval a, DoubleInterval b) noexcept {
    const double p0 = a.lo_ / b.lo_, p1 = a.lo_ / b.hi_, p2 = a.hi_ / b.lo_, p3 = a.hi_ / b.hi_;
    const double lo = std::min(std::min(p0, p1), std::min(p2, p3));
    const double hi = std::max(std::max(p0, p1), std::max(p2, p3));
    return {detail::bound_down(lo), detail::bound_up(hi)};
  }
  SNOWGLOBE_HOT_INLINE friend DoubleInterval operator-(DoubleInterval a) noexcept { return {-a.hi_, -a.lo_}; }
  SNOWGLOBE_HOT_INLINE friend DoubleInterval sqr(DoubleInterval a) noexcept {
    const double l = std::fabs(a.lo_), h = std::fabs(a.hi_);
    const double mx = std::max(l, h), mn = a.contains(0.0) ? 0.0 : std::min(l, h);
    return {mn == 0.0 ? 0.0 : detail::bound_down(mn * mn), detail::bound_up(mx * mx)};
  }
  // Square root of the nonnegative part; precondition hi >= 0.
  SNOWGLOBE_HOT_INLINE friend DoubleInterval sqrt(DoubleInterval a) noexcept {
    const double l = std::max(a.lo_, 0.0);
    return {l == 0.0 ? 0.0 : std::max(0.0, detail::bound_down(std::sqrt(l))), detail::bound_up(std::sqrt(std::max(a.hi_, 0.0)))};
  }

 private:
  double lo_ = 0.0, hi_ = 0.0;
};

// [lo, hi] with MPFR endpoints at a chosen precision, rounded outward (RNDD / RNDU).
class MpfrInterval {
 public:
  explicit MpfrInterval(mpfr_prec_t precision = 128);
  MpfrInterval(const Rational& x, mpfr_prec_t precision);
  MpfrInterval(double x, mpfr_prec_t precision);  // exact from 53 bits on
  MpfrInterval(const MpfrInterval& other);
  MpfrInterval& operator=(const MpfrInterval& other);
  ~MpfrInterval();

  mpfr_prec_t precision() const noexcept { return mpfr_get_prec(lo_); }
  int certain_sign() const noexcept;
  double lo_double() const;  // rounded down
  double hi_double() const;  // rounded up
  // Whether the exact rational x is inside.
  bool contains(const Rational& x) const;

  friend MpfrInterval operator+(const MpfrInterval& a, const MpfrInterval& b);
  friend MpfrInterval operator-(const MpfrInterval& a, const MpfrInterval& b);
  friend MpfrInterval operator*(const MpfrInterval& a, const MpfrInterval& b);
  friend MpfrInterval sqrt(const MpfrInterval& a);  // of the nonnegative part

 private:
  mpfr_t lo_, hi_;
};

}  // namespace snowglobe::solver
