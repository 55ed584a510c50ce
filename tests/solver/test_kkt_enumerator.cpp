// The brute-force KKT enumerator: analytic optima, infeasible and unbounded problems,
// degenerate configurations, and random snow-globe-like instances against dense
// sampling of the feasible set (no sample may beat the certified optimum).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <thread>
#include <utility>

#include <snowglobe/core/delaunay.hpp>
#include <snowglobe/solver/kkt_enumerator.hpp>
#include <snowglobe/solver/number.hpp>

#include "support/objective.hpp"
#include "support/random.hpp"

namespace ss = snowglobe::solver;
namespace st = snowglobe::testing;
using Status = ss::SolverResult::Status;

namespace {

using st::min_distance;

// Feasibility at a sample point in double precision (a sample a rounding error outside
// the region only moves the value by that much, far below the test tolerance).
bool feasible(const ss::Problem& p, const ss::Vec3& x) {
  std::vector<int> signs;
  for (const auto& pr : p.primitives()) {
    double g;
    if (pr.kind == ss::Primitive::Kind::Ball) {
      g = std::pow(x[0] - pr.v[0], 2) + std::pow(x[1] - pr.v[1], 2) + std::pow(x[2] - pr.v[2], 2) - pr.s * pr.s;
    } else {
      g = pr.v[0] * x[0] + pr.v[1] * x[1] + pr.v[2] * x[2] - pr.s;
    }
    signs.push_back(g < 0 ? -1 : (g > 0 ? 1 : 0));
  }
  return p.contains(signs);
}

}  // namespace

TEST(KktEnumerator, AntipodeOfASinglePointInABall) {
  ss::Problem p;
  p.add_site({0.3, 0, 0});
  p.set_feasible_region(p.inside(p.add_ball({0, 0, 0}, 1.0)));
  // The default answer comes from the double intervals; tight_answer rebuilds it exactly.
  const ss::SolverResult loose = ss::solve_brute_force(p);
  ASSERT_EQ(loose.status, Status::Optimal);
  EXPECT_NEAR(loose.point[0], -1.0, 1e-13);
  EXPECT_NEAR(loose.point[1], 0.0, 1e-13);
  EXPECT_LE(loose.value_lo, 1.3);
  EXPECT_GE(loose.value_hi, 1.3);
  EXPECT_LT(loose.value_hi - loose.value_lo, 1e-12);
  ss::SolverOptions tight;
  tight.tight_answer = true;
  const ss::SolverResult r = ss::solve_brute_force(p, tight);
  ASSERT_EQ(r.status, Status::Optimal);
  EXPECT_DOUBLE_EQ(r.point[0], -1.0);
  EXPECT_DOUBLE_EQ(r.point[1], 0.0);
  EXPECT_LE(r.value_lo, 1.3);
  EXPECT_GE(r.value_hi, 1.3);
  EXPECT_LT(r.value_hi - r.value_lo, 1e-15);
  EXPECT_EQ(r.active_sites.size(), 1u);
  EXPECT_EQ(r.active_primitives.size(), 1u);
  EXPECT_FALSE(r.tie);
}

TEST(KktEnumerator, CentreOfABallAmongSymmetricPoints) {
  // Six cospherical sites: the optimum (the centre, value 1) is reached by many
  // combinations, all at the same point, so it is not a tie.
  ss::Problem p;
  for (int k = 0; k < 3; ++k)
    for (double s : {-1.0, 1.0}) {
      ss::Vec3 v{0, 0, 0};
      v[static_cast<std::size_t>(k)] = s;
      p.add_site(v);
    }
  p.set_feasible_region(p.inside(p.add_ball({0, 0, 0}, 0.5)));
  const ss::SolverResult r = ss::solve_brute_force(p);
  ASSERT_EQ(r.status, Status::Optimal);
  for (double c : r.point) EXPECT_EQ(c, 0.0);
  EXPECT_LE(r.value_lo, 1.0);
  EXPECT_GE(r.value_hi, 1.0);
  EXPECT_FALSE(r.tie);
  EXPECT_GT(r.stats.degenerate, 0u) << "cospherical sites make some combinations degenerate";
}

TEST(KktEnumerator, TwoPointsAndAHalfspace) {
  // Sites at (+-1, 0, 0), region: unit ball around (0, 0, 0) and z <= 0.25. Every
  // point of the circle x = 0, y² + z² = 1 below z = 0.25 is optimal (value sqrt 2):
  // a continuum of optima, reported as a tie.
  ss::Problem p;
  p.add_site({-1, 0, 0});
  p.add_site({1, 0, 0});
  const int ball = p.add_ball({0, 0, 0}, 1.0), half = p.add_halfspace({0, 0, 1}, 0.25);
  p.set_feasible_region(p.all_of({p.inside(ball), p.inside(half)}));
  const ss::SolverResult r = ss::solve_brute_force(p);
  ASSERT_EQ(r.status, Status::Optimal);
  EXPECT_EQ(r.point[0], 0.0);
  EXPECT_NEAR(std::hypot(r.point[1], r.point[2]), 1.0, 1e-15);
  EXPECT_LE(r.point[2], 0.25);
  EXPECT_NEAR(r.value_lo, std::sqrt(2.0), 1e-15);
  EXPECT_TRUE(r.tie);
}

TEST(KktEnumerator, BranchAndBoundOnTiesAndPlateaus) {
  // The continuum of optima of TwoPointsAndAHalfspace, and the cospherical centre.
  ss::Problem p;
  p.add_site({-1, 0, 0});
  p.add_site({1, 0, 0});
  const int ball = p.add_ball({0, 0, 0}, 1.0), half = p.add_halfspace({0, 0, 1}, 0.25);
  p.set_feasible_region(p.all_of({p.inside(ball), p.inside(half)}));
  const ss::SolverResult r = ss::solve_branch_and_bound(p);
  ASSERT_EQ(r.status, Status::Optimal);
  EXPECT_NEAR(r.value_lo, std::sqrt(2.0), 1e-15);
  EXPECT_TRUE(r.tie);
  ss::Problem q;
  for (int k = 0; k < 3; ++k)
    for (double s : {-1.0, 1.0}) {
      ss::Vec3 v{0, 0, 0};
      v[static_cast<std::size_t>(k)] = s;
      q.add_site(v);
    }
  q.set_feasible_region(q.inside(q.add_ball({0, 0, 0}, 0.5)));
  const ss::SolverResult c = ss::solve_branch_and_bound(q);
  ASSERT_EQ(c.status, Status::Optimal);
  for (double x : c.point) EXPECT_EQ(x, 0.0);
  EXPECT_FALSE(c.tie);
  std::printf("[ bnb      ] plateau: %llu boxes; centre: %llu boxes\n", static_cast<unsigned long long>(r.stats.boxes),
              static_cast<unsigned long long>(c.stats.boxes));
}

TEST(KktEnumerator, EqualOptimaAnswerTheSmallestPoint) {
  // Two sites on the z axis in the cube [-1, 1]³ (inside a ball of radius 2, which
  // bounds it for the solvers): the farthest points are the four
  // corners (+-1, +-1, 0) of the bisector plane, at distance sqrt 3. Every solver, for
  // every order of the halfspaces, answers the lexicographically smallest, (-1, -1, 0).
  const std::array<std::array<double, 4>, 6> faces{{{1, 0, 0, 1}, {-1, 0, 0, 1}, {0, 1, 0, 1}, {0, -1, 0, 1}, {0, 0, 1, 1}, {0, 0, -1, 1}}};
  std::array<int, 6> order{0, 1, 2, 3, 4, 5};
  int orders = 0;
  do {
    if (++orders % 37 != 1) continue;  // a spread of the 720 orders
    ss::Problem p;
    p.add_site({0, 0, 1});
    p.add_site({0, 0, -1});
    std::vector<int> in{p.inside(p.add_ball({0, 0, 0}, 2.0))};  // the solvers need a bounding ball
    for (int f : order) {
      const auto& h = faces[static_cast<std::size_t>(f)];
      in.push_back(p.inside(p.add_halfspace({h[0], h[1], h[2]}, h[3])));
    }
    p.set_feasible_region(p.all_of(in));
    for (const ss::SolverResult& r : {ss::solve_branch_and_bound(p), ss::solve_brute_force(p), ss::solve_pruned(p)}) {
      ASSERT_EQ(r.status, Status::Optimal);
      EXPECT_EQ(r.point, (ss::Vec3{-1, -1, 0}));
      EXPECT_TRUE(r.tie);
      EXPECT_NEAR(r.value_lo, std::sqrt(3.0), 1e-15);
    }
  } while (std::next_permutation(order.begin(), order.end()));
}

TEST(KktEnumerator, InfeasibleAndUnboundedProblems) {
  ss::Problem empty;
  empty.add_site({0, 0, 0});
  const int inner = empty.add_ball({0, 0, 0}, 1.0), outer = empty.add_ball({0, 0, 0}, 2.0);
  empty.set_feasible_region(empty.all_of({empty.inside(inner), empty.outside(outer)}));
  EXPECT_EQ(ss::solve_brute_force(empty).status, Status::Infeasible);

  ss::Problem open;
  open.add_site({0, 0, 0});
  open.set_feasible_region(open.outside(open.add_ball({0, 0, 0}, 1.0)));
  EXPECT_EQ(ss::solve_brute_force(open).status, Status::Unbounded);
}

TEST(KktEnumerator, TangentBallsOptimumOnTheBoundary) {
  // Inside the unit ball and outside a ball tangent to it at (1, 0, 0); one site at
  // (0.5, 0, 0): the farthest feasible point is (-1, 0, 0).
  ss::Problem p;
  p.add_site({0.5, 0, 0});
  const int a = p.add_ball({0, 0, 0}, 1.0), b = p.add_ball({2, 0, 0}, 1.0);
  p.set_feasible_region(p.all_of({p.inside(a), p.outside(b)}));
  const ss::SolverResult r = ss::solve_brute_force(p);
  ASSERT_EQ(r.status, Status::Optimal);
  EXPECT_DOUBLE_EQ(r.point[0], -1.0);
  EXPECT_NEAR(r.value_lo, 1.5, 1e-15);
}

// A random snow-globe-like instance: sites, two balls (snow globe and picking
// region), and 0-2 forbidden regions (lens xor cut by a slab).
ss::Problem random_instance(st::Rng& rng, long k, int sites, ss::Vec3& c, double& R, int max_forbidden = 2) {
  ss::Problem p;
  for (int i = 0; i < sites; ++i) p.add_site({rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)});
  c = {rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3)};
  R = rng.uniform(0.4, 1.0);
  const int globe = p.add_ball(c, R);
  const int pick = p.add_ball({c[0] + rng.uniform(-0.2, 0.2), c[1], c[2]}, R * rng.uniform(0.7, 1.2));
  std::vector<int> all{p.inside(globe), p.inside(pick)};
  for (int f = 0; f < static_cast<int>(k % (max_forbidden + 1)); ++f) {
    const ss::Vec3 n0{rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)};
    const double h = rng.uniform(0.05, 0.3), len = std::hypot(n0[0], n0[1], n0[2]);
    const ss::Vec3 q{rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5)};
    const ss::Vec3 u{n0[0] / len, n0[1] / len, n0[2] / len};
    const double rr = rng.uniform(0.3, 0.8);
    all.push_back(p.negation(p.forbidden_region({q[0] + h * u[0], q[1] + h * u[1], q[2] + h * u[2]}, rr,
                                                {q[0] - h * u[0], q[1] - h * u[1], q[2] - h * u[2]}, rr, u,
                                                u[0] * q[0] + u[1] * q[1] + u[2] * q[2], rng.uniform(0.05, 0.2))));
  }
  p.set_feasible_region(p.all_of(all));
  return p;
}

void expect_same(const ss::SolverResult& a, const ss::SolverResult& b, long k, const char* what) {
  ASSERT_EQ(a.status, b.status) << what << ", instance " << k;
  if (a.status != Status::Optimal) return;
  ASSERT_TRUE(a.value_lo <= b.value_hi && b.value_lo <= a.value_hi) << what << ", instance " << k << ": enclosures "
                                                                    << a.value_lo << " " << b.value_lo;
  ASSERT_EQ(a.tie, b.tie) << what << ", instance " << k;
  if (!a.tie) {
    for (std::size_t i = 0; i < 3; ++i) ASSERT_NEAR(a.point[i], b.point[i], 1e-12) << what << ", instance " << k;
  }
}

// Problem::primitive_sign decides balls and halfspaces with floating-point expansions;
// rational arithmetic is the oracle, on points within a few ulps of the surfaces (the
// only ones where the sign is hard), exact zeros, and coordinates of mixed magnitude.
// Problem::holds (signs on demand, short circuits, sides of zeros tried as met) against
// Problem::contains (all signs, every side of every zero): random formulas over a few
// primitives, repeated leaves, nested negations, and up to six zeros.
TEST(KktEnumerator, LazyFormulaEvaluationAgreesWithContains) {
  st::Rng rng(st::test_seed(4213));
  const long formulas = st::scaled(2000);
  long asked = 0, total = 0, true_count = 0;
  for (long k = 0; k < formulas; ++k) {
    ss::Problem p;
    const int np = 3 + static_cast<int>(k % 8);
    for (int j = 0; j < np; ++j) p.add_ball({rng.uniform(-1, 1), 0, 0}, 0.5);
    // A random tree, built bottom-up from leaves.
    std::vector<int> pool;
    for (int j = 0; j < np; ++j) pool.push_back(rng.uniform(0, 1) < 0.5 ? p.inside(j) : p.outside(j));
    for (int step = 0; step < 6 + static_cast<int>(k % 10); ++step) {
      const double r = rng.uniform(0, 1);
      const int a = pool[static_cast<std::size_t>(rng.uniform(0, 1) * static_cast<double>(pool.size())) % pool.size()];
      const int b = pool[static_cast<std::size_t>(rng.uniform(0, 1) * static_cast<double>(pool.size())) % pool.size()];
      const int c = static_cast<int>(rng.uniform(0, np)) % np;
      pool.push_back(r < 0.35 ? p.all_of({a, b, rng.uniform(0, 1) < 0.5 ? p.inside(c) : p.outside(c)})
                     : r < 0.7 ? p.any_of({a, b})
                               : p.negation(a));
    }
    p.set_feasible_region(pool.back());
    for (int trial = 0; trial < 8; ++trial) {
      std::vector<int> signs(static_cast<std::size_t>(np));
      for (int& s : signs) s = rng.uniform(0, 1) < 0.5 ? -1 : 1;
      const int zeros = static_cast<int>(rng.uniform(0, 7));
      for (int z = 0; z < zeros; ++z) signs[static_cast<std::size_t>(rng.uniform(0, np)) % signs.size()] = 0;
      std::vector<char> seen(signs.size(), 0);
      const bool lazy = p.holds([&](int j) {
        seen[static_cast<std::size_t>(j)] = 1;
        return signs[static_cast<std::size_t>(j)];
      });
      ASSERT_EQ(lazy, p.contains(signs)) << "formula " << k << ", trial " << trial;
      for (char c : seen) asked += c;
      total += np;
      true_count += lazy;
    }
  }
  std::printf("[ lazy     ] %ld formulas x 8 sign vectors: %ld true, %.0f%% of the signs asked\n", formulas, true_count,
              100.0 * static_cast<double>(asked) / static_cast<double>(total));
  EXPECT_GT(true_count, formulas);  // both outcomes are exercised
  EXPECT_LT(true_count, 7 * formulas);
}

TEST(KktEnumerator, PrimitiveSignsAgreeWithRationals) {
  st::Rng rng(st::test_seed(4208));
  auto rational_sign = [](const ss::Primitive& q, const ss::Vec3& x) {
    ss::Rational g;
    if (q.kind == ss::Primitive::Kind::Ball) {
      g = -ss::to_rational(q.s) * ss::to_rational(q.s);
      for (int k = 0; k < 3; ++k) {
        const ss::Rational d = ss::to_rational(x[k]) - ss::to_rational(q.v[k]);
        g += d * d;
      }
    } else {
      g = -ss::to_rational(q.s);
      for (int k = 0; k < 3; ++k) g += ss::to_rational(q.v[k]) * ss::to_rational(x[k]);
    }
    return g.sign() < 0 ? -1 : (g.sign() > 0 ? 1 : 0);
  };
  long zeros = 0, total = 0;
  const long rounds = st::scaled(4000);
  for (long k = 0; k < rounds; ++k) {
    ss::Problem p;
    // Mostly inside the expansions' admissible range; every 10th round far outside it
    // (2^-150 or 2^200: the rational fallback).
    const int e = k % 10 == 9 ? (k % 20 == 9 ? -150 : 200) : static_cast<int>(k % 40) - 20;
    const double scale = std::ldexp(1.0, e);
    const ss::Vec3 c{scale * rng.uniform(-1, 1), scale * rng.uniform(-1, 1), scale * rng.uniform(-1, 1)};
    const double r = scale * rng.uniform(0.1, 2);
    const int ball = p.add_ball(c, r);
    ss::Vec3 n{rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)};
    const int half = p.add_halfspace(n, n[0] * c[0] + n[1] * c[1] + n[2] * c[2]);
    // A dyadic ball with exact surface points.
    const int dyadic = p.add_ball({0.5 * scale, 0.25 * scale, 0}, 0.75 * scale);
    for (int s = 0; s < 8; ++s) {
      ss::Vec3 u{rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)};
      const double len = std::hypot(u[0], u[1], u[2]);
      ss::Vec3 x{c[0] + r * u[0] / len, c[1] + r * u[1] / len, c[2] + r * u[2] / len};
      for (int a = 0; a < 3; ++a)
        for (int step = 0; step < static_cast<int>(rng.uniform(0, 3)); ++step) x[static_cast<std::size_t>(a)] = std::nextafter(x[static_cast<std::size_t>(a)], 0.0);
      const ss::Vec3 on_plane{c[0], c[1], c[2]};
      const ss::Vec3 on_dyadic{1.25 * scale, 0.25 * scale, 0};
      for (const auto& [j, y] : {std::pair{ball, x}, std::pair{half, x}, std::pair{half, on_plane}, std::pair{dyadic, on_dyadic}, std::pair{dyadic, x}}) {
        const int got = p.primitive_sign(j, y), want = rational_sign(p.primitives()[static_cast<std::size_t>(j)], y);
        ASSERT_EQ(got, want) << "round " << k << ", primitive " << j;
        zeros += want == 0;
        ++total;
      }
    }
  }
  std::printf("[ signs    ] %ld exact signs, %ld of them zero\n", total, zeros);
  EXPECT_GT(zeros, 0);
}

// Sites on a coarse lattice, the globe centred on a lattice point: bisector planes pass
// exactly through the dyadic corners and edges of branch and bound's boxes, the cases
// where its box bounds must decide signs of exact zeros.
TEST(KktEnumerator, BranchAndBoundOnLatticeSitesEqualsBruteForce) {
  st::Rng rng(st::test_seed(4207));
  const long instances = st::scaled(400);
  for (long k = 0; k < instances; ++k) {
    ss::Problem p;
    const int sites = 4 + static_cast<int>(k % 5);
    for (int i = 0; i < sites; ++i)
      p.add_site({0.25 * std::floor(rng.uniform(-4, 4)), 0.25 * std::floor(rng.uniform(-4, 4)), 0.25 * std::floor(rng.uniform(-4, 4))});
    const int globe = p.add_ball({0, 0, 0}, k % 2 ? 1.0 : 0.75);
    const int pick = p.add_ball({0.25, 0, 0}, 0.75);
    p.set_feasible_region(p.all_of({p.inside(globe), p.inside(pick)}));
    const ss::SolverResult brute = ss::solve_brute_force(p);
    expect_same(ss::solve_branch_and_bound(p), brute, k, "branch and bound vs brute force (lattice)");
  }
}

// Branch and bound keeps its containers in a per-thread workspace between solves: solves
// of mixed sizes (a large one between small ones), and the same solves on two threads at
// once, give exactly the answers of a first, fresh solve.
TEST(KktEnumerator, BranchAndBoundWorkspaceReuseAndThreads) {
  st::Rng rng(st::test_seed(4215));
  std::vector<ss::Problem> problems;
  for (long k = 0; k < 60; ++k) {
    ss::Vec3 c;
    double R;
    problems.push_back(random_instance(rng, k, k % 10 == 0 ? 40 : 5 + static_cast<int>(k % 4), c, R, 2));
  }
  auto same = [](const ss::SolverResult& a, const ss::SolverResult& b) {
    return a.status == b.status && a.point == b.point && a.value_lo == b.value_lo && a.value_hi == b.value_hi &&
           a.active_sites == b.active_sites && a.active_primitives == b.active_primitives &&
           a.stats.boxes == b.stats.boxes;
  };
  std::vector<ss::SolverResult> first;
  for (const auto& p : problems) first.push_back(ss::solve_branch_and_bound(p));
  // Again in reverse order (each workspace now left by a different predecessor).
  for (std::size_t i = problems.size(); i-- > 0;)
    ASSERT_TRUE(same(ss::solve_branch_and_bound(problems[i]), first[i])) << "problem " << i << " (reverse order)";
  std::vector<ss::SolverResult> a(problems.size()), b(problems.size());
  std::thread ta([&] {
    for (std::size_t i = 0; i < problems.size(); ++i) a[i] = ss::solve_branch_and_bound(problems[i]);
  });
  std::thread tb([&] {
    for (std::size_t i = problems.size(); i-- > 0;) b[i] = ss::solve_branch_and_bound(problems[i]);
  });
  ta.join();
  tb.join();
  for (std::size_t i = 0; i < problems.size(); ++i) {
    ASSERT_TRUE(same(a[i], first[i])) << "problem " << i << " (thread a)";
    ASSERT_TRUE(same(b[i], first[i])) << "problem " << i << " (thread b)";
  }
}

// Halfspace conjuncts cut the globe (branch and bound shrinks its boxes to them): normals
// with zero components, planes through lattice points, and tilted ones, several at once,
// so that the optimum often sits on one or two of the planes or where they meet the ball.
TEST(KktEnumerator, BranchAndBoundUnderHalfspacesEqualsBruteForce) {
  st::Rng rng(st::test_seed(4209));
  const long instances = st::scaled(1500);
  int on_a_plane = 0;
  for (long k = 0; k < instances; ++k) {
    ss::Problem p;
    const int sites = 4 + static_cast<int>(k % 4);
    for (int i = 0; i < sites; ++i) p.add_site({rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)});
    std::vector<int> all{p.inside(p.add_ball({0, 0, 0}, rng.uniform(0.5, 1.0)))};
    std::vector<int> planes;
    for (int h = 0; h < 1 + static_cast<int>(k % 3); ++h) {
      ss::Vec3 n{std::floor(rng.uniform(-2, 2)), std::floor(rng.uniform(-2, 2)), std::floor(rng.uniform(-2, 2))};
      if (k % 2) n = {n[0] + rng.uniform(-0.5, 0.5), n[1], n[2] + rng.uniform(-0.5, 0.5)};
      if (n[0] == 0 && n[1] == 0 && n[2] == 0) n[2] = 1;
      const double d = k % 4 < 2 ? 0.25 * std::floor(rng.uniform(-2, 3)) : rng.uniform(-0.5, 0.5);
      planes.push_back(p.add_halfspace(n, d));
      all.push_back(p.inside(planes.back()));
    }
    p.set_feasible_region(p.all_of(all));
    const ss::SolverResult brute = ss::solve_brute_force(p);
    expect_same(ss::solve_branch_and_bound(p), brute, k, "branch and bound vs brute force (halfspaces)");
    for (int j : brute.active_primitives) on_a_plane += std::find(planes.begin(), planes.end(), j) != planes.end();
  }
  std::printf("[ halfspace] %ld instances, %d active halfspaces at the optima\n", instances, on_a_plane);
  EXPECT_GT(on_a_plane, instances / 4);
}
// Branch and bound decides each conjunct of the region from its primitives' signs on a
// box: memoised per sign pattern for up to six primitives, by walking the formula for
// more. Random nested formulas (unions, intersections, negations, repeated leaves) over
// 2-9 balls and halfspaces as one conjunct beside the bounding ball, against brute force.
TEST(KktEnumerator, BranchAndBoundOnNestedConjunctsEqualsBruteForce) {
  st::Rng rng(st::test_seed(4217));
  const long instances = st::scaled(1000);
  long optimal = 0, wide = 0;
  for (long k = 0; k < instances; ++k) {
    ss::Problem p;
    for (int i = 0; i < 3 + static_cast<int>(k % 3); ++i) p.add_site({rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)});
    const int bound = p.add_ball({0, 0, 0}, 1.0);
    const int np = 2 + static_cast<int>(k % 8);
    std::vector<int> pool;
    for (int j = 0; j < np; ++j) {
      const int prim = j % 3 == 2 ? p.add_halfspace({rng.uniform(-1, 1), rng.uniform(-1, 1), 1}, rng.uniform(-0.5, 0.5))
                                  : p.add_ball({rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)}, rng.uniform(0.3, 0.9));
      pool.push_back(rng.uniform(0, 1) < 0.5 ? p.inside(prim) : p.outside(prim));
    }
    // Every leaf folded in (so the conjunct tests all np primitives), with negations and
    // a repeated earlier leaf now and then.
    int acc = pool[0];
    for (int j = 1; j < np; ++j) {
      int leaf = pool[static_cast<std::size_t>(j)];
      if (rng.uniform(0, 1) < 0.3) leaf = p.any_of({leaf, pool[static_cast<std::size_t>(rng.uniform(0, 1) * j) % static_cast<std::size_t>(j)]});
      acc = rng.uniform(0, 1) < 0.5 ? p.all_of({acc, leaf}) : p.any_of({acc, leaf});
      if (rng.uniform(0, 1) < 0.25) acc = p.negation(acc);
    }
    pool.push_back(acc);
    p.set_feasible_region(p.all_of({p.inside(bound), pool.back()}));
    const ss::SolverResult brute = ss::solve_brute_force(p);
    expect_same(ss::solve_branch_and_bound(p), brute, k, "branch and bound vs brute force (nested conjuncts)");
    optimal += brute.status == Status::Optimal;
    std::vector<int> used;
    std::vector<int> stack{pool.back()};
    while (!stack.empty()) {
      const ss::Formula& f = p.nodes()[static_cast<std::size_t>(stack.back())];
      stack.pop_back();
      if (f.op == ss::Formula::Op::Inside || f.op == ss::Formula::Op::Outside) used.push_back(f.primitive);
      else stack.insert(stack.end(), f.children.begin(), f.children.end());
    }
    std::sort(used.begin(), used.end());
    wide += std::unique(used.begin(), used.end()) - used.begin() > 6;
  }
  std::printf("[ nested   ] %ld instances, %ld optimal, %ld with a conjunct of more than six primitives\n", instances,
              optimal, wide);
  EXPECT_GT(optimal, instances / 3);
  EXPECT_GT(wide, 0);
}

// Branch and bound keeps one memoised table per conjunct shape, across solves: the
// operations with each leaf's primitive as its rank among the conjunct's. Conjuncts with
// the same operations over their primitives in another order (Or(in b0, out b1) and
// Or(in b3, out b2)) must not share one; against brute force, in both orders and mixed.
TEST(KktEnumerator, BranchAndBoundTablesSeparateShapesByPrimitiveOrder) {
  st::Rng rng(st::test_seed(4233));
  const long instances = st::scaled(300);
  long optimal = 0;
  for (long k = 0; k < instances; ++k) {
    ss::Problem p;
    for (int i = 0; i < 4; ++i) p.add_site({rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)});
    const int bound = p.add_ball({0, 0, 0}, 1.0);
    int b[4];
    for (int& j : b) j = p.add_ball({rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)}, rng.uniform(0.3, 0.8));
    const int forward = p.any_of({p.inside(b[0]), p.outside(b[1])});
    const int backward = p.any_of({p.inside(b[3]), p.outside(b[2])});
    std::vector<int> region{p.inside(bound)};
    if (k % 3 != 1) region.push_back(forward);
    if (k % 3 != 0) region.push_back(backward);
    p.set_feasible_region(p.all_of(region));
    const ss::SolverResult brute = ss::solve_brute_force(p);
    expect_same(ss::solve_branch_and_bound(p), brute, k, "branch and bound vs brute force (shapes by order)");
    optimal += brute.status == Status::Optimal;
  }
  EXPECT_GT(optimal, instances / 2);
}

TEST(KktEnumerator, FilteredEqualsExactAndPrunedEqualsBruteForce) {
  st::Rng rng(st::test_seed(4202));
  const long instances = st::scaled(10000);
  std::uint64_t combos = 0, in_double = 0, combos_pruned = 0, escalated = 0;
  for (long k = 0; k < instances; ++k) {
    ss::Vec3 c;
    double R;
    ss::Problem p = random_instance(rng, k, 5 + static_cast<int>(k % 3), c, R, 1);
    // Delaunay hints from the kernel, as refine/ will pass them.
    std::vector<double> xyz;
    for (const auto& s : p.sites()) xyz.insert(xyz.end(), s.begin(), s.end());
    snowglobe::core::Delaunay dt;
    dt.insert_range(xyz);
    dt.for_each_finite_tet([&](snowglobe::core::TetId t) {
      const auto* v = dt.vertices(t);
      p.add_delaunay_simplex({static_cast<int>(v[0]), static_cast<int>(v[1]), static_cast<int>(v[2]), static_cast<int>(v[3])});
    });
    const ss::SolverResult brute = ss::solve_brute_force(p);
    const ss::SolverResult pruned = ss::solve_pruned(p);
    expect_same(pruned, brute, k, "pruned vs brute force");
    expect_same(ss::solve_branch_and_bound(p), brute, k, "branch and bound vs brute force");
    if (k % 20 == 0) expect_same(ss::solve_brute_force(p, {.exact_only = true}), brute, k, "exact vs filtered");
    combos += brute.stats.combinations;
    in_double += brute.stats.decided_in_double;
    combos_pruned += pruned.stats.combinations;
    escalated += brute.stats.escalated;
  }
  std::printf("[ kkt      ] %ld instances: %.3f%% of %llu combinations decided in double (%llu escalated); pruned tries "
              "%.1f%% of them\n",
              instances, 100.0 * static_cast<double>(in_double) / static_cast<double>(combos),
              static_cast<unsigned long long>(combos), static_cast<unsigned long long>(escalated),
              100.0 * static_cast<double>(combos_pruned) / static_cast<double>(combos));
  EXPECT_LT(escalated * 100, combos) << "fewer than 1% of combinations may need exact arithmetic";
}

// Refinement's globes are small and far from the origin (radius 1e-3 at coordinates
// near 1): the interval filter works in a frame centred at the bounding ball, and exact
// rational arithmetic in world coordinates (exact_only) is the oracle. The answer must
// stay tight relative to the globe, not to the coordinates.
TEST(KktEnumerator, SmallGlobesFarFromTheOriginAgainstExact) {
  st::Rng rng(st::test_seed(4211));
  const long instances = st::scaled(300);
  double widest = 0;
  int optimal = 0, rebuilt = 0;
  for (long k = 0; k < instances; ++k) {
    ss::Vec3 c;
    double R;
    const ss::Problem unit = random_instance(rng, k, 5 + static_cast<int>(k % 3), c, R, 1);
    const double scale = k % 2 ? 1e-3 : 1e-5;
    const ss::Vec3 o{rng.uniform(-1, 1), rng.uniform(0.5, 2), rng.uniform(-3, 3)};
    auto at = [&](const ss::Vec3& x) { return ss::Vec3{o[0] + scale * x[0], o[1] + scale * x[1], o[2] + scale * x[2]}; };
    // The same construction, shrunk and moved (primitives and formula copied as they are).
    ss::Problem p;
    for (const auto& s : unit.sites()) p.add_site(at(s));
    for (const auto& q : unit.primitives()) {
      if (q.kind == ss::Primitive::Kind::Ball) p.add_ball(at(q.v), scale * q.s);
      else p.add_halfspace(q.v, q.s * scale + q.v[0] * o[0] + q.v[1] * o[1] + q.v[2] * o[2]);
    }
    std::vector<int> map(unit.nodes().size());
    for (std::size_t i = 0; i < unit.nodes().size(); ++i) {
      const ss::Formula& f = unit.nodes()[i];
      std::vector<int> kids;
      for (int ch : f.children) kids.push_back(map[static_cast<std::size_t>(ch)]);
      switch (f.op) {
        case ss::Formula::Op::Inside: map[i] = p.inside(f.primitive); break;
        case ss::Formula::Op::Outside: map[i] = p.outside(f.primitive); break;
        case ss::Formula::Op::And: map[i] = p.all_of(kids); break;
        case ss::Formula::Op::Or: map[i] = p.any_of(kids); break;
        case ss::Formula::Op::Not: map[i] = p.negation(kids[0]); break;
      }
    }
    p.set_feasible_region(map[static_cast<std::size_t>(unit.root())]);
    const ss::SolverResult exact = ss::solve_brute_force(p, {.exact_only = true});
    const ss::SolverResult bb = ss::solve_branch_and_bound(p);
    ASSERT_EQ(bb.status, exact.status) << "instance " << k;
    if (exact.status != Status::Optimal) continue;
    ASSERT_TRUE(bb.value_lo <= exact.value_hi && exact.value_lo <= bb.value_hi) << "instance " << k;
    if (!exact.tie) {
      for (std::size_t i = 0; i < 3; ++i) ASSERT_NEAR(bb.point[i], exact.point[i], 1e-9 * scale) << "instance " << k;
    }
    ASSERT_TRUE(p.contains_point(bb.point)) << "instance " << k;
    widest = std::max(widest, (bb.value_hi - bb.value_lo) / bb.value_hi);
    ++optimal;
    rebuilt += bb.exact_answer;
  }
  std::printf("[ small    ] %ld instances, widest value enclosure %.2g of the value, %d of %d answers rebuilt exactly\n",
              instances, widest, rebuilt, optimal);
  EXPECT_LT(widest, 1e-11);
  // Only ties and exact comparisons leave the intervals' answer (a wide one would too).
  EXPECT_LT(rebuilt * 20, optimal);
}

// Lengths scaled by a power of two change no decision, so every solver answers the same
// point and value scaled, bit for bit, at any scale the doubles hold -- also far outside
// the range where the double filter works unscaled (its polynomials overflowed with a
// bounding ball of radius 2^140 and underflowed below 2^-100, the answers then moving by
// ulps, before the solvers took such problems to unit size).
TEST(KktEnumerator, AnswersScaleWithPowersOfTwo) {
  st::Rng rng(st::test_seed(4230));
  const long instances = st::scaled(60);
  int optimal = 0;
  for (long k = 0; k < instances; ++k) {
    ss::Vec3 c;
    double R;
    const ss::Problem unit = random_instance(rng, k, 5 + static_cast<int>(k % 3), c, R, 2);
    const ss::SolverResult base_bb = ss::solve_branch_and_bound(unit), base_brute = ss::solve_brute_force(unit);
    optimal += base_bb.status == Status::Optimal;
    for (int e : {-300, -150, -40, 40, 150, 300}) {
      const std::optional<ss::Problem> p = unit.scaled(e);
      ASSERT_TRUE(p) << "instance " << k << " scaled by 2^" << e;
      ASSERT_EQ(p->sites().size(), unit.sites().size());
      EXPECT_EQ(p->sites()[0][1], std::ldexp(unit.sites()[0][1], e));
      for (const bool brute : {false, true}) {
        const ss::SolverResult& base = brute ? base_brute : base_bb;
        const ss::SolverResult r = brute ? ss::solve_brute_force(*p) : ss::solve_branch_and_bound(*p);
        const char* what = brute ? "brute force" : "branch and bound";
        ASSERT_EQ(r.status, base.status) << what << ", instance " << k << " scaled by 2^" << e;
        if (r.status != Status::Optimal) continue;
        EXPECT_EQ(r.tie, base.tie) << what << ", instance " << k << " scaled by 2^" << e;
        EXPECT_EQ(r.value_lo, std::ldexp(base.value_lo, e)) << what << ", instance " << k << " scaled by 2^" << e;
        EXPECT_EQ(r.value_hi, std::ldexp(base.value_hi, e)) << what << ", instance " << k << " scaled by 2^" << e;
        for (std::size_t i = 0; i < 3; ++i)
          ASSERT_EQ(r.point[i], std::ldexp(base.point[i], e)) << what << ", instance " << k << " scaled by 2^" << e;
      }
    }
  }
  EXPECT_GT(optimal, instances / 2);
  // Past the double range a scaled problem is refused, not rounded.
  ss::Problem p;
  p.add_site({0.1, 0, 0});
  p.set_feasible_region(p.inside(p.add_ball({0, 0, 0}, 1)));
  EXPECT_FALSE(p.scaled(1100));
  EXPECT_FALSE(p.scaled(-1060));  // 0.1 * 2^-1060 loses bits as a subnormal
  EXPECT_TRUE(p.scaled(1000));
}

// Weighted-plane problems (angle maximisation) scale the same way in their lengths, and
// in their weights, which carry the inverse of a length in refinement (area / (3 l^3)):
// weights scaled by 2^kw scale the value by 2^kw and change nothing else, decided in
// doubles as at unit size (before the solvers normalised weights, those of a domain at
// 2^170 underflowed the filter and every combination went to MPFR).
TEST(KktEnumerator, WeightedPlaneAnswersScaleWithPowersOfTwo) {
  st::Rng rng(st::test_seed(4231));
  const long instances = st::scaled(40);
  int optimal = 0;
  for (long k = 0; k < instances; ++k) {
    ss::Problem unit;
    for (int i = 0, n = 3 + static_cast<int>(k % 4); i < n; ++i) {
      ss::Vec3 nn{rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)};
      const double len = std::hypot(nn[0], nn[1], nn[2]);
      for (double& x : nn) x /= len;
      unit.add_weighted_plane(nn, rng.uniform(-0.3, 0.3), rng.uniform(0.5, 2));
    }
    const int ball = unit.add_ball({rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1)},
                                   rng.uniform(0.2, 0.6));
    unit.set_feasible_region(unit.inside(ball));
    const ss::SolverResult base = ss::solve_branch_and_bound(unit);
    optimal += base.status == Status::Optimal;
    for (const auto& [e, ew] : {std::pair{0, -300}, {0, -120}, {0, 200}, {170, -170}, {-120, 120}, {40, -40}}) {
      const std::optional<ss::Problem> p = unit.scaled(e, ew);
      ASSERT_TRUE(p) << "instance " << k << " scaled by 2^" << e << ", weights by 2^" << ew;
      EXPECT_EQ(p->weighted_planes()[0].w, std::ldexp(unit.weighted_planes()[0].w, ew));
      const ss::SolverResult r = ss::solve_branch_and_bound(*p);
      ASSERT_EQ(r.status, base.status) << "instance " << k << " scaled by 2^" << e << ", weights by 2^" << ew;
      if (r.status != Status::Optimal) continue;
      EXPECT_EQ(r.stats.escalated, base.stats.escalated) << "instance " << k << " scaled by 2^" << e << ", weights by 2^" << ew;
      EXPECT_EQ(r.value_lo, std::ldexp(base.value_lo, e + ew)) << "instance " << k << " scaled by 2^" << e << ", weights by 2^" << ew;
      EXPECT_EQ(r.value_hi, std::ldexp(base.value_hi, e + ew)) << "instance " << k << " scaled by 2^" << e << ", weights by 2^" << ew;
      for (std::size_t i = 0; i < 3; ++i)
        ASSERT_EQ(r.point[i], std::ldexp(base.point[i], e)) << "instance " << k << " scaled by 2^" << e << ", weights by 2^" << ew;
    }
  }
  EXPECT_GT(optimal, instances / 2);
  // A value past the doubles: the enclosure still holds it, [largest double, inf].
  ss::Problem big;
  big.add_weighted_plane({1, 0, 0}, 0, 0x1p1000);
  big.set_feasible_region(big.inside(big.add_ball({0, 0, 0}, 0x1p40)));
  const ss::SolverResult r = ss::solve_branch_and_bound(big);
  ASSERT_EQ(r.status, Status::Optimal);
  EXPECT_EQ(r.value_lo, std::numeric_limits<double>::max());
  EXPECT_EQ(r.value_hi, std::numeric_limits<double>::infinity());
}

TEST(KktEnumerator, RandomSnowGlobesAgainstDenseSampling) {
  st::Rng rng(st::test_seed(4201));
  const long instances = st::scaled(120);
  long infeasible = 0, ties = 0, answered = 0, point_feasible = 0;
  for (long k = 0; k < instances; ++k) {
    ss::Problem p;
    const int n = 3 + static_cast<int>(k % 5);
    for (int i = 0; i < n; ++i) p.add_site({rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)});
    // Snow globe and picking region: two balls; forbidden regions: lens-shaped
    // symmetric differences cut by a slab.
    const ss::Vec3 c{rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3)};
    const double R = rng.uniform(0.4, 1.0);
    const int globe = p.add_ball(c, R);
    const int pick = p.add_ball({c[0] + rng.uniform(-0.2, 0.2), c[1], c[2]}, R * rng.uniform(0.7, 1.2));
    std::vector<int> all{p.inside(globe), p.inside(pick)};
    const int forbidden = static_cast<int>(k % 3);
    for (int f = 0; f < forbidden; ++f) {
      const ss::Vec3 n0{rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)};
      const double h = rng.uniform(0.05, 0.3);
      const ss::Vec3 q{rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5)};
      const double len = std::hypot(n0[0], n0[1], n0[2]);
      const ss::Vec3 u{n0[0] / len, n0[1] / len, n0[2] / len};
      const double rr = rng.uniform(0.3, 0.8);
      const int region = p.forbidden_region({q[0] + h * u[0], q[1] + h * u[1], q[2] + h * u[2]}, rr,
                                            {q[0] - h * u[0], q[1] - h * u[1], q[2] - h * u[2]}, rr, u,
                                            u[0] * q[0] + u[1] * q[1] + u[2] * q[2], rng.uniform(0.05, 0.2));
      all.push_back(p.negation(region));
    }
    p.set_feasible_region(p.all_of(all));
    const ss::SolverResult r = ss::solve_brute_force(p);
    // Dense sampling of the bounding ball.
    double sampled_best = -1;
    for (int s = 0; s < 4000; ++s) {
      ss::Vec3 x;
      do {
        for (int i = 0; i < 3; ++i) x[static_cast<std::size_t>(i)] = rng.uniform(-1, 1);
      } while (x[0] * x[0] + x[1] * x[1] + x[2] * x[2] > 1);
      for (int i = 0; i < 3; ++i) x[static_cast<std::size_t>(i)] = c[static_cast<std::size_t>(i)] + R * x[static_cast<std::size_t>(i)];
      if (feasible(p, x)) sampled_best = std::max(sampled_best, min_distance(p, x));
    }
    if (r.status == Status::Infeasible) {
      ++infeasible;
      ASSERT_LT(sampled_best, 0) << "instance " << k << ": infeasible, yet a sample is feasible";
      continue;
    }
    ASSERT_EQ(r.status, Status::Optimal) << "instance " << k;
    ties += r.tie;
    ++answered;
    point_feasible += p.contains_point(r.point);
    ASSERT_LE(sampled_best, r.value_hi + 1e-9) << "instance " << k << ": a sample beats the optimum";
    // The returned point achieves the value (up to rounding to doubles).
    ASSERT_NEAR(min_distance(p, r.point), 0.5 * (r.value_lo + r.value_hi), 1e-12) << "instance " << k;
    ASSERT_LE(r.value_hi - r.value_lo, 1e-12 * std::max(1.0, r.value_hi));
    // The exact rebuild: a tight enclosure meeting the default one (both hold the
    // optimum), the same point.
    ss::SolverOptions tight;
    tight.tight_answer = true;
    const ss::SolverResult t = ss::solve_brute_force(p, tight);
    ASSERT_LE(t.value_hi - t.value_lo, 1e-14 * std::max(1.0, t.value_hi));
    ASSERT_GE(t.value_hi, r.value_lo) << "instance " << k;
    ASSERT_LE(t.value_lo, r.value_hi) << "instance " << k;
    for (std::size_t a = 0; a < 3; ++a) ASSERT_NEAR(t.point[a], r.point[a], 1e-12) << "instance " << k;
  }
  std::printf("[ kkt      ] %ld instances, %ld infeasible, %ld ties, %ld of %ld answer points exactly feasible\n", instances,
              infeasible, ties, point_feasible, answered);
  // The answer point is moved into the region when a double point nearby is: nearly
  // always (thin wedges between active surfaces can hold none).
  EXPECT_GE(point_feasible, answered * 95 / 100);
}

TEST(KktEnumerator, WeightedPlanesAnalytic) {
  // max |z| in the unit ball: (0, 0, +-1), value 1, two optima.
  ss::Problem one;
  one.add_weighted_plane({0, 0, 1}, 0, 1);
  one.set_feasible_region(one.inside(one.add_ball({0, 0, 0}, 1.0)));
  const ss::SolverResult r1 = ss::solve_brute_force(one);
  ASSERT_EQ(r1.status, Status::Optimal);
  EXPECT_NEAR(r1.value_lo, 1.0, 1e-15);
  EXPECT_EQ(std::fabs(r1.point[2]), 1.0);
  EXPECT_TRUE(r1.tie);
  // max min(2 |x|, |z|) in the unit ball: on the circle y = 0 with |z| = 2 |x|:
  // x = 1/sqrt 5, z = 2/sqrt 5, value 2/sqrt 5 (four symmetric optima).
  ss::Problem two;
  two.add_weighted_plane({1, 0, 0}, 0, 2);
  two.add_weighted_plane({0, 0, 1}, 0, 1);
  two.set_feasible_region(two.inside(two.add_ball({0, 0, 0}, 1.0)));
  const ss::SolverResult r2 = ss::solve_pruned(two);
  ASSERT_EQ(r2.status, Status::Optimal);
  EXPECT_NEAR(r2.value_lo, 2 / std::sqrt(5.0), 1e-15);
  EXPECT_NEAR(std::fabs(r2.point[0]), 1 / std::sqrt(5.0), 1e-15);
  EXPECT_NEAR(r2.point[1], 0.0, 1e-15);
  EXPECT_TRUE(r2.tie);
  // Mixing the two kinds of objective is an error.
  two.add_site({0, 0, 0});
  EXPECT_THROW(ss::solve_brute_force(two), std::invalid_argument);
}

TEST(KktEnumerator, WeightedPlanesAgainstDenseSampling) {
  st::Rng rng(st::test_seed(4203));
  const long instances = st::scaled(150);
  for (long k = 0; k < instances; ++k) {
    ss::Problem p;
    const int planes = 2 + static_cast<int>(k % 5);
    std::vector<std::array<double, 5>> data;
    for (int i = 0; i < planes; ++i) {
      const double n0 = rng.uniform(-1, 1), n1 = rng.uniform(-1, 1), n2 = rng.uniform(-1, 1);
      const double d = rng.uniform(-0.5, 0.5), w = rng.uniform(0.5, 2);
      p.add_weighted_plane({n0, n1, n2}, d, w);
      data.push_back({n0, n1, n2, d, w});
    }
    const ss::Vec3 c{rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3)};
    const double R = rng.uniform(0.4, 1.0);
    const int globe = p.add_ball(c, R), half = p.add_halfspace({rng.uniform(-1, 1), rng.uniform(-1, 1), 1}, rng.uniform(0, 0.5));
    p.set_feasible_region(p.all_of({p.inside(globe), p.inside(half)}));
    const ss::SolverResult r = ss::solve_brute_force(p);
    const ss::SolverResult exact = ss::solve_brute_force(p, {.exact_only = true});
    expect_same(ss::solve_branch_and_bound(p), r, k, "branch and bound vs brute force (planes)");
    auto value = [&](const ss::Vec3& x) {
      double v = INFINITY;
      for (const auto& q : data) v = std::min(v, q[4] * std::fabs(q[0] * x[0] + q[1] * x[1] + q[2] * x[2] - q[3]));
      return v;
    };
    double sampled = -1;
    for (int s = 0; s < 3000; ++s) {
      ss::Vec3 x;
      do {
        for (double& xi : x) xi = rng.uniform(-1, 1);
      } while (x[0] * x[0] + x[1] * x[1] + x[2] * x[2] > 1);
      for (int i = 0; i < 3; ++i) x[static_cast<std::size_t>(i)] = c[static_cast<std::size_t>(i)] + R * x[static_cast<std::size_t>(i)];
      if (feasible(p, x)) sampled = std::max(sampled, value(x));
    }
    if (sampled < 0) continue;  // the halfspace may cut most of the ball away
    ASSERT_EQ(r.status, Status::Optimal) << "instance " << k;
    ASSERT_LE(sampled, r.value_hi + 1e-9) << "instance " << k;
    ASSERT_NEAR(value(r.point), 0.5 * (r.value_lo + r.value_hi), 1e-12) << "instance " << k;
    ASSERT_TRUE(exact.value_lo <= r.value_hi && r.value_lo <= exact.value_hi) << "instance " << k;
  }
}

namespace {
// Past SolverOptions::box_budget or exact_budget the boxes left only bound the optimum:
// the answer is a feasible point whose value is within the enclosure, and the enclosure
// still holds the unbudgeted optimum. Budgets of 1-8 boxes and 0 escalations bite on
// nearly every instance (checked: some answers are approximate).
TEST(KktEnumerator, BudgetsKeepTheEnclosureCertified) {
  st::Rng rng(st::test_seed(20261219));
  long approximate = 0, optimal = 0;
  for (long k = 0; k < st::scaled(300); ++k) {
    ss::Vec3 c;
    double R;
    const ss::Problem p = random_instance(rng, k, 5 + static_cast<int>(k % 5), c, R, 2);
    const ss::SolverResult full = ss::solve_branch_and_bound(p);
    ss::SolverOptions o;
    o.box_budget = static_cast<std::uint64_t>(1 + k % 8);
    if (k % 3 == 0) o.exact_budget = 0;
    const ss::SolverResult r = ss::solve_branch_and_bound(p, o);
    if (full.status != Status::Optimal) {
      ASSERT_NE(r.status, Status::Optimal) << "instance " << k << ": an empty region answered";
      continue;
    }
    ++optimal;
    if (r.status != Status::Optimal) {
      ASSERT_EQ(r.status, Status::Undecided) << "instance " << k;
      ASSERT_TRUE(r.approximate) << "instance " << k;
      continue;
    }
    approximate += r.approximate;
    ASSERT_TRUE(feasible(p, r.point)) << "instance " << k;
    ASSERT_LE(r.value_lo, full.value_hi) << "instance " << k;
    ASSERT_GE(r.value_hi, full.value_lo) << "instance " << k << ": the enclosure misses the optimum";
    const double at = st::min_distance(p, r.point);
    ASSERT_GE(at, r.value_lo * (1 - 1e-12)) << "instance " << k << ": the point is worse than its enclosure";
    if (!r.approximate) {
      ASSERT_NEAR(r.value_lo, full.value_lo, 1e-12 * (1 + full.value_lo)) << "instance " << k;
    }
  }
  std::printf("%ld optimal instances, %ld answers approximate under the budgets\n", optimal, approximate);
  EXPECT_GT(approximate, optimal / 4);
}
}  // namespace
