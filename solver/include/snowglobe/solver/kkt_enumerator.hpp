#pragma once
// The certified optimizer (DESIGN.md section 4). At an optimum x* of max min_i |x - p_i|
// over closure(S), some active set of k sites (equidistant from x*) and m primitive
// surfaces (x* on them), k + m <= 4, satisfies the KKT conditions; when k + m < 4 the
// gradients are dependent, i.e. x* lies in the affine span of the active sites and ball
// centres plus the span of the halfspace normals. So every combination reduces to
// linear equations (bisector, radical and span planes) and at most one sphere: a point,
// or a line meeting a sphere, whose coordinates lie in Q(sqrt D). Every candidate is
// then checked exactly — feasible (the formula, in the closure), its active distance the
// minimum over all sites — and candidates are compared exactly in Q(sqrt D1, sqrt D2).
//
// Each combination is first solved in double interval arithmetic from the double inputs;
// a decision the intervals cannot make (an interval containing 0) sends the whole
// combination to exact rational arithmetic. The brute-force enumerator tries every
// combination, as the paper states: the reference.
// Candidates with a non-isolated solution set (degenerate combinations) are skipped;
// their optimum, if it is one, is reached through a larger active set.

#include <array>
#include <cstdint>
#include <vector>

#include <snowglobe/solver/problem.hpp>

namespace snowglobe::solver {

struct SolverStats {
  std::uint64_t combinations = 0;  // active sets tried
  std::uint64_t degenerate = 0;    // skipped: no isolated solution inside the bounding ball
  std::uint64_t candidates = 0;    // points found
  std::uint64_t feasible = 0;      // feasible and with a minimal active distance
  std::uint64_t decided_in_double = 0;  // combinations whose every decision the double intervals made
  std::uint64_t escalated = 0;          // combinations the double intervals could not decide
  std::uint64_t decided_in_mpfr = 0;    // ... signs of theirs then decided by MPFR intervals (128, 512 bits)
  std::uint64_t exact_signs = 0;        // ... and signs that needed exact rational arithmetic
  std::uint32_t max_precision_bits = 53;  // the largest interval precision a sign needed (exact_signs: beyond)
  std::uint64_t exact_comparisons = 0;  // objective comparisons decided in Q(sqrt D1, sqrt D2)
  std::uint64_t pruned_surfaces = 0;    // surfaces dropped for not meeting the bounding ball
  std::uint64_t pruned_sites = 0;       // site sets dropped: their Voronoi features miss the bounding ball
  std::uint64_t boxes = 0;              // branch and bound: boxes examined
  std::uint64_t unsupported = 0;        // active sets with a torus surface the interval Newton search left undecided
  std::uint64_t torus_search_boxes = 0; // boxes that search examined (torus active sets have no closed form)
  std::uint64_t unresolved_boxes = 0;   // boxes left with an undecided torus active set, or past the box or exact budget (they bound the optimum)
  double seconds = 0;
};

struct SolverOptions {
  bool exact_only = false;  // skip the double-interval filter (tests compare both)
  // With a torus: boxes examined (branch and bound's and the torus searches') before
  // the ones with an undecided torus active set are left unresolved (they widen the
  // value enclosure; the answer stays certified).
  std::uint64_t torus_box_budget = 400000;
  // ... and the size, relative to the bounding ball's radius, below which such a box
  // is no longer split.
  double torus_leaf = 1e-6;
  // Branch and bound: combinations the double intervals cannot decide that one solve may
  // settle in exact arithmetic. Past it, the leaves left are not enumerated: like the
  // torus's unresolved boxes they only widen the value enclosure, and the best feasible
  // point known answers (SolverResult::approximate). Nearly degenerate problems need it:
  // the forbidden regions of nearly coplanar facets (a thin slab's faces, not axis-parallel)
  // make almost every combination escalate, thousands per solve at tens of microseconds each.
  std::uint64_t exact_budget = UINT64_MAX;
  // Branch and bound: boxes examined, the same way (the boxes left bound the optimum).
  // A feasible region thinner than the leaf size along a direction no axis follows
  // (between nearly coplanar facets not axis-parallel) is otherwise covered by leaves
  // a thousandth of the bounding ball's radius across: millions of boxes.
  std::uint64_t box_budget = UINT64_MAX;
  // Rebuild the optimum exactly even when the double intervals decided it: the point is
  // then the exact optimum rounded to nearest and the value enclosure a few ulps wide
  // (instead of the intervals' enclosure; SolverResult::point). Costs about a tenth of
  // a typical solve.
  bool tight_answer = false;
};

struct SolverResult {
  // Undecided: only with a torus, when no feasible point was found but boxes the torus
  // surface crosses were left (the feasible set, if any, is thinner than the leaf size).
  enum class Status { Optimal, Infeasible, Unbounded, Undecided };
  Status status = Status::Infeasible;
  // The optimum as doubles, inside the region (checked exactly; moved by at most 3 ulps
  // per coordinate to get there, left where it is when no such point is). The exact
  // optimum is rounded to nearest when the combination needed exact arithmetic; when
  // the double intervals decided it, the point is the midpoint of their enclosure of
  // the optimum when that is at most 1e-11 of the bounding ball's scale (radius plus
  // its centre's largest coordinate) per coordinate -- the intervals work in a frame
  // centred at that ball, so typically a few ulps of the coordinates plus 1e-16..1e-13
  // of the radius -- otherwise, or with SolverOptions::tight_answer, the exact optimum
  // is rebuilt and rounded (exact_answer).
  Vec3 point{};
  // Certified enclosure of the optimal value of F: a few ulps wide when exact, the
  // double intervals' width otherwise (relative 1e-15..1e-12 typically).
  double value_lo = 0, value_hi = 0;
  std::vector<int> active_sites;      // the active objective functions (sites or weighted planes)
  std::vector<int> active_primitives;
  // Another combination reached the same value at another point. Among equal optima
  // (decided exactly) the lexicographically smallest point answers, whichever solver
  // and whatever the order of the sites and primitives.
  bool tie = false;
  // Whether point and value come from the exact optimum (rounded point, enclosure a few
  // ulps wide) rather than from the double intervals' enclosure of it.
  bool exact_answer = false;
  // With a torus: active sets with the torus surface have no closed form; interval
  // Newton encloses their KKT points (to a few ulps, but not exactly: such an answer
  // is never exact_answer, and ties with it are not decided exactly but flagged, the
  // enclosure covering both). Where that search stays undecided (singular solutions:
  // tangencies, continua off a symmetry), the optimum may lie in boxes rather than at a
  // KKT point: approximate is set, value_lo/hi still enclose the optimal value, the
  // point is feasible (checked exactly) with F(point) >= value_lo, and the active set
  // may be empty. The width follows SolverOptions::torus_leaf and torus_box_budget.
  bool approximate = false;
  SolverStats stats;
};

// Scale: the three solvers answer the same problem scaled by 2^k (Problem::scaled) with
// the same point and value scaled, bit for bit; a problem whose bounding ball's radius
// is outside 2^-32..2^32 is solved at unit size (scaled exactly) for that reason.

// Tries every combination of <= 4 active functions and surfaces. Exact; O(C(n + m, 4))
// candidates for n sites and m primitives. Active sets with a torus surface are solved
// by interval Newton in the bounding ball's box; when one stays undecided, the answer
// is solve_branch_and_bound's. (solve_pruned hands problems with a torus to
// solve_branch_and_bound.)
SolverResult solve_brute_force(const Problem& problem, const SolverOptions& options = {});

// The production path, same answer: active site sets restricted to the faces of the
// problem's Delaunay tets (brute force when it has none), each set's surfaces to those
// meeting a ball that covers its Voronoi feature (the hull of the circumcentres around
// the face, when bounded) and the region's bounding ball; sets whose feature misses that
// ball, or whose sites' cells do, are dropped.
SolverResult solve_pruned(const Problem& problem, const SolverOptions& options = {});

// Spatial branch and bound in front of the same certified enumeration: boxes of the
// region's bounding ball are split best-first while their upper bound on F (plain
// doubles with a sound rounding margin) can beat the incumbent; in each surviving small
// box, only the sites that can be nearest there and the surfaces that cross it are
// enumerated -- and of those, only the surfaces of the region's conjuncts not already
// certainly satisfied on the box. The optimum lies in a surviving box with its whole
// active set local to it, so the answer is the same. Feasible box centres bound the
// optimum from below, and candidates certainly under that bound are dropped unexamined.
// Every box first shrinks to the bounding box of its part inside the region's "inside a
// ball / halfspace" conjuncts (outward-rounded, so no feasible point is lost). A box no
// surface crosses lies in the region's interior, where an optimum needs four active
// functions: only 4-subsets of its sites are tried there (the stationary points of fewer
// are not local maxima in space).
SolverResult solve_branch_and_bound(const Problem& problem, const SolverOptions& options = {});

}  // namespace snowglobe::solver
