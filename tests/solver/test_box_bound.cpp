// The branch and bound's second-order box bound (solver/src/box_bound.hpp): on random
// boxes, sites and constraint literals it must bound the score at every feasible point
// of a dense sample (and claim emptiness only when no sampled point is feasible); on
// configurations with a known maximum it must be within the order of the box's size
// squared, where the single-site bound is off by the order of the size.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "box_bound.hpp"
#include "support/random.hpp"

namespace sd = snowglobe::solver::detail;
namespace st = snowglobe::testing;
using Kind = sd::BoxLiteral::Kind;

namespace {

struct Instance {
  double lo[3], hi[3];
  std::vector<double> x, y, z;
  std::vector<sd::BoxLiteral> literals;
};

sd::BoxBound bound_of(const Instance& in) {
  sd::BoxBounder b;
  return b.bound(in.lo, in.hi, in.x.data(), in.y.data(), in.z.data(), in.x.size(), in.literals);
}

// How far inside every literal p is (negative: outside one), in the literal's units.
double slack(const sd::BoxLiteral& l, const double* p) {
  const double e[3] = {p[0] - l.v[0], p[1] - l.v[1], p[2] - l.v[2]};
  switch (l.kind) {
    case Kind::InsideBall: return l.s - std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
    case Kind::OutsideBall: return std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]) - l.s;
    case Kind::BelowPlane: return l.s - (l.v[0] * p[0] + l.v[1] * p[1] + l.v[2] * p[2]);
    case Kind::AbovePlane: return (l.v[0] * p[0] + l.v[1] * p[1] + l.v[2] * p[2]) - l.s;
  }
  return 0;
}

double score(const Instance& in, const double* p) {
  double best = INFINITY;
  for (std::size_t i = 0; i < in.x.size(); ++i) {
    const double a = p[0] - in.x[i], b = p[1] - in.y[i], c = p[2] - in.z[i];
    best = std::min(best, a * a + b * b + c * c);
  }
  return best;
}

// Regular tetrahedron's vertices at distance 1 from the origin.
const double kTet[4][3] = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};

}  // namespace

TEST(BoxBound, BoundsEverySampledFeasiblePoint) {
  st::Rng rng(st::test_seed(20261217));
  const long cases = st::scaled(10000);
  long empty = 0, checked = 0;
  for (long t = 0; t < cases; ++t) {
    Instance in;
    const double h = std::pow(10.0, rng.uniform(-4, 0));
    double c[3];
    for (int k = 0; k < 3; ++k) {
      c[k] = rng.uniform(-1, 1);
      const double hk = h * rng.uniform(0.3, 1.0);
      in.lo[k] = c[k] - hk / 2;
      in.hi[k] = c[k] + hk / 2;
    }
    const long n = rng.integer(1, 12);
    for (long i = 0; i < n; ++i) {
      in.x.push_back(rng.uniform(-2, 2));
      in.y.push_back(rng.uniform(-2, 2));
      in.z.push_back(rng.uniform(-2, 2));
    }
    // Literals whose surfaces pass near the box, so that they cut it.
    const long m = rng.integer(0, 4);
    for (long j = 0; j < m; ++j) {
      sd::BoxLiteral l{};
      const long kind = rng.integer(0, 3);
      double q[3];
      for (int k = 0; k < 3; ++k) q[k] = c[k] + h * rng.uniform(-0.7, 0.7);
      if (kind < 2) {
        double r2 = 0;
        for (int k = 0; k < 3; ++k) {
          l.v[k] = rng.uniform(-2, 2);
          r2 += (q[k] - l.v[k]) * (q[k] - l.v[k]);
        }
        l.kind = kind == 0 ? Kind::InsideBall : Kind::OutsideBall;
        l.s = std::sqrt(r2);
      } else {
        double len = 0;
        for (int k = 0; k < 3; ++k) {
          l.v[k] = rng.uniform(-1, 1);
          len += l.v[k] * l.v[k];
        }
        len = std::sqrt(len);
        for (int k = 0; k < 3; ++k) l.v[k] /= len;
        l.kind = kind == 2 ? Kind::BelowPlane : Kind::AbovePlane;
        l.s = l.v[0] * q[0] + l.v[1] * q[1] + l.v[2] * q[2];
      }
      in.literals.push_back(l);
    }
    const sd::BoxBound b = bound_of(in);
    empty += b.empty;
    constexpr int kGrid = 9;
    for (int i = 0; i <= kGrid; ++i)
      for (int j = 0; j <= kGrid; ++j)
        for (int k = 0; k <= kGrid; ++k) {
          const double p[3] = {in.lo[0] + (in.hi[0] - in.lo[0]) * i / kGrid, in.lo[1] + (in.hi[1] - in.lo[1]) * j / kGrid,
                               in.lo[2] + (in.hi[2] - in.lo[2]) * k / kGrid};
          // Feasible beyond doubt (the sample's own rounding aside).
          bool feasible = true;
          for (const auto& l : in.literals) feasible &= slack(l, p) > 1e-12;
          if (!feasible) continue;
          ++checked;
          ASSERT_FALSE(b.empty) << "case " << t << ": a feasible point in a box called empty";
          ASSERT_LE(score(in, p), b.ub * (1 + 1e-12)) << "case " << t << " at (" << p[0] << ", " << p[1] << ", " << p[2] << ")";
        }
  }
  std::printf("[ box bound] %ld cases, %ld sampled feasible points, %ld boxes certified empty\n", cases, checked, empty);
  EXPECT_GT(empty, 0);  // the random literals do exclude some boxes
}

TEST(BoxBound, IsSecondOrderAtAVoronoiVertex) {
  // Four sites at distance 1 around the origin, the box centred there: the maximum is 1.
  for (double h : {1e-1, 1e-2, 1e-3}) {
    Instance in;
    for (int k = 0; k < 3; ++k) in.lo[k] = -h / 2, in.hi[k] = h / 2;
    for (const auto& v : kTet) {
      in.x.push_back(v[0] / std::sqrt(3.0));
      in.y.push_back(v[1] / std::sqrt(3.0));
      in.z.push_back(v[2] / std::sqrt(3.0));
    }
    const sd::BoxBound b = bound_of(in);
    ASSERT_FALSE(b.empty);
    EXPECT_GE(b.ub, 1.0);
    // |y|² over the box is at most 3h²/4; one site's bound is (1 + h sqrt(3)/2)².
    EXPECT_LE(b.ub, 1.0 + h * h) << "h = " << h;
  }
}

TEST(BoxBound, UsesAnActiveConstraint) {
  // One site below the box and the plane z <= 0 through the box's centre: the maximum
  // is at the top corners of the box's lower half, 1 + h²/2; without the plane it is
  // (1 + h/2)² + h²/2.
  for (double h : {1e-1, 1e-2, 1e-3}) {
    Instance in;
    for (int k = 0; k < 3; ++k) in.lo[k] = -h / 2, in.hi[k] = h / 2;
    in.x = {0};
    in.y = {0};
    in.z = {-1};
    in.literals.push_back({Kind::BelowPlane, {0, 0, 1}, 0});
    const sd::BoxBound b = bound_of(in);
    ASSERT_FALSE(b.empty);
    EXPECT_GE(b.ub, 1.0 + h * h / 2);
    EXPECT_LE(b.ub, 1.0 + h * h) << "h = " << h;
    // The same with a ball whose surface is tangent to that plane at the origin.
    in.literals = {{Kind::InsideBall, {0, 0, -10}, 10}};
    const sd::BoxBound ball = bound_of(in);
    ASSERT_FALSE(ball.empty);
    EXPECT_LE(ball.ub, 1.0 + h * h) << "h = " << h;
  }
}

TEST(BoxBound, CertifiesBoxesTheConstraintsExclude) {
  const double h = 1e-2;
  Instance in;
  for (int k = 0; k < 3; ++k) in.lo[k] = -h / 2, in.hi[k] = h / 2;
  in.x = {2};
  in.y = {0};
  in.z = {0};
  // A ball whose top is h below the box: its bounding test alone would not tell at a
  // coarser scale, the linearised surface does.
  in.literals = {{Kind::InsideBall, {0, 0, -(1 + h)}, 1}};
  EXPECT_TRUE(bound_of(in).empty);
  // Two halfspaces that each cut the box but exclude each other there.
  in.literals = {{Kind::BelowPlane, {1, 0, 0}, -h / 8}, {Kind::AbovePlane, {1, 0, 0}, h / 8}};
  EXPECT_TRUE(bound_of(in).empty);
  // Outside a ball that contains the box.
  in.literals = {{Kind::OutsideBall, {0, 0, 0.5}, 1}};
  EXPECT_TRUE(bound_of(in).empty);
  // And not when the region meets the box.
  in.literals = {{Kind::BelowPlane, {1, 0, 0}, h / 8}, {Kind::AbovePlane, {1, 0, 0}, -h / 8}};
  EXPECT_FALSE(bound_of(in).empty);
}
