// The adaptive predicates against the GMP oracle, on inputs built to defeat floating
// point. Every family reports its seed; SNOWGLOBE_SEED reruns one.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include <snowglobe/predicates/insphere.hpp>
#include <snowglobe/predicates/orient.hpp>
#include <snowglobe/predicates/range.hpp>
#include <snowglobe/predicates/stats.hpp>

#include "support/exact_oracle.hpp"
#include "support/random.hpp"

namespace sp = snowglobe::predicates;
namespace st = snowglobe::testing;
using P = std::array<double, 3>;

namespace {

// Counts disagreements of all four predicates with the oracle over one configuration
// of five points (every predicate is checked on a rotation of the arguments as well).
struct Checker {
  long cases[4] = {0, 0, 0, 0};  // orient2d, orient3d, incircle, insphere
  long failures = 0;
  std::string first_failure;

  void fail(const char* what, const std::vector<P>& p) {
    if (failures++ == 0) {
      char buf[600];
      std::snprintf(buf, sizeof buf, "%s disagrees with the oracle on", what);
      first_failure = buf;
      for (const P& q : p) {
        std::snprintf(buf, sizeof buf, " (%.17g %.17g %.17g)", q[0], q[1], q[2]);
        first_failure += buf;
      }
    }
  }

  void orient3d(const P& a, const P& b, const P& c, const P& d) {
    ++cases[1];
    if (sp::orient3d(a.data(), b.data(), c.data(), d.data()) !=
        st::oracle_orient3d(a.data(), b.data(), c.data(), d.data()))
      fail("orient3d", {a, b, c, d});
  }
  void orient2d(const P& a, const P& b, const P& c) {
    ++cases[0];
    if (sp::orient2d(a.data(), b.data(), c.data()) != st::oracle_orient2d(a.data(), b.data(), c.data()))
      fail("orient2d", {a, b, c});
  }
  void incircle(const P& a, const P& b, const P& c, const P& d) {
    ++cases[2];
    if (sp::incircle(a.data(), b.data(), c.data(), d.data()) !=
        st::oracle_incircle(a.data(), b.data(), c.data(), d.data()))
      fail("incircle", {a, b, c, d});
  }
  void insphere(const P& a, const P& b, const P& c, const P& d, const P& e) {
    ++cases[3];
    if (sp::insphere(a.data(), b.data(), c.data(), d.data(), e.data()) !=
        st::oracle_insphere(a.data(), b.data(), c.data(), d.data(), e.data()))
      fail("insphere", {a, b, c, d, e});
  }
  void report(const char* family) const {
    std::printf("[ %-8s ] checked orient2d %ld, orient3d %ld, incircle %ld, insphere %ld\n",
                family, cases[0], cases[1], cases[2], cases[3]);
  }
};

P nudge(const P& p, st::Rng& rng, int max_ulps) {
  P q = p;
  for (double& x : q) {
    const long k = rng.integer(-max_ulps, max_ulps);
    for (long i = 0; i < std::labs(k); ++i) x = std::nextafter(x, k > 0 ? INFINITY : -INFINITY);
  }
  return q;
}

P random_point(st::Rng& rng, double lo, double hi) {
  return {rng.uniform(lo, hi), rng.uniform(lo, hi), rng.uniform(lo, hi)};
}

// A point on the sphere (c, r) from the rational parametrisation, rounded to doubles.
P sphere_point(st::Rng& rng, const P& c, double r) {
  const double u = rng.uniform(-2, 2), v = rng.uniform(-2, 2), s = u * u + v * v + 1;
  return {c[0] + r * 2 * u / s, c[1] + r * 2 * v / s, c[2] + r * (u * u + v * v - 1) / s};
}

void check_all(Checker& ch, const std::array<P, 5>& p) {
  const auto& [a, b, c, d, e] = p;
  ch.orient2d(a, b, c);
  ch.orient2d(c, a, d);
  ch.orient3d(a, b, c, d);
  ch.orient3d(b, c, d, e);
  ch.incircle(a, b, c, d);
  ch.incircle(b, c, d, e);
  ch.insphere(a, b, c, d, e);
  ch.insphere(e, a, b, c, d);
}

}  // namespace

TEST(Predicates, ConventionsOnAKnownTetrahedron) {
  const double o[3] = {0, 0, 0}, x[3] = {1, 0, 0}, y[3] = {0, 1, 0}, z[3] = {0, 0, 1};
  const double in[3] = {0.1, 0.1, 0.1}, out[3] = {2, 2, 2};
  EXPECT_EQ(sp::orient3d(o, x, y, z), sp::Sign::Positive);
  EXPECT_EQ(sp::orient3d(o, y, x, z), sp::Sign::Negative);
  EXPECT_EQ(sp::orient2d(o, x, y), sp::Sign::Positive);
  EXPECT_EQ(sp::insphere(o, x, y, z, in), sp::Sign::Positive);
  EXPECT_EQ(sp::insphere(o, x, y, z, out), sp::Sign::Negative);
  EXPECT_EQ(sp::insphere(o, y, x, z, in), sp::Sign::Negative);
  EXPECT_EQ(sp::incircle(o, x, y, in), sp::Sign::Positive);
  const double on[3] = {1, 1, 1};  // on the circumsphere of o, x, y, z
  EXPECT_EQ(sp::insphere(o, x, y, z, on), sp::Sign::Zero);
}

TEST(Predicates, RandomPointsAgreeWithOracle) {
  st::Rng rng(st::test_seed(1001));
  Checker ch;
  const long n = st::scaled(150000);
  for (long i = 0; i < n; ++i) {
    const double s = (i % 2) ? 1.0 : 1e3;
    std::array<P, 5> p;
    for (P& q : p) q = random_point(rng, -s, s);
    check_all(ch, p);
  }
  ch.report("random");
  EXPECT_EQ(ch.failures, 0) << ch.first_failure;
}

TEST(Predicates, NearCoplanarAndNearCosphericalAgreeWithOracle) {
  st::Rng rng(st::test_seed(1002));
  Checker ch;
  sp::reset_predicate_stats();
  const long n = st::scaled(150000);
  for (long i = 0; i < n; ++i) {
    // Four points a few ulps off one plane, a fifth off the plane too.
    const P a = random_point(rng, -1, 1), b = random_point(rng, -1, 1), c = random_point(rng, -1, 1);
    auto on_plane = [&](double s, double t) {
      P d;
      for (int k = 0; k < 3; ++k) d[k] = a[k] + s * (b[k] - a[k]) + t * (c[k] - a[k]);
      return nudge(d, rng, 4);
    };
    std::array<P, 5> p{a, b, c, on_plane(rng.uniform(-2, 2), rng.uniform(-2, 2)),
                       on_plane(rng.uniform(-2, 2), rng.uniform(-2, 2))};
    check_all(ch, p);
    // Five points a few ulps off one sphere.
    const P centre = random_point(rng, -1, 1);
    const double r = rng.uniform(0.1, 10);
    std::array<P, 5> q;
    for (P& x : q) x = nudge(sphere_point(rng, centre, r), rng, 2);
    check_all(ch, q);
  }
  ch.report("neardeg");
  EXPECT_EQ(ch.failures, 0) << ch.first_failure;
  EXPECT_GT(sp::predicate_stats().orient3d_adaptive, 0u) << "the family must reach the adaptive stages";
  EXPECT_GT(sp::predicate_stats().insphere_adaptive, 0u);
}

TEST(Predicates, MixedMagnitudesReachTheExactStage) {
  // Coordinates with random exponents: differences round, so stages C and D run.
  st::Rng rng(st::test_seed(1003));
  Checker ch;
  sp::reset_predicate_stats();
  const long n = st::scaled(100000);
  auto coord = [&] { return std::ldexp(rng.uniform(-1, 1), static_cast<int>(rng.integer(-30, 30))); };
  for (long i = 0; i < n; ++i) {
    const P a{coord(), coord(), coord()}, b{coord(), coord(), coord()}, c{coord(), coord(), coord()};
    auto on_plane = [&](double s, double t) {
      P d;
      for (int k = 0; k < 3; ++k) d[k] = a[k] + s * (b[k] - a[k]) + t * (c[k] - a[k]);
      return nudge(d, rng, 2);
    };
    std::array<P, 5> p{a, b, c, on_plane(rng.uniform(-1, 1), rng.uniform(-1, 1)),
                       on_plane(rng.uniform(-1, 1), rng.uniform(-1, 1))};
    check_all(ch, p);
    // Exactly cospherical integer points shifted by a mixed-magnitude offset.
    static const std::vector<P> sphere = [] {
      std::vector<P> pts;  // integer points with x²+y²+z² = 15²
      for (int x = -15; x <= 15; ++x)
        for (int y = -15; y <= 15; ++y)
          for (int z = -15; z <= 15; ++z)
            if (x * x + y * y + z * z == 225) pts.push_back({double(x), double(y), double(z)});
      return pts;
    }();
    const P off{std::ldexp(1.0, 20) + 0.5, -std::ldexp(1.0, 25), 0.25};
    std::array<P, 5> q;
    for (P& x : q) {
      x = sphere[rng.integer(0, static_cast<long>(sphere.size()) - 1)];
      for (int k = 0; k < 3; ++k) x[k] = x[k] * 0.75 + off[k];
    }
    check_all(ch, q);
    // Five points on one plane z = const with mixed-magnitude x, y: exactly degenerate,
    // yet the differences round, so only the exact stage can decide.
    const double z = coord();
    std::array<P, 5> flat;
    for (P& x : flat) x = {coord(), coord(), z};
    check_all(ch, flat);
  }
  ch.report("mixed");
  EXPECT_EQ(ch.failures, 0) << ch.first_failure;
  EXPECT_GT(sp::predicate_stats().exact_stage, 0u) << "the family must reach stage D";
}

TEST(Predicates, IntegerLatticesAtBothEndsOfTheRange) {
  st::Rng rng(st::test_seed(1004));
  Checker ch;
  const long n = st::scaled(150000);
  const int scales[] = {0, sp::kMaxExponent - 4, sp::kMinExponent, sp::kMinExponent + 20, 60};
  long zeros = 0;
  for (long i = 0; i < n; ++i) {
    const int e = scales[i % 5];
    std::array<P, 5> p;
    for (P& q : p)
      for (double& x : q) x = std::ldexp(static_cast<double>(rng.integer(-3, 3)), e);
    // At the lower end every nonzero coordinate must be admissible: use 2^e * k, k != 0.
    check_all(ch, p);
    zeros += sp::insphere(p[0].data(), p[1].data(), p[2].data(), p[3].data(), p[4].data()) == sp::Sign::Zero;
  }
  ch.report("lattice");
  EXPECT_EQ(ch.failures, 0) << ch.first_failure;
  EXPECT_GT(zeros, n / 40) << "a lattice family must contain exact degeneracies";
}

// Points in an axis-parallel plane (orient3d answers 0 from a zero difference column
// without the adaptive stages), and next to one: a single coordinate one ulp off the
// plane, and planes at the smallest and huge admissible offsets.
TEST(Predicates, AxisParallelPlanesAgreeWithOracle) {
  st::Rng rng(st::test_seed(1006));
  Checker ch;
  const long n = st::scaled(40000);
  const double offsets[] = {0.0, 0.5, -3.25, 0x1p-140, 0x1p-100, 0x1p+170, 0.1};  // all admissible
  long zeros = 0;
  for (long i = 0; i < n; ++i) {
    const int axis = static_cast<int>(i % 3);
    const double level = offsets[(i / 3) % 7];
    std::array<P, 5> p;
    for (P& q : p) {
      q = random_point(rng, -1, 1);
      q[static_cast<std::size_t>(axis)] = level;
    }
    if (i % 2) {  // one coordinate just off the plane
      double& x = p[rng.integer(0, 4)][static_cast<std::size_t>(axis)];
      x = std::nextafter(x, rng.integer(0, 1) ? INFINITY : -INFINITY);
      if (!sp::is_admissible(x)) x = level;
    }
    check_all(ch, p);
    zeros += sp::orient3d(p[0].data(), p[1].data(), p[2].data(), p[3].data()) == sp::Sign::Zero;
  }
  ch.report("planes");
  EXPECT_EQ(ch.failures, 0) << ch.first_failure;
  EXPECT_GT(zeros, n / 3) << "the family must contain exactly coplanar quadruples";
}

TEST(Predicates, HugeAndTinyNearDegenerate) {
  st::Rng rng(st::test_seed(1005));
  Checker ch;
  const long n = st::scaled(60000);
  for (long i = 0; i < n; ++i) {
    const int e = (i % 2) ? sp::kMaxExponent - 2 : sp::kMinExponent + 60;
    const P centre{0.0, 0.0, 0.0};
    std::array<P, 5> q;
    for (P& x : q) {
      x = nudge(sphere_point(rng, centre, 1.0), rng, 3);
      for (double& c : x) {
        c = std::ldexp(c, e);
        if (!sp::is_admissible(c)) c = 0.0;
      }
    }
    check_all(ch, q);
  }
  ch.report("extremes");
  EXPECT_EQ(ch.failures, 0) << ch.first_failure;
}

TEST(Range, AdmissibleCoordinates) {
  EXPECT_TRUE(sp::is_admissible(0.0));
  EXPECT_TRUE(sp::is_admissible(-0.0));
  EXPECT_TRUE(sp::is_admissible(1.0));
  EXPECT_TRUE(sp::is_admissible(sp::kMaxMagnitude));
  EXPECT_TRUE(sp::is_admissible(-sp::kMinMagnitude));
  EXPECT_FALSE(sp::is_admissible(std::nextafter(sp::kMaxMagnitude, INFINITY)));
  EXPECT_FALSE(sp::is_admissible(std::nextafter(sp::kMinMagnitude, 0.0)));
  EXPECT_FALSE(sp::is_admissible(NAN));
  EXPECT_FALSE(sp::is_admissible(INFINITY));
  EXPECT_FALSE(sp::is_admissible(-INFINITY));
  EXPECT_FALSE(sp::is_admissible(4.9e-324));
}

TEST(Range, ValidatePointNamesTheOffendingValue) {
  const double good[3] = {1, 2, 3};
  EXPECT_NO_THROW(sp::validate_point(good, 0));
  const double bad[3] = {1, NAN, 3};
  try {
    sp::validate_point(bad, 17);
    FAIL() << "NaN accepted";
  } catch (const sp::CoordinateOutOfRange& e) {
    EXPECT_EQ(e.point_index(), 17u);
    EXPECT_EQ(e.axis(), 1);
    const std::string msg = e.what();
    EXPECT_NE(msg.find("point 17"), std::string::npos) << msg;
    EXPECT_NE(msg.find("coordinate y"), std::string::npos) << msg;
    EXPECT_NE(msg.find("nan"), std::string::npos) << msg;
  }
  const double huge[3] = {1e300, 0, 0};
  EXPECT_THROW(sp::validate_point(huge, 0), sp::CoordinateOutOfRange);
  const double tiny[3] = {0, 0, 1e-300};
  try {
    sp::validate_point(tiny, 3);
    FAIL() << "1e-300 accepted";
  } catch (const sp::CoordinateOutOfRange& e) {
    EXPECT_NE(std::string(e.what()).find("1e-300"), std::string::npos) << e.what();
  }
}
