// Root isolation against outside oracles: FLINT's real-root count and Arb's certified
// complex roots (on the square-free part, as Arb requires), for random and Mignotte-type
// polynomials of degree <= 16. Built only when FLINT and Arb are installed.
#include <gtest/gtest.h>

#include <arb_fmpz_poly.h>
#include <flint/fmpz_poly.h>

#include <snowglobe/solver/root_isolation.hpp>

#include "support/polynomials.hpp"
#include "support/random.hpp"

namespace ss = snowglobe::solver;
namespace st = snowglobe::testing;

namespace {

struct FlintPoly {
  fmpz_poly_t p;
  explicit FlintPoly(const ss::UPoly& u) {
    fmpz_poly_init(p);
    for (int i = 0; i <= u.degree(); ++i) fmpz_poly_set_coeff_mpz(p, i, u.coefficient(i).backend().data());
  }
  FlintPoly() { fmpz_poly_init(p); }
  ~FlintPoly() { fmpz_poly_clear(p); }
};

// FLINT's own square-free part, independent of solver/.
void squarefree(FlintPoly& out, const FlintPoly& in) {
  FlintPoly d, g;
  fmpz_poly_derivative(d.p, in.p);
  fmpz_poly_gcd(g.p, in.p, d.p);
  fmpz_poly_div(out.p, in.p, g.p);
}

void check(const ss::UPoly& u, const char* what) {
  const auto roots = ss::isolate_real_roots(u);
  FlintPoly p(u), q;
  squarefree(q, p);
  const slong n = fmpz_poly_num_real_roots(q.p);
  ASSERT_EQ(static_cast<slong>(roots.size()), n) << what << ": " << u.str();
  const slong deg = fmpz_poly_degree(q.p);
  if (deg <= 0) return;
  acb_ptr arb_roots = _acb_vec_init(deg);
  arb_fmpz_poly_complex_roots(arb_roots, q.p, 0, 256);
  // Real roots come with an exactly zero imaginary part; each must sit in exactly one
  // of our isolating intervals (refined to 200 bits).
  std::vector<double> real_mid;
  std::vector<ss::RootInterval> fine = roots;
  for (auto& r : fine) ss::refine_root(u, r, 200);
  slong real = 0;
  for (slong i = 0; i < deg; ++i) {
    if (!arb_is_zero(acb_imagref(arb_roots + i))) continue;
    ++real;
    // The enclosure [m - r, m + r] as rationals through arf/mag.
    arb_t re;
    arb_init(re);
    arb_set(re, acb_realref(arb_roots + i));
    int hits = 0;
    for (const auto& r : fine) {
      arb_t lo, hi;
      arb_init(lo);
      arb_init(hi);
      fmpq_t ql, qh;
      fmpq_init(ql);
      fmpq_init(qh);
      fmpz_set_mpz(fmpq_numref(ql), numerator(r.lo).backend().data());
      fmpz_set_mpz(fmpq_denref(ql), denominator(r.lo).backend().data());
      fmpz_set_mpz(fmpq_numref(qh), numerator(r.hi).backend().data());
      fmpz_set_mpz(fmpq_denref(qh), denominator(r.hi).backend().data());
      arb_set_fmpq(lo, ql, 300);
      arb_set_fmpq(hi, qh, 300);
      arb_t iv;
      arb_init(iv);
      arb_union(iv, lo, hi, 300);
      hits += arb_overlaps(iv, re);
      arb_clear(iv);
      fmpq_clear(ql);
      fmpq_clear(qh);
      arb_clear(lo);
      arb_clear(hi);
    }
    ASSERT_EQ(hits, 1) << what << ": Arb root " << i << " of " << u.str();
    arb_clear(re);
  }
  ASSERT_EQ(real, n) << what << ": Arb and FLINT disagree on " << u.str();
  _acb_vec_clear(arb_roots, deg);
}

}  // namespace

TEST(RootIsolationOracles, RandomPolynomialsAgreeWithFlintAndArb) {
  st::Rng rng(st::test_seed(4301));
  for (long k = 0; k < st::scaled(300); ++k) {
    std::vector<ss::Integer> c;
    const int degree = 1 + static_cast<int>(k % 16);
    for (int i = 0; i <= degree; ++i) c.emplace_back(rng.integer(-1000, 1000));
    if (c.back() == 0) c.back() = 1;
    check(ss::UPoly(c), "random");
    // Multiple roots: multiply by the square of a factor.
    const ss::UPoly f = ss::UPoly::from_roots({ss::Rational(rng.integer(-9, 9), rng.integer(1, 5))});
    check(ss::UPoly(c) * f * f, "with a double root");
  }
}

TEST(RootIsolationOracles, MignottePolynomialsAgreeWithFlintAndArb) {
  for (int n = 3; n <= 16; ++n)
    for (long a : {10L, 100L, 1000L}) {
      const ss::UPoly mig = st::mignotte(n, a);
      check(mig, "mignotte");
    }
}
