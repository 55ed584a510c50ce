// Adaptive stages of orient2d and orient3d.
// orient2d follows Shewchuk 1997 (section 4.3) exactly, so his bounds apply:
//   B: the exact determinant of the rounded differences, with an error bound for the
//      roundoff of the differences;
//   C: exact when the differences were exact; otherwise add the first-order effect of
//      the difference tails, with its own bound;
//   D: the exact determinant of the original coordinates.
// orient3d replaces B and C by one double-double stage B' (bound derived below), which
// decides nearly everything that is not exactly degenerate, and is exact outright
// when no operation rounded; then B (exact, when the differences were exact) or D.
#include <snowglobe/predicates/expansion.hpp>
#include <snowglobe/predicates/orient.hpp>
#include <snowglobe/predicates/stats.hpp>

#include "double_double.hpp"

#include <cfloat>

static_assert(FLT_EVAL_METHOD == 0, "predicates need double evaluation without excess precision");

namespace snowglobe::predicates::detail {

namespace {
using expansion::Expansion;
namespace ex = expansion;

constexpr double kResultBound = (3.0 + 8.0 * kEps) * kEps * kMargin;
constexpr double kCcwBoundB = (2.0 + 12.0 * kEps) * kEps * kMargin;
constexpr double kCcwBoundC = (9.0 + 64.0 * kEps) * kEps * kEps * kMargin;
constexpr double kO3dBoundDD = (64.0 + 1024.0 * kEps) * kEps * kEps * kMargin;

Expansion diff(const double* p, const double* q, int axis) { return Expansion::difference(p[axis], q[axis]); }
}  // namespace

Sign orient2d_exact(const double* a, const double* b, const double* c) {
  ++predicate_stats().exact_stage;
  const Expansion ux = diff(b, a, 0), uy = diff(b, a, 1);
  const Expansion vx = diff(c, a, 0), vy = diff(c, a, 1);
  return (ux * vy - uy * vx).sign();
}

Sign orient3d_exact(const double* a, const double* b, const double* c, const double* d) {
  ++predicate_stats().exact_stage;
  const Expansion ux = diff(b, a, 0), uy = diff(b, a, 1), uz = diff(b, a, 2);
  const Expansion vx = diff(c, a, 0), vy = diff(c, a, 1), vz = diff(c, a, 2);
  const Expansion wx = diff(d, a, 0), wy = diff(d, a, 1), wz = diff(d, a, 2);
  return (uz * (vx * wy - wx * vy) + vz * (wx * uy - ux * wy) + wz * (ux * vy - vx * uy)).sign();
}

Sign orient2d_adapt(const double* a, const double* b, const double* c, double detsum) noexcept {
  ++predicate_stats().orient2d_adaptive;
  const double ux = b[0] - a[0], uy = b[1] - a[1];
  const double vx = c[0] - a[0], vy = c[1] - a[1];
  double B[4];
  const int blen = ex::two_products_diff(ux, vy, uy, vx, B);
  double det = ex::estimate(blen, B);
  if (std::fabs(det) >= kCcwBoundB * detsum) return ex::sign(blen, B);

  const double uxt = ex::two_diff_tail(b[0], a[0], ux), uyt = ex::two_diff_tail(b[1], a[1], uy);
  const double vxt = ex::two_diff_tail(c[0], a[0], vx), vyt = ex::two_diff_tail(c[1], a[1], vy);
  if (uxt == 0.0 && uyt == 0.0 && vxt == 0.0 && vyt == 0.0) return ex::sign(blen, B);

  const double errbound = kCcwBoundC * detsum + kResultBound * std::fabs(det);
  det += (ux * vyt + vy * uxt) - (uy * vxt + vx * uyt);
  if (std::fabs(det) >= errbound) return sign_of(det);
  return orient2d_exact(a, b, c);
}

Sign orient3d_adapt(const double* a, const double* b, const double* c, const double* d,
                    double permanent) noexcept {
  ++predicate_stats().orient3d_adaptive;
  const double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
  const double vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
  const double wx = d[0] - a[0], wy = d[1] - a[1], wz = d[2] - a[2];

  const double uxt = ex::two_diff_tail(b[0], a[0], ux), uyt = ex::two_diff_tail(b[1], a[1], uy),
               uzt = ex::two_diff_tail(b[2], a[2], uz);
  const double vxt = ex::two_diff_tail(c[0], a[0], vx), vyt = ex::two_diff_tail(c[1], a[1], vy),
               vzt = ex::two_diff_tail(c[2], a[2], vz);
  const double wxt = ex::two_diff_tail(d[0], a[0], wx), wyt = ex::two_diff_tail(d[1], a[1], wy),
               wzt = ex::two_diff_tail(d[2], a[2], wz);
  const bool exact_differences = uxt == 0.0 && uyt == 0.0 && uzt == 0.0 && vxt == 0.0 &&
                                 vyt == 0.0 && vzt == 0.0 && wxt == 0.0 && wyt == 0.0 && wzt == 0.0;
  // Exact small-integer differences (integer grids): the plain determinant is exact.
  if (exact_differences && small_integers({ux, uy, uz, vx, vy, vz, wx, wy, wz}))
    return sign_of(uz * (vx * wy - wx * vy) + vz * (wx * uy - ux * wy) + wz * (ux * vy - vx * uy));

  // Stage B': the determinant of the rounded differences in double-double plus the
  // first-order effect of their tails (Shewchuk's stage-C correction term).
  // Bound (our derivation, for this evaluation order, in units of eps² permanent):
  // double-double 2x2 minors 4, times z 7, two sums 15; the correction in double has
  // depth 7 and magnitude <= 3 eps permanent, so rounds by <= 21; neglected orders
  // ((1 + eps)^3 - 1 - 3 eps) < 3.01; combining <= 4, plus eps |det|. 64 covers 43.
  {
    DDEval dd;
    const DD m1 = dd.sub(dd.product(vx, wy), dd.product(wx, vy));
    const DD m2 = dd.sub(dd.product(wx, uy), dd.product(ux, wy));
    const DD m3 = dd.sub(dd.product(ux, vy), dd.product(vx, uy));
    const DD D = dd.add(dd.add(dd.mul(m1, uz), dd.mul(m2, vz)), dd.mul(m3, wz));
    if (exact_differences && dd.exact()) return dd_sign(D);
    double correction = 0.0;
    if (!exact_differences)
      correction = (uz * ((vx * wyt + wy * vxt) - (vy * wxt + wx * vyt)) + uzt * (vx * wy - vy * wx)) +
                   (vz * ((wx * uyt + uy * wxt) - (wy * uxt + ux * wyt)) + vzt * (wx * uy - wy * ux)) +
                   (wz * ((ux * vyt + vy * uxt) - (uy * vxt + vx * uyt)) + wzt * (ux * vy - uy * vx));
    const double det = D.hi + (D.lo + correction);
    if (std::fabs(det) > kO3dBoundDD * permanent + kResultBound * std::fabs(det)) return sign_of(det);
  }
  if (!exact_differences) return orient3d_exact(a, b, c, d);

  // Stage B: exact determinant of the (exact) differences.
  // det = uz (vx wy - wx vy) + vz (wx uy - ux wy) + wz (ux vy - vx uy)
  double m[4], s1[8], s2[8], s3[8], s12[16], fin[24];
  int len = ex::two_products_diff(vx, wy, wx, vy, m);
  const int l1 = ex::scale(len, m, uz, s1);
  len = ex::two_products_diff(wx, uy, ux, wy, m);
  const int l2 = ex::scale(len, m, vz, s2);
  len = ex::two_products_diff(ux, vy, vx, uy, m);
  const int l3 = ex::scale(len, m, wz, s3);
  const int l12 = ex::sum(l1, s1, l2, s2, s12);
  const int flen = ex::sum(l12, s12, l3, s3, fin);
  return ex::sign(flen, fin);
}

}  // namespace snowglobe::predicates::detail
