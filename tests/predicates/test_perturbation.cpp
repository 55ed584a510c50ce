// Symbolic perturbation: against an independent Leibniz-expansion oracle, and its
// invariants (never zero, antisymmetric, agrees with the unperturbed sign).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <numeric>

#include <snowglobe/predicates/insphere.hpp>
#include <snowglobe/predicates/orient.hpp>
#include <snowglobe/predicates/perturbation.hpp>

#include "support/exact_oracle.hpp"
#include "support/random.hpp"

namespace sp = snowglobe::predicates;
namespace st = snowglobe::testing;
using P = std::array<double, 3>;

namespace {

// Small lattices are full of coplanar, cospherical and coincident points.
P lattice_point(st::Rng& rng, int range) {
  return {double(rng.integer(-range, range)), double(rng.integer(-range, range)),
          double(rng.integer(-range, range))};
}

std::array<std::uint32_t, 5> distinct_ids(st::Rng& rng) {
  std::array<std::uint32_t, 5> ids;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    bool fresh;
    do {
      ids[i] = static_cast<std::uint32_t>(rng.integer(0, 1000000));
      fresh = std::find(ids.begin(), ids.begin() + i, ids[i]) == ids.begin() + i;
    } while (!fresh);
  }
  return ids;
}

sp::Sign sos3(const std::array<P, 5>& p, const std::array<std::uint32_t, 5>& id, std::array<int, 4> o) {
  return sp::orient3d_sos(p[o[0]].data(), p[o[1]].data(), p[o[2]].data(), p[o[3]].data(), id[o[0]],
                          id[o[1]], id[o[2]], id[o[3]]);
}
sp::Sign sos4(const std::array<P, 5>& p, const std::array<std::uint32_t, 5>& id, std::array<int, 5> o) {
  return sp::insphere_sos(p[o[0]].data(), p[o[1]].data(), p[o[2]].data(), p[o[3]].data(),
                          p[o[4]].data(), id[o[0]], id[o[1]], id[o[2]], id[o[3]], id[o[4]]);
}

template <std::size_t N>
int parity(const std::array<int, N>& perm) {
  int inv = 0;
  for (std::size_t i = 0; i < N; ++i)
    for (std::size_t j = i + 1; j < N; ++j) inv += perm[i] > perm[j];
  return inv % 2;
}

}  // namespace

TEST(Perturbation, AgreesWithLeibnizOracleOnDegenerateLattices) {
  st::Rng rng(st::test_seed(2001));
  const long n = st::scaled(6000);
  long degenerate3 = 0, degenerate4 = 0, coplanar5 = 0;
  for (long i = 0; i < n; ++i) {
    const int range = 1 + static_cast<int>(i % 3);
    std::array<P, 5> p;
    for (P& q : p) q = lattice_point(rng, range);
    if (i % 7 == 0) p[3] = p[1];                       // coincident points, distinct ids
    if (i % 5 == 0) for (P& q : p) q[2] = q[0] + q[1];  // all five coplanar
    const auto id = distinct_ids(rng);
    const double* pts[5] = {p[0].data(), p[1].data(), p[2].data(), p[3].data(), p[4].data()};

    const sp::Sign o = sos3(p, id, {0, 1, 2, 3});
    ASSERT_NE(o, sp::Sign::Zero);
    ASSERT_EQ(o, st::oracle_orient3d_sos(pts, id.data())) << "case " << i;
    degenerate3 += sp::orient3d(pts[0], pts[1], pts[2], pts[3]) == sp::Sign::Zero;

    const sp::Sign s = sos4(p, id, {0, 1, 2, 3, 4});
    ASSERT_NE(s, sp::Sign::Zero);
    ASSERT_EQ(s, st::oracle_insphere_sos(pts, id.data())) << "case " << i;
    degenerate4 += sp::insphere(pts[0], pts[1], pts[2], pts[3], pts[4]) == sp::Sign::Zero;
    coplanar5 += i % 5 == 0;
  }
  std::printf("[ sos      ] %ld cases: %ld orient3d and %ld insphere decided by perturbation, %ld all coplanar\n",
              n, degenerate3, degenerate4, coplanar5);
  EXPECT_GT(degenerate3, n / 10);
  EXPECT_GT(degenerate4, n / 10);
}

TEST(Perturbation, AntisymmetricAndConsistentWithUnperturbedSign) {
  st::Rng rng(st::test_seed(2002));
  const long n = st::scaled(20000);
  for (long i = 0; i < n; ++i) {
    std::array<P, 5> p;
    for (P& q : p) q = lattice_point(rng, 1 + static_cast<int>(i % 2));
    const auto id = distinct_ids(rng);
    std::array<int, 5> perm5{0, 1, 2, 3, 4};
    const sp::Sign base4 = sos4(p, id, perm5);
    const sp::Sign plain4 = sp::insphere(p[0].data(), p[1].data(), p[2].data(), p[3].data(), p[4].data());
    if (plain4 != sp::Sign::Zero) {
      ASSERT_EQ(base4, plain4);
    }
    std::shuffle(perm5.begin(), perm5.end(), rng.engine());
    const sp::Sign permuted4 = sos4(p, id, perm5);
    ASSERT_EQ(permuted4, parity(perm5) ? -base4 : base4) << "case " << i;

    std::array<int, 4> perm4{0, 1, 2, 3};
    const sp::Sign base3 = sos3(p, id, perm4);
    std::shuffle(perm4.begin(), perm4.end(), rng.engine());
    ASSERT_EQ(sos3(p, id, perm4), parity(perm4) ? -base3 : base3) << "case " << i;
  }
}

TEST(Perturbation, DependsOnlyOnTheOrderOfIndices) {
  st::Rng rng(st::test_seed(2003));
  const long n = st::scaled(5000);
  for (long i = 0; i < n; ++i) {
    std::array<P, 5> p;
    for (P& q : p) q = lattice_point(rng, 1);
    auto id = distinct_ids(rng);
    const sp::Sign before = sos4(p, id, {0, 1, 2, 3, 4});
    const sp::Sign before3 = sos3(p, id, {0, 1, 2, 3});
    // An order-preserving relabelling: multiply by 3 and add 7.
    for (auto& x : id) x = 3 * x + 7;
    ASSERT_EQ(sos4(p, id, {0, 1, 2, 3, 4}), before);
    ASSERT_EQ(sos3(p, id, {0, 1, 2, 3}), before3);
  }
}

TEST(Perturbation, CosphericalSignIsOrientationOfTheOthers) {
  // Devillers–Teillaud: the highest index decides when the other four span a tet.
  const double a[3] = {1, 0, 0}, b[3] = {0, 1, 0}, c[3] = {0, 0, 1}, d[3] = {-1, 0, 0},
               e[3] = {0, -1, 0};
  ASSERT_EQ(sp::insphere(a, b, c, d, e), sp::Sign::Zero);
  // e has the highest index: perturbing its lift upward moves it outside the sphere of
  // the positively oriented tet (a, b, c, d) iff ... the sign follows orient3d(a, b, c, d).
  const sp::Sign o = sp::orient3d(a, b, c, d);
  ASSERT_NE(o, sp::Sign::Zero);
  const sp::Sign s = sp::insphere_sos(a, b, c, d, e, 0, 1, 2, 3, 4);
  // Raising e's lift moves it above the lifted sphere plane: outside.
  EXPECT_EQ(s, o == sp::Sign::Positive ? sp::Sign::Negative : sp::Sign::Positive);
}
