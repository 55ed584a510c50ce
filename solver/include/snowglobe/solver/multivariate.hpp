#pragma once
// Small multivariate polynomials over Q (at most four variables, low degree) and the
// elimination the optimizer's polynomial systems need (DESIGN.md section 4, step 2):
// substitution of a variable solved from a linear equation, then resultants, down to one
// univariate polynomial whose real roots polynomial.hpp / root_isolation.hpp isolate.
// Exact throughout; sparse terms, schoolbook products: the sizes here are a few dozen
// terms, where anything cleverer costs more than it saves.

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <snowglobe/solver/number.hpp>
#include <snowglobe/solver/polynomial.hpp>

namespace snowglobe::solver {

class MPoly {
 public:
  static constexpr int kVars = 4;  // x0..x3 (x, y, z and one more, e.g. t)
  using Exponents = std::array<std::uint8_t, kVars>;

  MPoly() = default;  // the zero polynomial
  static MPoly constant(const Rational& c);
  static MPoly variable(int var);  // x_var; precondition 0 <= var < kVars

  bool is_zero() const noexcept { return terms_.empty(); }
  // Highest power of x_var occurring; -1 for the zero polynomial.
  int degree(int var) const noexcept;
  int total_degree() const noexcept;
  const std::map<Exponents, Rational>& terms() const noexcept { return terms_; }

  friend MPoly operator+(const MPoly& a, const MPoly& b);
  friend MPoly operator-(const MPoly& a, const MPoly& b);
  friend MPoly operator-(const MPoly& a);
  friend MPoly operator*(const MPoly& a, const MPoly& b);
  friend MPoly operator*(const Rational& c, const MPoly& a);
  friend bool operator==(const MPoly& a, const MPoly& b) { return a.terms_ == b.terms_; }
  MPoly pow(unsigned k) const;

  // Exact value at a rational point.
  Rational evaluate(const std::array<Rational, kVars>& x) const;
  // x_var replaced by q. O(terms * degree) products.
  MPoly substitute(int var, const MPoly& q) const;
  // The coefficients c_k (free of x_var) with p = sum_k c_k x_var^k, k = 0..degree(var).
  std::vector<MPoly> coefficients(int var) const;
  // p as a univariate polynomial in x_var, scaled to primitive integers (same roots).
  // Throws std::invalid_argument if another variable occurs.
  UPoly to_univariate(int var) const;
  std::string str() const;

 private:
  void add_term(const Exponents& e, const Rational& c);
  std::map<Exponents, Rational> terms_;  // no zero coefficients
};

// The resultant of f and g with respect to x_var: the determinant of their Sylvester
// matrix, a polynomial in the other variables that vanishes exactly where f and g (as
// polynomials in x_var) have a common root or both leading coefficients vanish.
// Precondition: degree(var) >= 1 for both. Laplace expansion with memoised minors,
// O(n 2^n) polynomial products for n = deg f + deg g (n <= 16 here).
MPoly resultant(const MPoly& f, const MPoly& g, int var);

}  // namespace snowglobe::solver
