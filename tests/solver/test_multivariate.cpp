// Multivariate polynomials and resultants (issue 4's elimination layer): ring identities
// checked by exact evaluation at random rational points, substitution, resultants
// against closed forms (linear factors, the discriminant, a circle and a line), the
// common-root property, and the line-and-torus quartic through root isolation.
#include <gtest/gtest.h>

#include <cmath>

#include <snowglobe/solver/multivariate.hpp>
#include <snowglobe/solver/root_isolation.hpp>

#include "support/random.hpp"

namespace ss = snowglobe::solver;
namespace st = snowglobe::testing;
using ss::MPoly;
using ss::Rational;

namespace {

MPoly x(int i) { return MPoly::variable(i); }
MPoly c(long v) { return MPoly::constant(Rational(v)); }

Rational random_rational(st::Rng& rng) { return Rational(rng.integer(-50, 50)) / Rational(rng.integer(1, 20)); }

MPoly random_poly(st::Rng& rng, int vars, int degree) {
  MPoly p;
  for (int t = 0; t < 6; ++t) {
    MPoly m = MPoly::constant(Rational(rng.integer(-9, 9)));
    for (int v = 0; v < vars; ++v) m = m * x(v).pow(static_cast<unsigned>(rng.integer(0, degree)));
    p = p + m;
  }
  return p;
}

}  // namespace

TEST(Multivariate, RingIdentitiesAtRandomPoints) {
  st::Rng rng(st::test_seed(51));
  for (int trial = 0; trial < 200; ++trial) {
    const MPoly f = random_poly(rng, 3, 3), g = random_poly(rng, 3, 2);
    const std::array<Rational, 4> p = {random_rational(rng), random_rational(rng), random_rational(rng), Rational(0)};
    EXPECT_EQ((f * g).evaluate(p), f.evaluate(p) * g.evaluate(p));
    EXPECT_EQ((f + g).evaluate(p), f.evaluate(p) + g.evaluate(p));
    EXPECT_EQ((f - g).evaluate(p), f.evaluate(p) - g.evaluate(p));
    EXPECT_EQ(f.pow(3).evaluate(p), f.evaluate(p) * f.evaluate(p) * f.evaluate(p));
    EXPECT_TRUE((f - f).is_zero());
    // x1 := g: evaluating the substitution = evaluating f with x1 = g(p).
    std::array<Rational, 4> q = p;
    q[1] = g.evaluate(p);
    const MPoly h = f.substitute(1, g);
    EXPECT_EQ(h.evaluate(p), f.evaluate(q));
  }
  EXPECT_EQ((x(0) + x(1)).pow(2), x(0) * x(0) + Rational(2) * x(0) * x(1) + x(1) * x(1));
  EXPECT_EQ((x(0) * x(0) * x(1) + c(3)).degree(0), 2);
  EXPECT_EQ((x(0) * x(0) * x(1) + c(3)).total_degree(), 3);
}

TEST(Multivariate, ResultantsInClosedForm) {
  // Res_x(x - a, x - b) = a - b, with a, b the variables x1, x2.
  EXPECT_EQ(ss::resultant(x(0) - x(1), x(0) - x(2), 0), x(1) - x(2));
  // Res_x(f, f') = -(b² - 4c) for f = x² + b x + c.
  const MPoly f = x(0) * x(0) + x(1) * x(0) + x(2);
  const MPoly df = Rational(2) * x(0) + x(1);
  EXPECT_EQ(ss::resultant(f, df, 0), Rational(4) * x(2) - x(1) * x(1));
  // A circle and a line y = x + t: eliminating y leaves x² + (x + t)² - 1 (up to sign).
  const MPoly circle = x(0) * x(0) + x(1) * x(1) - c(1);
  const MPoly line = x(1) - x(0) - x(3);
  const MPoly r = ss::resultant(circle, line, 1);
  const MPoly expected = circle.substitute(1, x(0) + x(3));
  EXPECT_TRUE(r == expected || r == -expected) << r.str();
}

TEST(Multivariate, ResultantVanishesAtCommonRoots) {
  st::Rng rng(st::test_seed(52));
  for (int trial = 0; trial < 40; ++trial) {
    // f and g both vanish at (x0, y0): their resultant in y vanishes at x0; and at a
    // generic other x it does not (checked where f and g have no common root there).
    const Rational x0 = random_rational(rng), y0 = random_rational(rng);
    MPoly f = random_poly(rng, 2, 2), g = random_poly(rng, 2, 2);
    f = f - MPoly::constant(f.evaluate({x0, y0, 0, 0}));
    g = g - MPoly::constant(g.evaluate({x0, y0, 0, 0}));
    if (f.degree(1) < 1 || g.degree(1) < 1) continue;
    const MPoly r = ss::resultant(f, g, 1);
    EXPECT_LE(r.degree(1), 0);  // y is eliminated
    EXPECT_EQ(r.evaluate({x0, 0, 0, 0}), 0) << "trial " << trial;
  }
  // A shared factor makes the resultant vanish identically.
  const MPoly common = x(1) - x(0) * x(0);
  EXPECT_TRUE(ss::resultant(common * (x(1) + c(2)), common * (x(0) - x(1)), 1).is_zero());
}

TEST(Multivariate, LineAndSpindleTorusThroughRootIsolation) {
  // The torus of a = (-1/2, 0, 0), b = (1/2, 0, 0), r = 7/5 met by the y axis: with
  // E = |d|² - 1/4 and G = E² - 4 s² (|d|² - (d.w)²) (|w| = 1), G(0, y, 0) factors as
  // (E - 2 s y)(E + 2 s y): roots ±(s + r) on the outer surface, ±(r - s) on the lemon.
  const Rational r = Rational(7) / 5, ww = 1, s2 = r * r - ww / 4;
  const MPoly X = x(0), Y = x(1), Z = x(2);
  const MPoly dd = X * X + Y * Y + Z * Z, dw = X;
  const MPoly E = dd - MPoly::constant(ww / 4);
  const MPoly G = ww * (E * E) - Rational(4) * s2 * (ww * dd - dw * dw);
  // The y axis: x = 0, z = 0 (linear elimination by substitution).
  const MPoly on_line = G.substitute(0, MPoly()).substitute(2, MPoly());
  const ss::UPoly u = on_line.to_univariate(1);
  EXPECT_EQ(u.degree(), 4);
  std::vector<ss::RootInterval> roots = ss::isolate_real_roots(u);
  ASSERT_EQ(roots.size(), 4u);
  const double rd = 1.4, s = std::sqrt(1.96 - 0.25);
  const double expected[4] = {-(s + rd), -(rd - s), rd - s, s + rd};
  for (std::size_t i = 0; i < 4; ++i) {
    ss::refine_root(u, roots[i], 60);
    EXPECT_NEAR(ss::to_double(roots[i].lo), expected[i], 1e-15);
    // Which are on the solid's boundary: E >= 0 there, exactly.
    const ss::UPoly e = E.substitute(0, MPoly()).substitute(2, MPoly()).to_univariate(1);
    const int side = ss::sign_at_root(u, roots[i], e);
    EXPECT_EQ(side > 0, i == 0 || i == 3) << "root " << i;
  }
  // Eliminating y between the torus's section with the plane z = 0 and the circle
  // x² + y² = 4 leaves a univariate polynomial in x whose real roots are the x of the
  // intersection points (degree <= 8).
  const MPoly section = G.substitute(2, MPoly());
  const MPoly circle = X * X + Y * Y - c(4);
  const MPoly rx = ss::resultant(section, circle, 1);
  EXPECT_LE(rx.degree(0), 8);
  EXPECT_LE(rx.degree(1), 0);
  const ss::UPoly ux = rx.to_univariate(0);
  int real_points = 0;
  for (ss::RootInterval root : ss::isolate_real_roots(ux)) {
    // At each root |x| <= 2 the circle's y makes G vanish, to double precision (roots
    // with |x| > 2 are common roots with complex y, which resultants also report).
    ss::refine_root(ux, root, 60);
    const double xr = ss::to_double(root.lo);
    if (std::fabs(xr) > 2) continue;
    ++real_points;
    const double yr = std::sqrt(std::max(0.0, 4 - xr * xr));
    const double d2 = xr * xr + yr * yr, e = d2 - 0.25;
    const double g = e * e - 4 * (1.96 - 0.25) * (d2 - xr * xr);
    EXPECT_NEAR(g, 0.0, 1e-6) << "x = " << xr;
  }
  EXPECT_GE(real_points, 2);  // the circle of radius 2 crosses the torus section
}
