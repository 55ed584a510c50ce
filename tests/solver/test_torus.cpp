// Spindle-torus constraints (issue 4): the exact membership test against the angle
// definition, analytic optima on the torus surface (a continuum, off-axis sites),
// branch and bound against brute force (each solving the torus active sets by interval
// Newton, in leaf boxes and in the whole bounding box), the torus left inactive,
// infeasible and random instances against dense sampling — the answer's enclosure must
// hold every sampled value, and the answer's point must be feasible (checked exactly)
// with a value inside it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include <snowglobe/solver/kkt_enumerator.hpp>
#include <snowglobe/solver/problem_io.hpp>

#include "support/objective.hpp"
#include "support/random.hpp"

namespace ss = snowglobe::solver;
namespace st = snowglobe::testing;
using Status = ss::SolverResult::Status;

namespace {

using st::min_distance;

// The angle under which ab is seen from x.
double angle(const ss::Vec3& a, const ss::Vec3& b, const ss::Vec3& x) {
  const double u[3] = {a[0] - x[0], a[1] - x[1], a[2] - x[2]}, v[3] = {b[0] - x[0], b[1] - x[1], b[2] - x[2]};
  const double c = (u[0] * v[0] + u[1] * v[1] + u[2] * v[2]) /
                   std::sqrt((u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]));
  return std::acos(std::clamp(c, -1.0, 1.0));
}

void check_answer(const ss::Problem& p, const ss::SolverResult& r) {
  ASSERT_EQ(r.status, Status::Optimal);
  EXPECT_TRUE(p.contains_point(r.point)) << "the answer's point is not feasible (approximate: " << r.approximate << ")";
  const double f = min_distance(p, r.point);
  EXPECT_GE(f, r.value_lo * (1 - 1e-12));
  EXPECT_LE(f, r.value_hi * (1 + 1e-12));
  EXPECT_LE(r.value_lo, r.value_hi);
}

}  // namespace

TEST(Torus, MembershipIsTheAngleLocus) {
  st::Rng rng(st::test_seed(41));
  int inside = 0, checked = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const ss::Vec3 a{rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)};
    const ss::Vec3 b{rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)};
    const double l = std::hypot(b[0] - a[0], b[1] - a[1], b[2] - a[2]);
    const double r = l * rng.uniform(0.51, 3.0);
    ss::Problem p;
    const int t = p.add_spindle_torus(a, b, r);
    const double theta = std::asin(l / (2 * r));
    for (int i = 0; i < 400; ++i) {
      const ss::Vec3 x{rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-3, 3)};
      const double phi = angle(a, b, x);
      if (std::fabs(phi - theta) < 1e-9) continue;
      ++checked;
      const int sign = p.primitive_sign(t, x);
      EXPECT_EQ(sign, phi > theta ? -1 : 1) << "trial " << trial << " point " << i;
      inside += sign < 0;
    }
  }
  EXPECT_GT(inside, 1000);
  EXPECT_GT(checked - inside, 1000);
  // The spindle's tips are on the surface.
  ss::Problem p;
  const int t = p.add_spindle_torus({0, 0, 0}, {1, 0, 0}, 0.75);
  EXPECT_EQ(p.primitive_sign(t, {0, 0, 0}), 0);
  EXPECT_EQ(p.primitive_sign(t, {1, 0, 0}), 0);
  EXPECT_EQ(p.primitive_sign(t, {0.5, 0, 0}), -1);
  EXPECT_THROW(p.add_spindle_torus({0, 0, 0}, {1, 0, 0}, 0.5), std::invalid_argument);
  EXPECT_THROW(p.add_spindle_torus({0, 0, 0}, {0, 0, 0}, 1.0), std::invalid_argument);
}

TEST(Torus, FarthestPointFromTheAxisMidpoint) {
  // A site at the midpoint of ab: every point of the torus's equator circle, at s + r,
  // is optimal -- a continuum on the torus surface, answered by one representative.
  ss::Problem p;
  p.add_site({0, 0, 0});
  const double r = 1.4, s = std::sqrt(r * r - 0.25);
  const int ball = p.add_ball({0, 0, 0}, 3.0);
  const int torus = p.add_spindle_torus({-0.5, 0, 0}, {0.5, 0, 0}, r);
  p.set_feasible_region(p.all_of({p.inside(ball), p.inside(torus)}));
  for (auto solve : {ss::solve_branch_and_bound, ss::solve_brute_force, ss::solve_pruned}) {
    const ss::SolverResult res = solve(p, {});
    check_answer(p, res);
    EXPECT_FALSE(res.approximate);
    EXPECT_FALSE(res.exact_answer);  // interval Newton: no exact form
    EXPECT_LE(res.value_lo, s + r);
    EXPECT_GE(res.value_hi, s + r);
    EXPECT_LT(res.value_hi - res.value_lo, 1e-12 * (s + r));
    EXPECT_EQ(res.active_primitives, std::vector<int>{torus});
  }
}

TEST(Torus, FarthestPointFromAnOffAxisSite) {
  // The farthest point of the union of balls of radius r centred on the circle C
  // (radius s about the axis, in the bisector plane) from p: |p - c| + r for the point c
  // of C farthest from p, i.e. sqrt(h² + (q + s)²) + r with h, q p's axial and radial
  // offsets from the midpoint. A k = 1 stationary point on the torus.
  for (const ss::Vec3 p0 : {ss::Vec3{0.2, 0.3, 0.0}, ss::Vec3{-0.1, 0.05, 0.4}, ss::Vec3{0.3, -0.2, -0.25}}) {
    ss::Problem p;
    p.add_site(p0);
    const double r = 0.9, s = std::sqrt(r * r - 0.25);
    const int ball = p.add_ball({0, 0, 0}, 4.0);
    const int torus = p.add_spindle_torus({-0.5, 0, 0}, {0.5, 0, 0}, r);
    p.set_feasible_region(p.all_of({p.inside(ball), p.inside(torus)}));
    const double h = p0[0], q = std::hypot(p0[1], p0[2]);
    const double expected = std::sqrt(h * h + (q + s) * (q + s)) + r;
    for (auto solve : {ss::solve_branch_and_bound, ss::solve_brute_force}) {
      const ss::SolverResult res = solve(p, {});
      check_answer(p, res);
      EXPECT_FALSE(res.approximate);
      EXPECT_LE(res.value_lo, expected * (1 + 1e-14));
      EXPECT_GE(res.value_hi, expected * (1 - 1e-14));
      EXPECT_LT(res.value_hi - res.value_lo, 1e-12 * expected);
    }
  }
}

TEST(Torus, BranchAndBoundEqualsBruteForce) {
  // Random sites, a picking-like ball, the torus inside or outside, and forbidden-like
  // pieces (outside a ball, a halfspace): every shape of torus active set, with the
  // interval Newton search in leaf boxes (branch and bound) and in the whole bounding
  // box (brute force). Weighted-plane objectives too.
  st::Rng rng(st::test_seed(43));
  const long instances = st::scaled(60);
  int compared = 0, approximate = 0, on_torus = 0, fell_back = 0;
  for (long inst = 0; inst < instances; ++inst) {
    ss::Problem p;
    const bool planes = inst % 5 == 4;
    const int n = static_cast<int>(rng.integer(2, 5));
    for (int i = 0; i < n; ++i) {
      if (planes) {
        const double th = rng.uniform(0, 6.28), ph = rng.uniform(-1.5, 1.5);
        p.add_weighted_plane({std::cos(th) * std::cos(ph), std::sin(th) * std::cos(ph), std::sin(ph)}, rng.uniform(-0.5, 0.5),
                             rng.uniform(0.5, 2.0));
      } else {
        p.add_site({rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)});
      }
    }
    const ss::Vec3 a{rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5)};
    const ss::Vec3 b{rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5)};
    const double l = std::hypot(b[0] - a[0], b[1] - a[1], b[2] - a[2]);
    const int ball = p.add_ball({rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3)}, rng.uniform(0.4, 1.0));
    const int torus = p.add_spindle_torus(a, b, l * rng.uniform(0.55, 1.5));
    std::vector<int> region{p.inside(ball), inst % 3 == 2 ? p.outside(torus) : p.inside(torus)};
    if (inst % 2 == 1) {
      region.push_back(p.outside(p.add_ball({rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5)},
                                            rng.uniform(0.1, 0.4))));
    }
    if (inst % 4 == 3) {
      const double th = rng.uniform(0, 6.28);
      region.push_back(p.inside(p.add_halfspace({std::cos(th), std::sin(th), 0.3}, rng.uniform(-0.1, 0.3))));
    }
    p.set_feasible_region(p.all_of(region));
    const ss::SolverResult fast = ss::solve_branch_and_bound(p), brute = ss::solve_brute_force(p);
    ASSERT_EQ(fast.status, brute.status) << "instance " << inst;
    if (fast.status != Status::Optimal) continue;
    ++compared;
    fell_back += brute.stats.boxes > 0;  // brute force handed an undecided torus active set to branch and bound
    approximate += fast.approximate || brute.approximate;
    on_torus += std::find(fast.active_primitives.begin(), fast.active_primitives.end(), torus) != fast.active_primitives.end();
    EXPECT_LE(fast.value_lo, brute.value_hi) << "instance " << inst;
    EXPECT_LE(brute.value_lo, fast.value_hi) << "instance " << inst;
    EXPECT_TRUE(p.contains_point(fast.point)) << "instance " << inst;
    EXPECT_TRUE(p.contains_point(brute.point)) << "instance " << inst;
  }
  std::printf("seed %llu: %d instances compared, %d optima on the torus, %d approximate, %d brute force answers by branch and bound\n",
              static_cast<unsigned long long>(st::test_seed(43)), compared, on_torus, approximate, fell_back);
  EXPECT_LE(fell_back, compared / 10);
  EXPECT_GE(compared, instances / 2);
  EXPECT_GE(on_torus, compared / 5);
  EXPECT_LE(approximate, compared / 10);
}

TEST(Torus, InactiveTorusChangesNothing) {
  // The region (a small ball) lies inside the torus: the exact answer without it.
  ss::Problem with, without;
  for (ss::Problem* p : {&with, &without}) {
    p->add_site({0, 0, 0.1});
    p->add_site({0.1, 0.05, 0});
  }
  const int b1 = with.add_ball({0, 0.8, 0}, 0.3), t = with.add_spindle_torus({-0.5, 0, 0}, {0.5, 0, 0}, 1.4);
  with.set_feasible_region(with.all_of({with.inside(b1), with.inside(t)}));
  without.set_feasible_region(without.inside(without.add_ball({0, 0.8, 0}, 0.3)));
  const ss::SolverResult a = ss::solve_branch_and_bound(with), b = ss::solve_branch_and_bound(without);
  check_answer(with, a);
  EXPECT_FALSE(a.approximate);
  EXPECT_EQ(a.point, b.point);
  EXPECT_EQ(a.value_lo, b.value_lo);
  EXPECT_EQ(a.value_hi, b.value_hi);
}

TEST(Torus, OutsideTheTorusAndInfeasible) {
  // Outside the torus but inside a ball around it: the optimum is exact when the torus
  // is not active there.
  ss::Problem p;
  p.add_site({0, 0, 0});
  const int ball = p.add_ball({0, 0, 0}, 1.0), torus = p.add_spindle_torus({-0.5, 0, 0}, {0.5, 0, 0}, 0.6);
  p.set_feasible_region(p.all_of({p.inside(ball), p.outside(torus)}));
  const ss::SolverResult r = ss::solve_branch_and_bound(p);
  check_answer(p, r);
  EXPECT_NEAR(r.value_lo, 1.0, 1e-12);
  // A torus far from the ball: nothing is feasible.
  ss::Problem q;
  q.add_site({0, 0, 0});
  const int b2 = q.add_ball({0, 0, 0}, 1.0), t2 = q.add_spindle_torus({5, 0, 0}, {6, 0, 0}, 0.6);
  q.set_feasible_region(q.all_of({q.inside(b2), q.inside(t2)}));
  EXPECT_EQ(ss::solve_branch_and_bound(q).status, Status::Infeasible);
}

TEST(Torus, RandomInstancesAgainstDenseSampling) {
  st::Rng rng(st::test_seed(42));
  const long instances = st::scaled(30);
  int approximate = 0;
  for (long inst = 0; inst < instances; ++inst) {
    ss::Problem p;
    const int n = static_cast<int>(rng.integer(2, 8));
    for (int i = 0; i < n; ++i) p.add_site({rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)});
    const ss::Vec3 a{rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5)};
    const ss::Vec3 b{rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5)};
    const double l = std::hypot(b[0] - a[0], b[1] - a[1], b[2] - a[2]);
    const int ball = p.add_ball({rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3)}, rng.uniform(0.4, 1.0));
    const int torus = p.add_spindle_torus(a, b, l * rng.uniform(0.55, 1.5));
    p.set_feasible_region(p.all_of({p.inside(ball), p.inside(torus)}));
    const ss::SolverResult r = ss::solve_branch_and_bound(p);
    if (r.status != Status::Optimal) {
      EXPECT_EQ(r.status, Status::Infeasible) << "instance " << inst;
      continue;
    }
    check_answer(p, r);
    approximate += r.approximate;
    // No sample of the feasible set beats the enclosure's upper end.
    const ss::Primitive& bp = p.primitives()[static_cast<std::size_t>(ball)];
    for (int i = 0; i < 3000; ++i) {
      const ss::Vec3 x{bp.v[0] + bp.s * rng.uniform(-1, 1), bp.v[1] + bp.s * rng.uniform(-1, 1),
                       bp.v[2] + bp.s * rng.uniform(-1, 1)};
      if (!p.contains_point(x)) continue;
      EXPECT_LE(min_distance(p, x), r.value_hi * (1 + 1e-12)) << "instance " << inst << " sample " << i;
    }
  }
  std::printf("%d of %ld answers approximate (optimum possibly on the torus surface)\n", approximate, instances);
}

TEST(Torus, ProblemFormat) {
  const ss::Problem p = ss::parse_problem(
      "site 0 0 0\n"
      "ball B 0 0 0 3\n"
      "torus T -0.5 0 0 0.5 0 0 1.4\n"
      "region and(inside(B), inside(T))\n");
  ASSERT_EQ(p.primitives().size(), 2u);
  EXPECT_EQ(p.primitives()[1].kind, ss::Primitive::Kind::Torus);
  EXPECT_TRUE(p.has_torus());
  try {
    ss::parse_problem("site 0 0 0\ntorus T 0 0 0 1 0 0 0.4\n");
    FAIL() << "a generating radius below half the axis must be refused";
  } catch (const ss::ProblemParseError& e) {
    EXPECT_EQ(e.line(), 2u);
  }
}

// The radius bound is exact: half the axis (here |ab| = 5) is refused, the next double
// above it accepted, though the two differ by far less than the double filter's margin.
TEST(Torus, RadiusBoundIsExact) {
  for (const ss::Vec3& b : {ss::Vec3{3, 4, 0}, ss::Vec3{0, 3, 4}, ss::Vec3{1, 0, 0}}) {
    const double half = 0.5 * std::sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
    ss::Problem p;
    EXPECT_THROW(p.add_spindle_torus({0, 0, 0}, b, half), std::invalid_argument);
    EXPECT_THROW(p.add_spindle_torus({0, 0, 0}, b, std::nextafter(half, 0.0)), std::invalid_argument);
    EXPECT_NO_THROW(p.add_spindle_torus({0, 0, 0}, b, std::nextafter(half, 10.0)));
  }
  ss::Problem p;
  EXPECT_THROW(p.add_spindle_torus({1, 2, 3}, {1, 2, 3}, 1.0), std::invalid_argument);
  EXPECT_THROW(p.add_spindle_torus({0, 0, 0}, {1, 0, 0}, std::nan("")), std::invalid_argument);
}
