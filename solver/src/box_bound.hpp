// A second-order upper bound on the score over a box, for the branch and bound.
//
// The single-site bounds of branch_and_bound.cpp exceed the best score in a box by the
// order of its size times the distances, so near a constrained optimum a dozen boxes of
// every size survive down to the leaves. Linearising every nearby site's squared
// distance and every constraint surface at the box centre leaves a small linear
// programme, max t subject to t <= the linearised distances and the linearised
// constraints over the box, whose optimum exceeds the best score by the order of the
// box's size squared. Its dual multipliers are what is used: for any multipliers
// lambda_i >= 0 (sites) and mu_j >= 0 (constraints h_j <= 0 at feasible points),
//
//   min_i |x - p_i|^2 <= (sum_i lambda_i |x - p_i|^2 - sum_j mu_j h_j(x)) / sum_i lambda_i
//
// at every feasible x, and the right side is a quadratic with an isotropic Hessian whose
// maximum over the box is found axis by axis. So the linear programme may be solved
// loosely, in plain doubles: the bound is evaluated from its multipliers with the exact
// (quadratic) constraint functions and a rounding margin, and is rigorous whatever the
// multipliers are. A primal-infeasible programme yields multipliers of the constraints
// alone whose combination is negative on the whole box: then the box holds no feasible
// point.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace snowglobe::solver::detail {

// One constraint every feasible point of a box satisfies (read off the formula by the
// caller), closed: inside or outside the ball |x - v| <= s, below (n.x <= s) or above
// (n.x >= s) the plane with normal v.
struct BoxLiteral {
  enum class Kind : std::uint8_t { InsideBall, OutsideBall, BelowPlane, AbovePlane };
  Kind kind;
  double v[3];
  double s;
};

struct BoxBound {
  bool empty = false;  // certainly no point of the box satisfies every literal
  double ub = 0;       // when not empty: >= min_i |x - p_i|^2 at every such point (may be +inf)
  // When not empty: the linear programme's last vertex, clamped to the box -- where the
  // linearised score peaks, a guess at the box's best point (nothing about it is certain).
  double x[3] = {0, 0, 0};
};

// The scratch of one evaluation, kept by the caller so that a solve's boxes allocate
// nothing.
class BoxBounder {
 public:
  // The bound over the box [lo, hi] for the sites (X[i], Y[i], Z[i]), i < n (n >= 1),
  // and the literals. Rigorous in floating point for finite inputs (the margin covers
  // the rounding of every operation); plain-double cost O((n + literals) * pivots), a
  // few pivots of a 4-variable dual simplex, at most kMaxPivots.
  BoxBound bound(const double lo[3], const double hi[3], const double* X, const double* Y, const double* Z,
                 std::size_t n, std::span<const BoxLiteral> literals);

  static constexpr int kMaxPivots = 24;

 private:
  // Row r of the programme in the variables (y, t), y = x - centre: a.(y, t) <= b.
  struct Row {
    double a[4];
    double b;
    double inv_norm;
  };
  std::vector<Row> rows_;  // sites, then literals
  std::vector<std::pair<std::size_t, double>> certificate_;
};

}  // namespace snowglobe::solver::detail
