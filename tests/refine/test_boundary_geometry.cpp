// The exact diametral-ball tests (boundary_geometry.hpp) against an independent exact
// oracle, on points placed at relative distances 0, 1e-15 ... 1e-6 from the sphere --
// the band where the double filter cannot decide and the interval stage or the
// rationals must (snow-globe points sit a relative 1e-9 outside the balls they avoid) --
// at unit scale and scaled to the ends of the predicates' range.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include "boundary_geometry.hpp"
#include "domain.hpp"
#include <vector>
#include <snowglobe/core/delaunay.hpp>
#include <snowglobe/predicates/orient.hpp>
#include <snowglobe/predicates/range.hpp>
#include <snowglobe/solver/number.hpp>

#include "support/random.hpp"
#include "support/rotated_inputs.hpp"

namespace {

using snowglobe::solver::Rational;
using snowglobe::solver::to_rational;
using R3 = std::array<Rational, 3>;

R3 lift(const double* p) { return {to_rational(p[0]), to_rational(p[1]), to_rational(p[2])}; }
Rational dot(const R3& u, const R3& v) { return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]; }
R3 sub(const R3& u, const R3& v) { return {u[0] - v[0], u[1] - v[1], u[2] - v[2]}; }
Rational det(const R3& a, const R3& b, const R3& c) {
  return a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0]);
}

// The triangle's circumcentre X from its defining equations, solved by Cramer's rule:
// (X - a).u = |u|²/2, (X - a).v = |v|²/2, (X - a).(u x v) = 0. Inside iff |p - X| < |a - X|.
bool oracle_triangle(const double* a, const double* b, const double* c, const double* p) {
  const R3 A = lift(a), u = sub(lift(b), A), v = sub(lift(c), A);
  const R3 w = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  const R3 rhs = {dot(u, u) / 2, dot(v, v) / 2, Rational(0)};
  const Rational d = det(u, v, w);
  R3 x;  // X - a, column k of the system replaced by the right-hand side
  for (int k = 0; k < 3; ++k) {
    R3 cu = u, cv = v, cw = w;
    cu[k] = rhs[0], cv[k] = rhs[1], cw[k] = rhs[2];
    x[k] = det(cu, cv, cw) / d;
  }
  const R3 X = {A[0] + x[0], A[1] + x[1], A[2] + x[2]};
  const R3 q = sub(lift(p), X);
  return dot(q, q) < dot(x, x);
}

bool oracle_edge(const double* a, const double* b, const double* p) {
  const R3 A = lift(a), B = lift(b);
  const R3 m = {(A[0] + B[0]) / 2, (A[1] + B[1]) / 2, (A[2] + B[2]) / 2};
  const R3 q = sub(lift(p), m), h = sub(A, m);
  return dot(q, q) < dot(h, h);
}

// A point at relative distance eps outside (eps < 0: inside) the sphere of centre c and
// radius r, in a random direction, rounded to doubles.
std::array<double, 3> near_sphere(snowglobe::testing::Rng& rng, const double* c, double r, double eps) {
  double d[3], len = 0;
  for (double& x : d) x = rng.uniform(-1, 1), len += x * x;
  len = std::sqrt(len);
  std::array<double, 3> p;
  for (int k = 0; k < 3; ++k) p[k] = c[k] + r * (1 + eps) * d[k] / len;
  return p;
}

TEST(BoundaryGeometry, DiametralBallsEqualAnExactOracleNearTheSphere) {
  snowglobe::testing::Rng rng(snowglobe::testing::test_seed(20261216));
  const double eps[] = {0, 1e-15, -1e-15, 1e-12, -1e-12, 1e-9, -1e-9, 1e-6, -1e-6};
  const long n = snowglobe::testing::scaled(400);
  int inside = 0, outside = 0;
  for (long i = 0; i < n; ++i) {
    double a[3], b[3], c[3];
    for (int k = 0; k < 3; ++k) a[k] = rng.uniform(-1, 1), b[k] = rng.uniform(-1, 1), c[k] = rng.uniform(-1, 1);
    // The circumcentre in doubles only places the test points; the oracle is exact.
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double w[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    const double uu = u[0] * u[0] + u[1] * u[1] + u[2] * u[2], vv = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    const double ww = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
    if (ww < 1e-6) continue;  // nearly collinear: outside the contract's spirit, not its letter
    double cc[3];
    for (int k = 0; k < 3; ++k) {
      const double vw = v[(k + 1) % 3] * w[(k + 2) % 3] - v[(k + 2) % 3] * w[(k + 1) % 3];
      const double wu = w[(k + 1) % 3] * u[(k + 2) % 3] - w[(k + 2) % 3] * u[(k + 1) % 3];
      cc[k] = a[k] + (uu * vw + vv * wu) / (2 * ww);
    }
    const double r = std::sqrt((cc[0] - a[0]) * (cc[0] - a[0]) + (cc[1] - a[1]) * (cc[1] - a[1]) + (cc[2] - a[2]) * (cc[2] - a[2]));
    const double m[3] = {0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]), 0.5 * (a[2] + b[2])};
    const double h = 0.5 * std::sqrt(uu);
    for (double e : eps) {
      const auto p = near_sphere(rng, cc, r, e);
      const bool expect = oracle_triangle(a, b, c, p.data());
      ASSERT_EQ(snowglobe::refine::detail::in_diametral_ball(a, b, c, p.data()), expect)
          << "triangle case " << i << ", eps " << e;
      (expect ? inside : outside)++;
      const auto q = near_sphere(rng, m, h, e);
      const bool expect_edge = oracle_edge(a, b, q.data());
      ASSERT_EQ(snowglobe::refine::detail::in_diametral_ball(a, b, q.data()), expect_edge)
          << "edge case " << i << ", eps " << e;
      // The same points scaled by a power of two, to the ends of the predicates' range
      // (the answers cannot change): the triangle test's degree-6 form overflowed doubles
      // beyond 2^170 and underflowed them near 2^-140.
      for (int k : {-130, 120, 179}) {
        auto scaled = [k](const double* x) {
          return std::array<double, 3>{std::ldexp(x[0], k), std::ldexp(x[1], k), std::ldexp(x[2], k)};
        };
        const auto A = scaled(a), B = scaled(b), C = scaled(c), P = scaled(p.data()), Q = scaled(q.data());
        auto admissible = [](const std::array<double, 3>& x) {
          return std::all_of(x.begin(), x.end(), [](double y) { return snowglobe::predicates::is_admissible(y); });
        };
        if (!admissible(A) || !admissible(B) || !admissible(C)) continue;
        if (admissible(P)) {
          ASSERT_EQ(snowglobe::refine::detail::in_diametral_ball(A.data(), B.data(), C.data(), P.data()), expect)
              << "triangle case " << i << ", eps " << e << ", scaled by 2^" << k;
        }
        if (admissible(Q)) {
          ASSERT_EQ(snowglobe::refine::detail::in_diametral_ball(A.data(), B.data(), Q.data()), expect_edge)
              << "edge case " << i << ", eps " << e << ", scaled by 2^" << k;
        }
      }
    }
  }
  // Both answers occur, so a test that always says one of them fails.
  EXPECT_GT(inside, n);
  EXPECT_GT(outside, n);
}

}  // namespace

namespace {
// Exact oracles for Domain's hull tests: every piece's plane in turn (skip: a facet,
// all of whose pieces are skipped).
bool all_facets(const snowglobe::refine::detail::Domain& d, const double* x, int skip, bool strict) {
  for (std::size_t f = 0; f < d.num_pieces(); ++f) {
    if (d.piece_facet(static_cast<int>(f)) == skip) continue;
    const auto& p = d.piece_plane(static_cast<int>(f));
    const auto s = snowglobe::predicates::orient3d(p[0].data(), p[1].data(), p[2].data(), x);
    if (strict ? s != snowglobe::predicates::Sign::Negative : s == snowglobe::predicates::Sign::Positive) return false;
  }
  return true;
}
}  // namespace

// With many facets Domain answers "inside the hull" by a walk in the input's
// triangulation and the facets at the tet found; it must agree with the plain test over
// every facet, notably for points on the hull (hull triangles' rounded interior points,
// their vertices, edge midpoints) and a rounding error either side. Also with facets
// grown from several nearly coplanar pieces (a tolerance of 0.01 merges some of these).
class DomainHullTests : public ::testing::TestWithParam<double> {};
INSTANTIATE_TEST_SUITE_P(BoundaryGeometry, DomainHullTests, ::testing::Values(0.0, 0.01));
TEST_P(DomainHullTests, EqualTheTestOverEveryPiece) {
  namespace sc = snowglobe::core;
  snowglobe::testing::Rng rng(snowglobe::testing::test_seed(31));
  std::vector<double> xyz;
  while (xyz.size() < 3 * 150) {
    const double p[3] = {rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)};
    const double len = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    if (len > 1 || len < 0.1) continue;
    for (double c : p) xyz.push_back(std::round(c / len * 64) / 64);  // coplanar hull triangles too
  }
  for (int i = 0; i < 100; ++i) xyz.insert(xyz.end(), {rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5)});
  sc::Delaunay dt;
  dt.insert_range(xyz);
  snowglobe::refine::detail::Domain d;
  d.init(dt, GetParam());
  ASSERT_GT(d.num_pieces(), 32u) << "the walk is used only above 32 pieces";
  if (GetParam() > 0) {
    ASSERT_LT(d.num_facets(), d.num_pieces()) << "nothing merged";
  } else {
    ASSERT_EQ(d.num_facets(), d.num_pieces());
  }
  std::vector<std::array<double, 3>> queries;
  for (sc::TetId t = 0; t < dt.tet_capacity(); ++t) {
    if (dt.is_dead(t) || !dt.is_ghost(t)) continue;
    const double *a = dt.point(dt.vertices(t)[0]), *b = dt.point(dt.vertices(t)[1]), *c = dt.point(dt.vertices(t)[2]);
    const double w[3] = {rng.uniform(0, 1), rng.uniform(0, 1), rng.uniform(0, 1)};
    const double s = w[0] + w[1] + w[2];
    std::array<double, 3> on, mid;
    for (int k = 0; k < 3; ++k) on[k] = (w[0] * a[k] + w[1] * b[k] + w[2] * c[k]) / s, mid[k] = 0.5 * (a[k] + b[k]);
    for (const auto& q : {on, mid, std::array<double, 3>{a[0], a[1], a[2]}}) {
      queries.push_back(q);
      for (int k = 0; k < 3; ++k)
        for (double dir : {-1.0, 1.0}) {
          std::array<double, 3> r = q;
          r[k] = std::nextafter(r[k], dir * INFINITY);
          queries.push_back(r);
        }
    }
  }
  for (int i = 0; i < 2000; ++i) queries.push_back({rng.uniform(-1.2, 1.2), rng.uniform(-1.2, 1.2), rng.uniform(-1.2, 1.2)});
  std::size_t on_boundary = 0, disagree = 0;
  for (const auto& q : queries) {
    const bool strict = all_facets(d, q.data(), -1, true), closed = all_facets(d, q.data(), -1, false);
    on_boundary += closed && !strict;
    disagree += d.strictly_inside(q.data()) != strict;
    disagree += d.inside_or_on(q.data()) != closed;
    for (int skip : {0, static_cast<int>(rng.integer(0, static_cast<long>(d.num_facets()) - 1))})
      disagree += d.inside_or_on(q.data(), skip) != all_facets(d, q.data(), skip, false);
  }
  std::printf("%zu facets (%zu pieces), %zu queries, %zu on the hull\n", d.num_facets(), d.num_pieces(), queries.size(), on_boundary);
  EXPECT_GT(on_boundary, 100u);
  EXPECT_EQ(disagree, 0u);
}

namespace {
// A 5 x 5 grid on each face of the unit cube, 200 random points inside, all rotated about
// three axes: the grid points meant for the faces and edges end up a rounding error
// inside the hull or off its hull triangles' planes.
// faces: per grid point, how many faces it was meant for (3 at corners, 2 on edges).
// An n x n grid (n + 1 points a side) and 200 random points, rotated by a, b, c.
std::vector<double> rotated_face_grid(std::uint64_t seed, std::vector<int>& faces, int n = 4, double a = 0.7, double b = 0.4,
                                      double c = 0.2) {
  std::vector<double> xyz = snowglobe::testing::cube_face_grid(n, faces);
  snowglobe::testing::Rng rng(seed);
  for (int i = 0; i < 200; ++i) xyz.insert(xyz.end(), {rng.uniform(0, 1), rng.uniform(0, 1), rng.uniform(0, 1)});
  snowglobe::testing::rotate(xyz, a, b, c);
  return xyz;
}
}  // namespace

// The rotated face grid: within the coplanarity tolerance every grid point is on the
// boundary and the points on the cube's edges split its twelve edges into 48
// subsegments, as without the rotation. Taken exactly, some grid points are interior
// points a rounding error from a face (features of that size).
TEST(BoundaryGeometry, PointsARoundingErrorFromTheBoundaryAreOnIt) {
  namespace sc = snowglobe::core;
  std::vector<int> faces;
  const std::vector<double> xyz = rotated_face_grid(snowglobe::testing::test_seed(34), faces);
  const std::size_t grid = faces.size();
  sc::Delaunay dt;
  dt.insert_range(xyz);
  snowglobe::refine::detail::Domain exact, merged;
  exact.init(dt, 0);
  merged.init(dt, 1e-8);
  std::size_t on_exact = 0, on_merged = 0, interior = 0;
  for (sc::VertexId v = 0; v < dt.vertex_capacity(); ++v) {
    if (v < grid) on_exact += exact.on_boundary(v), on_merged += merged.on_boundary(v);
    else interior += merged.on_boundary(v);
  }
  std::printf("exactly: %zu of %zu grid points on the boundary, %zu subsegments; within 1e-8: %zu, %zu subsegments, %zu "
              "points joined a facet\n",
              on_exact, grid, exact.num_subsegments(), on_merged, merged.num_subsegments(), merged.num_near_vertices());
  ASSERT_LT(on_exact, grid) << "the rotation left every grid point on the hull: the test tests nothing";
  EXPECT_EQ(on_merged, grid);
  EXPECT_EQ(interior, 0u) << "a random interior point was put on the boundary";
  EXPECT_EQ(merged.num_facets(), 6u);
  EXPECT_EQ(merged.num_subsegments(), 48u);
  EXPECT_EQ(merged.num_protected(), 0u);
  // Each grid point is on as many facets as faces it was meant for.
  for (sc::VertexId v = 0; v < grid; ++v) {
    int on = 0;
    for (std::size_t f = 0; f < merged.num_facets(); ++f) on += merged.on_facet(v, static_cast<int>(f));
    EXPECT_EQ(on, faces[v]) << "grid point " << v;
  }
}

// Grids of 3 to 6 points a side under 30 rotations: always six facets, every grid point
// on as many as it was meant for. (Three nearly collinear points along an edge make a
// hull triangle with no plane to speak of; growing facets from it first left it a
// facet of its own.)
TEST(BoundaryGeometry, RotatedFaceGridsHaveSixFacets) {
  namespace sc = snowglobe::core;
  snowglobe::testing::Rng rng(snowglobe::testing::test_seed(36));
  int wrong = 0, points_off = 0;
  for (int t = 0; t < 30; ++t) {
    const int n = 3 + t % 4;
    std::vector<int> faces;
    const std::vector<double> xyz =
        rotated_face_grid(static_cast<std::uint64_t>(t), faces, n, rng.uniform(0, 3), rng.uniform(0, 3), rng.uniform(0, 3));
    sc::Delaunay dt;
    dt.insert_range(xyz);
    snowglobe::refine::detail::Domain d;
    d.init(dt, 1e-8);
    if (d.num_facets() != 6) {
      ++wrong;
      std::printf("rotation %d (grid %d): %zu facets\n", t, n, d.num_facets());
    }
    for (sc::VertexId v = 0; v < faces.size(); ++v) {
      int on = 0;
      for (std::size_t f = 0; f < d.num_facets(); ++f) on += d.on_facet(v, static_cast<int>(f));
      points_off += on != faces[v];
    }
  }
  EXPECT_EQ(wrong, 0);
  EXPECT_EQ(points_off, 0);
}

// A thin box rotated about two axes: its rectangles' corners are a rounding error off
// one plane, so each splits into two exactly planar triangles (pieces). Within the
// coplanarity tolerance they are the box's six facets again, with twelve segments and
// no small input angle; taken exactly, the diagonals are segments at 1.1 degrees to the
// long edges, and their corners acute.
TEST(BoundaryGeometry, NearlyCoplanarPiecesFormOneFacet) {
  namespace sc = snowglobe::core;
  std::vector<double> xyz;
  for (double x : {0.0, 1.0})
    for (double y : {0.0, 1.0})
      for (double z : {0.0, 0.02}) xyz.insert(xyz.end(), {x, y, z});
  snowglobe::testing::Rng rng(snowglobe::testing::test_seed(33));
  for (int i = 0; i < 20; ++i) xyz.insert(xyz.end(), {rng.uniform(0, 1), rng.uniform(0, 1), rng.uniform(0, 0.02)});
  snowglobe::testing::rotate(xyz, 0.3, 0.5);
  sc::Delaunay dt;
  dt.insert_range(xyz);
  snowglobe::refine::detail::Domain exact, merged;
  exact.init(dt, 0);
  merged.init(dt, 1e-8);
  std::printf("exactly: %zu facets, %zu segments, %zu acute vertices; within 1e-8: %zu facets of %zu pieces, %zu segments\n",
              exact.num_facets(), exact.num_segments(), exact.num_protected(), merged.num_facets(), merged.num_pieces(),
              merged.num_segments());
  ASSERT_GT(exact.num_facets(), 6u) << "the rotation left the faces planar: the test tests nothing";
  EXPECT_EQ(exact.num_pieces(), exact.num_facets());
  EXPECT_GT(exact.num_protected(), 0u);
  EXPECT_EQ(merged.num_facets(), 6u);
  EXPECT_EQ(merged.num_pieces(), exact.num_pieces());
  EXPECT_EQ(merged.num_segments(), 12u);
  EXPECT_EQ(merged.num_protected(), 0u);
  // Each corner is on three facets, whatever pieces it is on.
  for (sc::VertexId v = 0; v < 8; ++v) {
    int on = 0;
    for (std::size_t f = 0; f < merged.num_facets(); ++f) on += merged.on_facet(v, static_cast<int>(f));
    EXPECT_EQ(on, 3) << "corner " << v;
  }
  // The hull tests are still the exact hull's: every input point is inside or on it.
  for (std::size_t i = 0; i < xyz.size(); i += 3) EXPECT_TRUE(merged.inside_or_on(&xyz[i])) << "point " << i / 3;
  // The folds left: the exact facets meet at a rounding error from flat; the merged ones
  // at right angles.
  EXPECT_LT(exact.fold_sine(), 1e-12);
  EXPECT_GT(merged.fold_sine(), 0.999);
  EXPECT_EQ(merged.flat_folds(), 0u);
  EXPECT_EQ(merged.fold_distance(), 0.0);
  // Rounded to 6 digits, as many input files are, the faces are 1e-7 from planar: the
  // default tolerance keeps the folds, and the fold diagnostic names a tolerance that
  // merges them.
  std::vector<double> coarse = xyz;
  for (double& c : coarse) {
    char text[32];
    std::snprintf(text, sizeof text, "%.6g", c);
    c = std::strtod(text, nullptr);
  }
  sc::Delaunay dc;
  dc.insert_range(coarse);
  snowglobe::refine::detail::Domain kept;
  kept.init(dc, 1e-8);
  std::printf("6 digits: %zu facets, fold sine %.2g, distance %.2g\n", kept.num_facets(), kept.fold_sine(), kept.fold_distance());
  ASSERT_GT(kept.num_facets(), 6u);
  EXPECT_LT(kept.fold_sine(), 1e-4);
  EXPECT_GT(kept.flat_folds(), 0u);
  // The box is 0.02 thick, 2e4 times the distance that merges its folds: they are
  // rounding, and merging them leaves it a box.
  EXPECT_GT(kept.fold_width(), 1e4 * kept.fold_distance());
  snowglobe::refine::detail::Domain suggested;
  suggested.init(dc, 10 * kept.fold_distance());
  EXPECT_EQ(suggested.num_facets(), 6u);
}

namespace {
// x moved by o ulps (0 stays), and the i-th offset of the snapping windows: 0, 1, -1, ...
double step(double x, int o) {
  if (x == 0) return x;
  for (; o > 0; --o) x = std::nextafter(x, INFINITY);
  for (; o < 0; ++o) x = std::nextafter(x, -INFINITY);
  return x;
}
int off(int i) { return (i % 2 == 1) ? (i + 1) / 2 : -(i / 2); }

// The window search of snap_to_plane written plainly: offsets 0, 1, -1, ..., 4, -4 ulps
// on the two coordinates with the smaller normal components, by growing L1 distance,
// the third solved exactly; the first that is a double on the plane.
bool oracle_snap(const double* a, const double* b, const double* c, std::array<double, 3>& p) {
  const R3 A = lift(a), u = sub(lift(b), A), v = sub(lift(c), A);
  const R3 n = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  if (dot(n, sub(lift(p.data()), A)) == 0) return true;
  int k = 0;
  for (int i = 1; i < 3; ++i)
    if (abs(n[i]) > abs(n[k])) k = i;  // (the largest in rationals: ties as in doubles only by luck; see below)
  const int i1 = (k + 1) % 3, i2 = (k + 2) % 3;
  const Rational dd = dot(n, A);
  for (int s = 0; s <= 8; ++s)
    for (int i = 0; i <= 8; ++i)
      for (int j = 0; j <= 8; ++j) {
        if (i + j != s) continue;
        std::array<double, 3> q;
        q[static_cast<std::size_t>(i1)] = step(p[static_cast<std::size_t>(i1)], off(i));
        q[static_cast<std::size_t>(i2)] = step(p[static_cast<std::size_t>(i2)], off(j));
        const Rational xk = (dd - n[static_cast<std::size_t>(i1)] * to_rational(q[static_cast<std::size_t>(i1)]) -
                             n[static_cast<std::size_t>(i2)] * to_rational(q[static_cast<std::size_t>(i2)])) /
                            n[static_cast<std::size_t>(k)];
        const double x = snowglobe::solver::to_double(xk);
        if (!std::isfinite(x) || to_rational(x) != xk) continue;
        q[static_cast<std::size_t>(k)] = x;
        p = q;
        return true;
      }
  return false;
}
}  // namespace

// snap_to_plane skips the tries whose third coordinate cannot be a double (residues
// modulo the odd part of the normal) and the offsets of a coordinate the plane does
// not depend on: it must find exactly the point the plain search finds. Planes in
// general position, through an axis, axis-parallel; points that are hypotenuse
// midpoints (a double solution often exists), centroids, and random points nearby.
TEST(BoundaryGeometry, SnapToPlaneEqualsThePlainSearch) {
  snowglobe::testing::Rng rng(snowglobe::testing::test_seed(32));
  int found = 0, cases = 0;
  for (int t = 0; t < 3000; ++t) {
    double a[3], b[3], c[3];
    for (int k = 0; k < 3; ++k) a[k] = rng.uniform(-1, 1), b[k] = rng.uniform(-1, 1), c[k] = rng.uniform(-1, 1);
    if (t % 3 == 1) b[2] = a[2], c[2] = a[2] + 0.5;  // through an axis... (normal with a zero component)
    if (t % 3 == 1) c[0] = a[0], c[1] = a[1];
    if (t % 5 == 2) a[2] = b[2] = c[2] = 0.375;  // axis-parallel
    std::array<double, 3> p;
    const int kind = t % 3;
    for (int k = 0; k < 3; ++k)
      p[static_cast<std::size_t>(k)] = kind == 0 ? 0.5 * (a[k] + b[k]) : (kind == 1 ? (a[k] + b[k] + c[k]) / 3 : a[k] + rng.uniform(-1e-3, 1e-3));
    std::array<double, 3> mine = p, theirs = p;
    // (The oracle breaks a tie between equal largest normal components by rationals;
    // snap_to_plane by the rounded doubles. They pick the same axis unless the rounded
    // components tie, which these inputs do not hit.)
    const bool ok = snowglobe::refine::detail::snap_to_plane(a, b, c, mine);
    const bool ok2 = oracle_snap(a, b, c, theirs);
    ++cases;
    found += ok;
    EXPECT_EQ(ok, ok2) << "case " << t;
    if (ok && ok2) {
      EXPECT_EQ(mine, theirs) << "case " << t;
    }
  }
  std::printf("%d of %d points snapped onto their plane\n", found, cases);
  EXPECT_GT(found, cases / 10);
  EXPECT_LT(found, cases);
}

// project_to_plane puts a point that is off its plane by anything from an ulp to a
// hundredth of the scale within a few ulps of it (the exact distance, in rationals:
// |orient| / |n|), leaves points on the plane exactly where they are, and keeps the
// point's position along the plane. Planes in general position and axis-parallel, at
// scales from 2^-120 to 2^150.
TEST(BoundaryGeometry, ProjectToPlaneLandsWithinAFewUlps) {
  const std::uint64_t seed = snowglobe::testing::test_seed(34);
  snowglobe::testing::Rng rng(seed);
  double worst = 0;  // the largest distance after projection, in ulps of the scale
  for (int t = 0; t < 3000; ++t) {
    const int e = static_cast<int>(rng.integer(-120, 150));
    auto pt = [&](double* x) {
      for (int k = 0; k < 3; ++k) x[k] = std::ldexp(rng.uniform(-1, 1), e);
    };
    double a[3], b[3], c[3];
    pt(a), pt(b), pt(c);
    if (t % 5 == 0) a[2] = b[2] = c[2] = std::ldexp(0.375, e);  // axis-parallel: exact
    const R3 A = lift(a), n = [&] {
      const R3 u = sub(lift(b), A), v = sub(lift(c), A);
      return R3{u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    }();
    const double n_len = std::sqrt(snowglobe::solver::to_double(dot(n, n)));
    // A point of the plane (the centroid, rounded), moved along the normal by h.
    std::array<double, 3> p;
    for (int k = 0; k < 3; ++k) p[static_cast<std::size_t>(k)] = (a[k] + b[k] + c[k]) / 3;
    const double h = std::ldexp(1.0, e) * std::pow(10.0, -static_cast<double>(rng.integer(2, 16)));
    for (int k = 0; k < 3; ++k) p[static_cast<std::size_t>(k)] += h * snowglobe::solver::to_double(n[static_cast<std::size_t>(k)]) / n_len;
    const std::array<double, 3> before = p;
    snowglobe::refine::detail::project_to_plane(a, b, c, p);
    const double d = std::fabs(snowglobe::solver::to_double(dot(sub(lift(p.data()), A), n))) / n_len;
    const double ulp = std::ldexp(std::numeric_limits<double>::epsilon(), e);
    worst = std::max(worst, d / ulp);
    ASSERT_LE(d, 4 * ulp) << "seed " << seed << ", case " << t << ": " << d << " from the plane";
    // The motion is along the normal: by about h, not sideways.
    const double moved = std::hypot(p[0] - before[0], p[1] - before[1], p[2] - before[2]);
    ASSERT_LE(moved, h + 8 * ulp) << "seed " << seed << ", case " << t;
    // On the plane exactly: unchanged.
    std::array<double, 3> on = {a[0], a[1], a[2]};
    snowglobe::refine::detail::project_to_plane(a, b, c, on);
    ASSERT_EQ(on, (std::array<double, 3>{a[0], a[1], a[2]})) << "case " << t;
    if (t % 5 == 0) {
      EXPECT_EQ(d, 0.0) << "an axis-parallel plane's projection is exact, case " << t;
    }
  }
  std::printf("seed %llu: farthest from the plane after projection %.2f ulps of the scale\n",
              static_cast<unsigned long long>(seed), worst);
}

namespace {
// The window search of snap_to_line written plainly: along the coordinate k in which
// ab moves most (by the rounded differences), offsets 0, 1, -1, ..., 4, -4 ulps, the
// other two solved exactly; the first point that is a double on the line.
bool oracle_snap_line(const double* a, const double* b, std::array<double, 3>& p) {
  const R3 A = lift(a), d = sub(lift(b), A);
  auto on_line = [&](const R3& q) {  // q - a parallel to d
    const R3 e = sub(q, A);
    return e[0] * d[1] - e[1] * d[0] == 0 && e[1] * d[2] - e[2] * d[1] == 0 && e[0] * d[2] - e[2] * d[0] == 0;
  };
  if (on_line(lift(p.data()))) return true;
  int k = 0;
  for (int i = 1; i < 3; ++i)
    if (std::fabs(b[i] - a[i]) > std::fabs(b[k] - a[k])) k = i;
  for (int i = 0; i <= 8; ++i) {
    std::array<double, 3> q;
    q[static_cast<std::size_t>(k)] = step(p[static_cast<std::size_t>(k)], off(i));
    const Rational t = (to_rational(q[static_cast<std::size_t>(k)]) - A[static_cast<std::size_t>(k)]) / d[static_cast<std::size_t>(k)];
    bool ok = true;
    for (int j = 0; j < 3 && ok; ++j) {
      if (j == k) continue;
      const Rational x = A[static_cast<std::size_t>(j)] + t * d[static_cast<std::size_t>(j)];
      const double y = snowglobe::solver::to_double(x);
      ok = std::isfinite(y) && to_rational(y) == x;
      q[static_cast<std::size_t>(j)] = y;
    }
    if (ok) {
      p = q;
      return true;
    }
  }
  return false;
}
}  // namespace

// snap_to_line estimates each coordinate in doubles and tries the doubles of its error
// window with an exact predicate, falling back to rationals when the window is wide: it
// must find exactly the point the plain rational search finds. Segments in general
// position, axis-parallel and in a coordinate plane, crossing 0 (the estimate cancels:
// the fallback), with a midpoint on a coordinate plane (the window holds 0: the
// fallback), at scales 1e-3..1e3; points that are midpoints (a double solution
// often exists), thirds, and random points nearby.
TEST(BoundaryGeometry, SnapToLineEqualsThePlainSearch) {
  snowglobe::testing::Rng rng(snowglobe::testing::test_seed(33));
  int found = 0, cases = 0;
  for (int t = 0; t < 6000; ++t) {
    const double scale = std::pow(10.0, rng.uniform(-3, 3));
    double a[3], b[3];
    for (int k = 0; k < 3; ++k) a[k] = scale * rng.uniform(-1, 1), b[k] = scale * rng.uniform(-1, 1);
    if (t % 4 == 1) b[1] = a[1], b[2] = a[2];  // axis-parallel
    if (t % 4 == 2) b[2] = a[2];               // in a coordinate plane
    if (t % 7 == 3)
      for (int k = 0; k < 3; ++k) b[k] = -a[k] * rng.uniform(0.5, 2);  // through (near) 0
    if (t % 11 == 5) b[(t / 11) % 3] = -a[(t / 11) % 3];  // the midpoint has a coordinate 0
    std::array<double, 3> p;
    const int kind = t % 3;
    for (int k = 0; k < 3; ++k)
      p[static_cast<std::size_t>(k)] = kind == 0 ? 0.5 * (a[k] + b[k])
                                                 : (kind == 1 ? a[k] + (b[k] - a[k]) / 3 : a[k] + scale * rng.uniform(-1e-6, 1e-6));
    if (t % 11 == 5)  // next to the midpoint with the 0 (kept: no subnormal), not on the line
      for (int k = 0; k < 3; ++k) {
        const double m = 0.5 * (a[k] + b[k]);
        p[static_cast<std::size_t>(k)] = m == 0 ? 0.0 : std::nextafter(m, INFINITY);
      }
    std::array<double, 3> mine = p, theirs = p;
    const bool ok = snowglobe::refine::detail::snap_to_line(a, b, mine);
    const bool ok2 = oracle_snap_line(a, b, theirs);
    ++cases;
    found += ok;
    EXPECT_EQ(ok, ok2) << "case " << t;
    if (ok && ok2) {
      EXPECT_EQ(mine, theirs) << "case " << t;
    }
  }
  std::printf("%d of %d points snapped onto their line\n", found, cases);
  EXPECT_GT(found, cases / 10);
  EXPECT_LT(found, cases);
}
