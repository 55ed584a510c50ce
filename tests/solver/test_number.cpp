// The number layer: exact conversions, and intervals that always enclose the exact
// result (checked with rationals).
#include <gtest/gtest.h>

#include <cmath>

#include <snowglobe/solver/number.hpp>

#include "support/random.hpp"

namespace ss = snowglobe::solver;
namespace st = snowglobe::testing;

TEST(Number, DoublesConvertToRationalsExactly) {
  st::Rng rng(st::test_seed(4101));
  for (long i = 0; i < st::scaled(20000); ++i) {
    const double x = std::ldexp(rng.uniform(-1, 1), static_cast<int>(rng.integer(-300, 300)));
    const ss::Rational q = ss::to_rational(x);
    ASSERT_EQ(ss::to_double(q), x);
    // A dyadic rational: the denominator is a power of two.
    const ss::Integer d = denominator(q);
    ASSERT_EQ(d & (d - 1), 0);
    const ss::Rational third = q / 3;
    ASSERT_LE(ss::to_rational(ss::to_double_down(third)), third);
    ASSERT_GE(ss::to_rational(ss::to_double_up(third)), third);
  }
}

TEST(Number, IntervalsEncloseExactResults) {
  st::Rng rng(st::test_seed(4102));
  for (long i = 0; i < st::scaled(20000); ++i) {
    const double a = rng.uniform(-10, 10), b = rng.uniform(-10, 10), c = rng.uniform(-1, 1);
    const ss::DoubleInterval A(a), B(b), C(c);
    const ss::Rational qa = ss::to_rational(a), qb = ss::to_rational(b), qc = ss::to_rational(c);
    const ss::Rational exact = (qa * qb - qc) * qa + qb;
    const ss::DoubleInterval r = (A * B - C) * A + B;
    ASSERT_LE(ss::to_rational(r.lo()), exact);
    ASSERT_GE(ss::to_rational(r.hi()), exact);
    const ss::DoubleInterval s = sqr(A - B);
    ASSERT_LE(ss::to_rational(s.lo()), (qa - qb) * (qa - qb));
    ASSERT_GE(ss::to_rational(s.hi()), (qa - qb) * (qa - qb));
    if (r.certain_sign() != 0) {
      ASSERT_EQ(r.certain_sign(), exact.sign());
    }

    const ss::MpfrInterval M = (ss::MpfrInterval(qa, 64) * ss::MpfrInterval(qb, 64) - ss::MpfrInterval(qc, 64)) *
                                   ss::MpfrInterval(qa, 64) + ss::MpfrInterval(qb, 64);
    ASSERT_TRUE(M.contains(exact));
    const ss::MpfrInterval root = sqrt(ss::MpfrInterval(qa * qa, 80));
    ASSERT_LE(ss::to_rational(root.lo_double()), abs(qa));
    ASSERT_GE(ss::to_rational(root.hi_double()), abs(qa));
  }
  // Precision decides what an interval can: 1 + 2^-100 - 1 needs more than 64 bits.
  const ss::Rational tiny = ss::Rational(1) / (ss::Integer(1) << 100);
  const ss::MpfrInterval lo = ss::MpfrInterval(1 + tiny, 64) - ss::MpfrInterval(ss::Rational(1), 64);
  const ss::MpfrInterval hi = ss::MpfrInterval(1 + tiny, 256) - ss::MpfrInterval(ss::Rational(1), 256);
  EXPECT_EQ(lo.certain_sign(), 0);
  EXPECT_EQ(hi.certain_sign(), 1);
}
