#pragma once
// Polynomial families for the root-isolation tests.

#include <snowglobe/solver/polynomial.hpp>

namespace snowglobe::testing {

// Mignotte-type x^n - 2 (a x - 1)^2: two real roots within about a^-(n+2)/2 of 1/a.
inline solver::UPoly mignotte(int n, long a) {
  std::vector<solver::Integer> c(static_cast<std::size_t>(n) + 1, 0);
  c[static_cast<std::size_t>(n)] = 1;
  c[2] -= 2 * a * a;
  c[1] += 4 * a;
  c[0] -= 2;
  return solver::UPoly(c);
}

}  // namespace snowglobe::testing
