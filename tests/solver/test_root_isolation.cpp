// Root isolation against Sturm sequences (an independent implementation over gmpxx),
// on random, constructed and Mignotte-type polynomials of degree <= 16.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include <snowglobe/solver/root_isolation.hpp>

#include "support/polynomials.hpp"
#include "support/random.hpp"
#include "support/sturm.hpp"

namespace ss = snowglobe::solver;
namespace st = snowglobe::testing;

namespace {

mpq_class to_mpq(const ss::Rational& x) { return mpq_class(x.str()); }

std::vector<mpq_class> to_mpq(const ss::UPoly& p) {
  std::vector<mpq_class> c;
  for (const ss::Integer& x : p.coefficients()) c.emplace_back(x.str());
  return c;
}

// Every interval holds exactly one root, the intervals are ordered and disjoint, and
// together they hold every real root.
void check_isolation(const ss::UPoly& p, const std::vector<ss::RootInterval>& roots) {
  const auto c = to_mpq(p);
  ASSERT_EQ(static_cast<long>(roots.size()), st::sturm_count_all(c)) << p.str();
  for (std::size_t i = 0; i < roots.size(); ++i) {
    const ss::RootInterval& r = roots[i];
    if (r.is_exact()) {
      ASSERT_EQ(p.sign_at(r.lo), 0) << p.str();
    } else {
      ASSERT_LT(r.lo, r.hi);
      ASSERT_NE(p.sign_at(r.lo), 0);
      ASSERT_NE(p.sign_at(r.hi), 0);
      ASSERT_EQ(st::sturm_count(c, to_mpq(r.lo), to_mpq(r.hi)), 1) << p.str() << " interval " << i;
    }
    if (i > 0) {
      ASSERT_LE(roots[i - 1].hi, r.lo) << "intervals overlap";
    }
    if (i > 0 && roots[i - 1].is_exact() && r.is_exact()) {
      ASSERT_LT(roots[i - 1].hi, r.lo);
    }
  }
}

ss::UPoly random_poly(st::Rng& rng, int degree, long range) {
  std::vector<ss::Integer> c;
  for (int i = 0; i <= degree; ++i) c.emplace_back(rng.integer(-range, range));
  if (c.back() == 0) c.back() = 1;
  return ss::UPoly(c);
}

}  // namespace

TEST(RootIsolation, ConstructedRationalRootsWithMultiplicity) {
  st::Rng rng(st::test_seed(4001));
  const long n = st::scaled(300);
  for (long k = 0; k < n; ++k) {
    const int count = 1 + static_cast<int>(k % 8);
    std::vector<ss::Rational> roots;
    for (int i = 0; i < count; ++i) roots.emplace_back(rng.integer(-50, 50), rng.integer(1, 12));
    roots.push_back(roots[0]);  // a double root
    const ss::UPoly p = ss::UPoly::from_roots(roots);
    auto iso = ss::isolate_real_roots(p);
    check_isolation(p, iso);
    std::sort(roots.begin(), roots.end());
    roots.erase(std::unique(roots.begin(), roots.end()), roots.end());
    ASSERT_EQ(iso.size(), roots.size());
    for (std::size_t i = 0; i < roots.size(); ++i) {
      ASSERT_TRUE(iso[i].lo <= roots[i] && roots[i] <= iso[i].hi);
      // g = x - root vanishes exactly there; g = x - root - 1/1000 does not.
      const ss::UPoly g = ss::UPoly::from_roots({roots[i]});
      ASSERT_EQ(ss::sign_at_root(p, iso[i], g), 0);
      const ss::UPoly h = ss::UPoly::from_roots({roots[i] + ss::Rational(1, 1000)});
      ASSERT_EQ(ss::sign_at_root(p, iso[i], h), -1);
    }
  }
}

TEST(RootIsolation, RandomIntegerPolynomialsAgreeWithSturm) {
  st::Rng rng(st::test_seed(4002));
  const long n = st::scaled(400);
  long total_roots = 0;
  for (long k = 0; k < n; ++k) {
    const ss::UPoly p = random_poly(rng, 1 + static_cast<int>(k % 16), k % 2 ? 10 : 1000000);
    const auto iso = ss::isolate_real_roots(p);
    check_isolation(p, iso);
    total_roots += static_cast<long>(iso.size());
  }
  std::printf("[ roots    ] %ld polynomials, %ld real roots isolated\n", n, total_roots);
}

TEST(RootIsolation, MignottePolynomialsWithClusteredRoots) {
  // x^n - 2 (a x - 1)^2 has two roots within about a^-(n+2)/2 of 1/a.
  for (int n = 3; n <= 16; ++n) {
    for (long a : {10L, 100L, 1000L}) {
      const ss::UPoly p = st::mignotte(n, a);
      const auto iso = ss::isolate_real_roots(p);
      check_isolation(p, iso);
      int near = 0;
      for (const auto& r : iso) near += r.lo < ss::Rational(2, a) && r.hi > 0;
      EXPECT_EQ(near, 2) << "n = " << n << ", a = " << a;
    }
  }
}

TEST(RootIsolation, RefinementAndSignsAtIrrationalRoots) {
  st::Rng rng(st::test_seed(4003));
  for (long k = 0; k < st::scaled(100); ++k) {
    const ss::UPoly p = random_poly(rng, 2 + static_cast<int>(k % 9), 100);
    auto iso = ss::isolate_real_roots(p);
    for (auto& r : iso) {
      ss::RootInterval fine = r;
      ss::refine_root(p, fine, 200);
      ASSERT_TRUE(fine.is_exact() || fine.width() <= ss::Rational(1, ss::Integer(1) << 200));
      ASSERT_TRUE(r.lo <= fine.lo && fine.hi <= r.hi);
      if (!fine.is_exact()) {
        ASSERT_EQ(st::sturm_count(to_mpq(p), to_mpq(fine.lo), to_mpq(fine.hi)), 1);
      }
      // The sign of another polynomial there, against evaluation at the refined
      // midpoint where g has no root in the refined interval.
      const ss::UPoly g = random_poly(rng, 1 + static_cast<int>(k % 5), 100);
      ss::RootInterval work = r;
      const int s = ss::sign_at_root(p, work, g);
      if (!fine.is_exact() && st::sturm_count(to_mpq(g), to_mpq(fine.lo), to_mpq(fine.hi)) == 0) {
        ASSERT_EQ(s, g.sign_at((fine.lo + fine.hi) / 2));
      }
    }
  }
}

TEST(RootIsolation, ZeroPolynomialIsAnError) {
  EXPECT_THROW(ss::isolate_real_roots(ss::UPoly()), std::invalid_argument);
  EXPECT_TRUE(ss::isolate_real_roots(ss::UPoly(std::vector<ss::Integer>{5})).empty());
}
