#pragma once
// Certified real-root isolation (Vincent–Collins–Akritas bisection with Descartes' rule
// of signs, Collins–Akritas 1976 / Rouillier–Zimmermann 2004) and what the optimizer
// does with isolated roots: refine them to any number of bits and decide the sign of
// another polynomial there, exactly.

#include <vector>

#include <snowglobe/solver/polynomial.hpp>

namespace snowglobe::solver {

// One real root: exactly lo when lo == hi, else the only root of the polynomial in the
// open interval (lo, hi), whose endpoints are not roots.
struct RootInterval {
  Rational lo, hi;
  bool is_exact() const { return lo == hi; }
  Rational width() const { return hi - lo; }
};

// The distinct real roots of p != 0, in increasing order, as open intervals with
// non-root endpoints (adjacent ones may share an endpoint). Exact. Exponential only in the bit size of root separation (practically
// O(n^4 L^2) for degree n, coefficient size L).
std::vector<RootInterval> isolate_real_roots(const UPoly& p);

// Shrinks r (a root of p) until its width is at most 2^-bits (or it is exact).
void refine_root(const UPoly& p, RootInterval& r, int bits);

// The sign (-1, 0, 1) of g at the root of p isolated by r; refines r as needed. Exact.
int sign_at_root(const UPoly& p, RootInterval& r, const UPoly& g);

}  // namespace snowglobe::solver
