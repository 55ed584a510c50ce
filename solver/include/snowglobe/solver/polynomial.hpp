#pragma once
// Univariate polynomials with integer coefficients (rational ones are scaled to their
// primitive integer multiple, which has the same roots): evaluation at rationals,
// derivative, gcd, square-free part, and the Möbius transforms that root isolation
// needs. Exact; degree stays small here (<= 16), so the classical O(n^2) algorithms are
// the right ones.

#include <string>
#include <vector>

#include <snowglobe/solver/number.hpp>

namespace snowglobe::solver {

class UPoly {
 public:
  UPoly() = default;
  // coefficients[i] multiplies x^i; trailing zeros are dropped.
  explicit UPoly(std::vector<Integer> coefficients);
  // The primitive integer polynomial with the same roots as sum q[i] x^i.
  static UPoly from_rationals(const std::vector<Rational>& q);
  // prod (x - r_i), scaled to integers.
  static UPoly from_roots(const std::vector<Rational>& roots);

  int degree() const noexcept { return static_cast<int>(c_.size()) - 1; }  // -1 for 0
  bool is_zero() const noexcept { return c_.empty(); }
  const Integer& coefficient(int i) const { return c_[static_cast<std::size_t>(i)]; }
  const std::vector<Integer>& coefficients() const noexcept { return c_; }

  Rational eval(const Rational& x) const;
  int sign_at(const Rational& x) const { return sign(eval(x)); }
  UPoly derivative() const;
  UPoly primitive() const;  // divided by the gcd of its coefficients, leading term > 0
  std::string str() const;

  friend UPoly operator*(const UPoly& a, const UPoly& b);
  friend bool operator==(const UPoly& a, const UPoly& b) { return a.c_ == b.c_; }

 private:
  void trim();
  std::vector<Integer> c_;
};

// gcd over Q, returned primitive (gcd(0, 0) = 0).
UPoly gcd(const UPoly& a, const UPoly& b);
// a / b for b dividing a over Q, returned primitive.
UPoly exact_quotient(const UPoly& a, const UPoly& b);
// p / gcd(p, p'): the same roots, each simple.
UPoly square_free_part(const UPoly& p);

// Number of sign changes of the coefficients (zeros skipped).
int sign_variations(const std::vector<Integer>& c);
// Descartes' bound for the roots of p in the open interval (a, b), a < b: the sign
// variations of (x + 1)^n p((a x + b) / (x + 1)). Exact count when 0 or 1.
int descartes_bound(const UPoly& p, const Rational& a, const Rational& b);

}  // namespace snowglobe::solver
