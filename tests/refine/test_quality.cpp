// Quality measures on tets with known answers, and the circumcentre against the exact
// rational one.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include <snowglobe/refine/quality.hpp>
#include <snowglobe/solver/number.hpp>

#include "support/random.hpp"

namespace sr = snowglobe::refine;
namespace ss = snowglobe::solver;
namespace st = snowglobe::testing;

TEST(Quality, RegularTetrahedron) {
  const double a[3] = {1, 1, 1}, b[3] = {1, -1, -1}, c[3] = {-1, 1, -1}, d[3] = {-1, -1, 1};
  const sr::TetQuality q = sr::tet_quality(a, c, b, d);
  EXPECT_NEAR(q.rho, sr::kRegularRho, 1e-14);
  EXPECT_NEAR(q.sigma_normalized, 1.0, 1e-14);
  EXPECT_NEAR(q.aspect_ratio, 1.0, 1e-14);
  EXPECT_NEAR(q.shortest_edge, std::sqrt(8.0), 1e-14);
  EXPECT_NEAR(q.circumradius, std::sqrt(3.0), 1e-14);
  for (double t : q.dihedral) EXPECT_NEAR(t, std::acos(1.0 / 3.0), 1e-14);
  EXPECT_GT(q.volume, 0);
}

TEST(Quality, CornerTetrahedronAndOrientation) {
  const double o[3] = {0, 0, 0}, x[3] = {1, 0, 0}, y[3] = {0, 1, 0}, z[3] = {0, 0, 1};
  const sr::TetQuality q = sr::tet_quality(o, x, y, z);
  EXPECT_NEAR(q.volume, 1.0 / 6.0, 1e-15);
  EXPECT_NEAR(q.circumradius, std::sqrt(3.0) / 2, 1e-15);
  std::array<double, 6> got = q.dihedral, want = {std::numbers::pi / 2, std::numbers::pi / 2, std::numbers::pi / 2,
                                                   std::acos(1 / std::sqrt(3.0)), std::acos(1 / std::sqrt(3.0)),
                                                   std::acos(1 / std::sqrt(3.0))};
  std::sort(got.begin(), got.end());
  std::sort(want.begin(), want.end());
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(got[i], want[i], 1e-14);
  EXPECT_LT(sr::tet_quality(o, y, x, z).volume, 0) << "volume is signed";
}

TEST(Quality, SliversAndFlatTets) {
  // Four points near the corners of a unit square, lifted alternately by h: a sliver.
  for (double h : {1e-1, 1e-4, 1e-9}) {
    const double a[3] = {0, 0, 0}, b[3] = {1, 0, h}, c[3] = {1, 1, 0}, d[3] = {0, 1, h};
    const sr::TetQuality q = sr::tet_quality(a, b, c, d);
    EXPECT_LT(q.rho, 1.0) << "a sliver has a good radius-edge ratio";
    EXPECT_NEAR(q.shortest_edge, std::sqrt(1 + h * h), 1e-15);
    EXPECT_NEAR(q.sigma, std::fabs(q.volume) / std::pow(1 + h * h, 1.5), 1e-15);
    EXPECT_LT(q.min_dihedral, 4 * h);
    EXPECT_GT(q.max_dihedral, std::numbers::pi - 4 * h);
  }
  const double a[3] = {0, 0, 0}, b[3] = {1, 0, 0}, c[3] = {0, 1, 0}, d[3] = {1, 1, 0};
  const sr::TetQuality flat = sr::tet_quality(a, b, c, d);
  EXPECT_EQ(flat.volume, 0);
  EXPECT_TRUE(std::isinf(flat.circumradius));
  EXPECT_TRUE(std::isinf(flat.rho));
  EXPECT_FALSE(std::isnan(flat.min_dihedral));
}

TEST(Quality, CircumcentreMatchesExactRationalOne) {
  st::Rng rng(st::test_seed(5001));
  for (long i = 0; i < st::scaled(5000); ++i) {
    double p[4][3];
    for (auto& q : p)
      for (double& x : q) x = rng.uniform(-1, 1) + 100;  // away from the origin
    double c[3];
    ASSERT_TRUE(sr::circumcenter(p[0], p[1], p[2], p[3], c));
    // Exact: solve 2 (p_i - p_0) . x = |p_i|² - |p_0|² by Cramer's rule in Q.
    ss::Rational m[3][3], r[3];
    for (int k = 0; k < 3; ++k) {
      ss::Rational n0 = 0, nk = 0;
      for (int j = 0; j < 3; ++j) {
        m[k][j] = 2 * (ss::to_rational(p[k + 1][j]) - ss::to_rational(p[0][j]));
        n0 += ss::to_rational(p[0][j]) * ss::to_rational(p[0][j]);
        nk += ss::to_rational(p[k + 1][j]) * ss::to_rational(p[k + 1][j]);
      }
      r[k] = nk - n0;
    }
    auto det3 = [](ss::Rational a[3][3]) {
      return a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
             a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
    };
    const ss::Rational D = det3(m);
    const sr::TetQuality q = sr::tet_quality(p[0], p[1], p[2], p[3]);
    for (int k = 0; k < 3; ++k) {
      ss::Rational mk[3][3];
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) mk[a][b] = (b == k) ? r[a] : m[a][b];
      const double exact = ss::to_double(det3(mk) / D);
      // Relative to the circumradius and the conditioning (rho) of the tet.
      ASSERT_NEAR(c[k], exact, 1e-12 * q.circumradius * std::max(1.0, q.rho * q.rho)) << "case " << i;
    }
  }
}

namespace {
// The dihedral angle at edge (i, j) the textbook way, in long double: the angle between
// the components of k - i and l - i orthogonal to the edge.
long double textbook_dihedral(const double* const p[4], int i, int j) {
  int o[2], m = 0;
  for (int k = 0; k < 4; ++k)
    if (k != i && k != j) o[m++] = k;
  long double e[3], u[3], w[3];
  for (int c = 0; c < 3; ++c) {
    e[c] = static_cast<long double>(p[j][c]) - p[i][c];
    u[c] = static_cast<long double>(p[o[0]][c]) - p[i][c];
    w[c] = static_cast<long double>(p[o[1]][c]) - p[i][c];
  }
  const long double ee = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
  const long double ue = (u[0] * e[0] + u[1] * e[1] + u[2] * e[2]) / ee, we = (w[0] * e[0] + w[1] * e[1] + w[2] * e[2]) / ee;
  long double uu = 0, ww = 0, uw = 0;
  for (int c = 0; c < 3; ++c) {
    const long double a = u[c] - ue * e[c], b = w[c] - we * e[c];
    uu += a * a, ww += b * b, uw += a * b;
  }
  return std::acos(std::clamp(uw / std::sqrt(uu * ww), -1.0L, 1.0L));
}
}  // namespace

// tet_quality's dihedral angles (from face area vectors) against the textbook formula,
// and has_dihedral_below against them, on random tets with random thresholds.
TEST(Quality, DihedralAnglesAndTheirThresholdTest) {
  st::Rng rng(st::test_seed(77));
  const double a[3] = {1, 1, 1}, b[3] = {1, -1, -1}, c[3] = {-1, 1, -1}, d[3] = {-1, -1, 1};
  const double regular = std::acos(1.0 / 3.0);
  for (const bool flip : {false, true}) {
    const double* q[4] = {a, flip ? c : b, flip ? b : c, d};
    EXPECT_TRUE(sr::has_dihedral_below(q[0], q[1], q[2], q[3], regular + 1e-9));
    EXPECT_FALSE(sr::has_dihedral_below(q[0], q[1], q[2], q[3], regular - 1e-9));
  }
  const long n = st::scaled(20000);
  long compared = 0;
  for (long it = 0; it < n; ++it) {
    double pts[4][3];
    for (auto& p : pts)
      for (double& x : p) x = rng.uniform(-1, 1);
    const double* p[4] = {pts[0], pts[1], pts[2], pts[3]};
    const sr::TetQuality tq = sr::tet_quality(p[0], p[1], p[2], p[3]);
    for (int e = 0; e < 6; ++e) {
      const long double ref = textbook_dihedral(p, sr::kTetEdges[e][0], sr::kTetEdges[e][1]);
      ASSERT_NEAR(tq.dihedral[static_cast<std::size_t>(e)], static_cast<double>(ref), 1e-9) << "tet " << it << " edge " << e;
    }
    const double angle = rng.uniform(0.01, 3.1);
    if (std::fabs(tq.min_dihedral - angle) < 1e-9) continue;
    ++compared;
    EXPECT_EQ(sr::has_dihedral_below(p[0], p[1], p[2], p[3], angle), tq.min_dihedral < angle)
        << "tet " << it << ", threshold " << angle << " rad, min dihedral " << tq.min_dihedral;
  }
  EXPECT_GT(compared, n / 2);
}
