#pragma once
// The solver's number layer: exact integers and rationals (GMP through
// Boost.Multiprecision), and two interval types for certified sign decisions — one over
// doubles for the fast filter, one over MPFR whose precision can be raised until a
// sign is decided. Intervals round outward, so the true value is always inside.

#include <cstdint>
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

// [lo, hi] over doubles with outward rounding (each result widened by one ulp, which is
// sound under round-to-nearest without changing the rounding mode).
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

  friend DoubleInterval operator+(DoubleInterval a, DoubleInterval b);
  friend DoubleInterval operator-(DoubleInterval a, DoubleInterval b);
  friend DoubleInterval operator*(DoubleInterval a, DoubleInterval b);
  // Precondition: b does not contain 0 (b.certain_sign() != 0).
  friend DoubleInterval operator/(DoubleInterval a, DoubleInterval b);
  friend DoubleInterval operator-(DoubleInterval a) { return {-a.hi_, -a.lo_}; }
  friend DoubleInterval sqr(DoubleInterval a);
  // Square root of the nonnegative part; precondition hi >= 0.
  friend DoubleInterval sqrt(DoubleInterval a);

 private:
  double lo_ = 0.0, hi_ = 0.0;
};

// [lo, hi] with MPFR endpoints at a chosen precision, rounded outward (RNDD / RNDU).
class MpfrInterval {
 public:
  explicit MpfrInterval(mpfr_prec_t precision = 128);
  MpfrInterval(const Rational& x, mpfr_prec_t precision);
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
