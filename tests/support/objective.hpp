#pragma once
// The distance objective of a solver problem, evaluated directly in double precision:
// what sampling oracles compare the optimizer's certified answers against.

#include <algorithm>
#include <cmath>

#include <snowglobe/solver/problem.hpp>

namespace snowglobe::testing {

inline double min_distance(const solver::Problem& p, const solver::Vec3& x) {
  double best = INFINITY;
  for (const auto& s : p.sites()) best = std::min(best, std::hypot(x[0] - s[0], x[1] - s[1], x[2] - s[2]));
  return best;
}

}  // namespace snowglobe::testing
