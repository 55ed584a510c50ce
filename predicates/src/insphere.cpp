// Adaptive stages of incircle and insphere: B, the exact determinant of the rounded
// differences (exact whenever no difference rounded), then D, the exact determinant
// of the original coordinates.
#include <snowglobe/predicates/expansion.hpp>
#include <snowglobe/predicates/insphere.hpp>
#include <snowglobe/predicates/stats.hpp>

#include "double_double.hpp"

namespace snowglobe::predicates::detail {

namespace {
using expansion::Expansion;
namespace ex = expansion;

constexpr double kIccBoundB = (4.0 + 48.0 * kEps) * kEps * kMargin;
constexpr double kIspBoundDD = (128.0 + 4096.0 * kEps) * kEps * kEps * kMargin;
constexpr double kResultBound = (3.0 + 8.0 * kEps) * kEps * kMargin;

Expansion diff(const double* p, const double* q, int axis) { return Expansion::difference(p[axis], q[axis]); }

// h = m * (x² + y² [+ z²]) exactly; m has at most 24 components (h at most 288).
int lift_times(int mlen, const double* m, double x, double y, double z, double* h) {
  double t1[48], t2[96], acc[192], acc2[288];
  int l1 = ex::compress(ex::scale(mlen, m, x, t1), t1);
  int l2 = ex::compress(ex::scale(l1, t1, x, t2), t2);
  int alen = l2;
  std::copy(t2, t2 + l2, acc);
  l1 = ex::compress(ex::scale(mlen, m, y, t1), t1);
  l2 = ex::compress(ex::scale(l1, t1, y, t2), t2);
  alen = ex::sum(alen, acc, l2, t2, acc2);
  if (z == 0.0) {
    std::copy(acc2, acc2 + alen, h);
    return alen;
  }
  l1 = ex::compress(ex::scale(mlen, m, z, t1), t1);
  l2 = ex::compress(ex::scale(l1, t1, z, t2), t2);
  return ex::sum(alen, acc2, l2, t2, h);
}

bool all_zero(std::initializer_list<double> xs) {
  for (double x : xs)
    if (x != 0.0) return false;
  return true;
}
}  // namespace

Sign incircle_exact(const double* a, const double* b, const double* c, const double* d) {
  ++predicate_stats().exact_stage;
  const Expansion adx = diff(a, d, 0), ady = diff(a, d, 1);
  const Expansion bdx = diff(b, d, 0), bdy = diff(b, d, 1);
  const Expansion cdx = diff(c, d, 0), cdy = diff(c, d, 1);
  const Expansion alift = adx * adx + ady * ady, blift = bdx * bdx + bdy * bdy,
                  clift = cdx * cdx + cdy * cdy;
  return (alift * (bdx * cdy - cdx * bdy) + blift * (cdx * ady - adx * cdy) +
          clift * (adx * bdy - bdx * ady)).sign();
}

Sign insphere_exact(const double* a, const double* b, const double* c, const double* d,
                    const double* e) {
  ++predicate_stats().exact_stage;
  const Expansion ax = diff(a, e, 0), ay = diff(a, e, 1), az = diff(a, e, 2);
  const Expansion bx = diff(b, e, 0), by = diff(b, e, 1), bz = diff(b, e, 2);
  const Expansion cx = diff(c, e, 0), cy = diff(c, e, 1), cz = diff(c, e, 2);
  const Expansion dx = diff(d, e, 0), dy = diff(d, e, 1), dz = diff(d, e, 2);
  const Expansion ab = ax * by - bx * ay, bc = bx * cy - cx * by, cd = cx * dy - dx * cy;
  const Expansion da = dx * ay - ax * dy, ac = ax * cy - cx * ay, bd = bx * dy - dx * by;
  const Expansion abc = az * bc - bz * ac + cz * ab;
  const Expansion bcd = bz * cd - cz * bd + dz * bc;
  const Expansion cda = cz * da + dz * ac + az * cd;
  const Expansion dab = dz * ab + az * bd + bz * da;
  const Expansion alift = ax * ax + ay * ay + az * az, blift = bx * bx + by * by + bz * bz;
  const Expansion clift = cx * cx + cy * cy + cz * cz, dlift = dx * dx + dy * dy + dz * dz;
  return -((dlift * abc - clift * dab) + (blift * cda - alift * bcd)).sign();
}

Sign incircle_adapt(const double* a, const double* b, const double* c, const double* d,
                    double permanent) noexcept {
  ++predicate_stats().incircle_adaptive;
  const double adx = a[0] - d[0], bdx = b[0] - d[0], cdx = c[0] - d[0];
  const double ady = a[1] - d[1], bdy = b[1] - d[1], cdy = c[1] - d[1];
  double m[4], t1[32], t2[32], t12[64], t3[32], fin[96];
  int len = ex::two_products_diff(bdx, cdy, cdx, bdy, m);
  const int l1 = lift_times(len, m, adx, ady, 0.0, t1);
  len = ex::two_products_diff(cdx, ady, adx, cdy, m);
  const int l2 = lift_times(len, m, bdx, bdy, 0.0, t2);
  len = ex::two_products_diff(adx, bdy, bdx, ady, m);
  const int l3 = lift_times(len, m, cdx, cdy, 0.0, t3);
  const int l12 = ex::sum(l1, t1, l2, t2, t12);
  const int flen = ex::sum(l12, t12, l3, t3, fin);
  const double det = ex::estimate(flen, fin);
  if (std::fabs(det) >= kIccBoundB * permanent) return ex::sign(flen, fin);
  if (all_zero({ex::two_diff_tail(a[0], d[0], adx), ex::two_diff_tail(b[0], d[0], bdx),
                ex::two_diff_tail(c[0], d[0], cdx), ex::two_diff_tail(a[1], d[1], ady),
                ex::two_diff_tail(b[1], d[1], bdy), ex::two_diff_tail(c[1], d[1], cdy)})) {
    return ex::sign(flen, fin);
  }
  return incircle_exact(a, b, c, d);
}

Sign insphere_adapt(const double* a, const double* b, const double* c, const double* d,
                    const double* e, double permanent) noexcept {
  ++predicate_stats().insphere_adaptive;
  const double aex = a[0] - e[0], bex = b[0] - e[0], cex = c[0] - e[0], dex = d[0] - e[0];
  const double aey = a[1] - e[1], bey = b[1] - e[1], cey = c[1] - e[1], dey = d[1] - e[1];
  const double aez = a[2] - e[2], bez = b[2] - e[2], cez = c[2] - e[2], dez = d[2] - e[2];
  const double aext = ex::two_diff_tail(a[0], e[0], aex), aeyt = ex::two_diff_tail(a[1], e[1], aey),
               aezt = ex::two_diff_tail(a[2], e[2], aez);
  const double bext = ex::two_diff_tail(b[0], e[0], bex), beyt = ex::two_diff_tail(b[1], e[1], bey),
               bezt = ex::two_diff_tail(b[2], e[2], bez);
  const double cext = ex::two_diff_tail(c[0], e[0], cex), ceyt = ex::two_diff_tail(c[1], e[1], cey),
               cezt = ex::two_diff_tail(c[2], e[2], cez);
  const double dext = ex::two_diff_tail(d[0], e[0], dex), deyt = ex::two_diff_tail(d[1], e[1], dey),
               dezt = ex::two_diff_tail(d[2], e[2], dez);
  const bool exact_differences =
      all_zero({aext, aeyt, aezt, bext, beyt, bezt, cext, ceyt, cezt, dext, deyt, dezt});
  // Exact small-integer differences (integer grids): the stage-A value is exact.
  if (exact_differences && small_integers({aex, aey, aez, bex, bey, bez, cex, cey, cez, dex, dey, dez})) {
    const double ab = aex * bey - bex * aey, bc = bex * cey - cex * bey, cd = cex * dey - dex * cey;
    const double da = dex * aey - aex * dey, ac = aex * cey - cex * aey, bd = bex * dey - dex * bey;
    const double abc = aez * bc - bez * ac + cez * ab, bcd = bez * cd - cez * bd + dez * bc;
    const double cda = cez * da + dez * ac + aez * cd, dab = dez * ab + aez * bd + bez * da;
    const double alift = aex * aex + aey * aey + aez * aez, blift = bex * bex + bey * bey + bez * bez;
    const double clift = cex * cex + cey * cey + cez * cez, dlift = dex * dex + dey * dey + dez * dez;
    return -sign_of((dlift * abc - clift * dab) + (blift * cda - alift * bcd));
  }

  // Stage B': D(r) of the rounded differences r in double-double, plus the first-order
  // effect of the difference tails t, D(r + t) ~ D(r) + grad D(r) . t.
  // Bound (our derivation, for this evaluation order): running-error analysis of the
  // double-double tree (lifts 8, 2x2 minors 4, z * minor 7, 3x3 minors 15, lift * minor
  // 31, final sums 39, in units of eps² times the permanent) gives <= 39 eps² permanent;
  // the first-order term in double has depth 11 and magnitude <= 5 eps permanent
  // (|t| <= eps |r|), so it rounds by <= 55.1 eps² permanent; the neglected orders are
  // <= ((1 + eps)^5 - 1 - 5 eps) permanent < 10.01 eps² permanent; combining hi, lo and
  // the correction rounds by <= 7 eps² permanent + eps |det|. 128 eps² covers 111.
  {
    DDEval dd;
    auto m2 = [&](double px, double py, double qx, double qy) {
      return dd.sub(dd.product(px, qy), dd.product(qx, py));
    };
    const DD ab = m2(aex, aey, bex, bey), bc = m2(bex, bey, cex, cey), cd = m2(cex, cey, dex, dey);
    const DD da = m2(dex, dey, aex, aey), ac = m2(aex, aey, cex, cey), bd = m2(bex, bey, dex, dey);
    const DD abc = dd.add(dd.sub(dd.mul(bc, aez), dd.mul(ac, bez)), dd.mul(ab, cez));
    const DD bcd = dd.add(dd.sub(dd.mul(cd, bez), dd.mul(bd, cez)), dd.mul(bc, dez));
    const DD cda = dd.add(dd.add(dd.mul(da, cez), dd.mul(ac, dez)), dd.mul(cd, aez));
    const DD dab = dd.add(dd.add(dd.mul(ab, dez), dd.mul(bd, aez)), dd.mul(da, bez));
    auto lift = [&](double x, double y, double z) {
      return dd.add(dd.add(dd.product(x, x), dd.product(y, y)), dd.product(z, z));
    };
    const DD D = dd.add(dd.sub(dd.mul(lift(dex, dey, dez), abc), dd.mul(lift(cex, cey, cez), dab)),
                        dd.sub(dd.mul(lift(bex, bey, bez), cda), dd.mul(lift(aex, aey, aez), bcd)));
    if (exact_differences && dd.exact()) return -dd_sign(D);
    double correction = 0.0;
    if (!exact_differences) {
      auto d2 = [](double px, double py, double qx, double qy, double pxt, double pyt, double qxt,
                   double qyt) { return (px * qyt + qy * pxt) - (qx * pyt + py * qxt); };
      const double ab2 = aex * bey - bex * aey, bc2 = bex * cey - cex * bey, cd2 = cex * dey - dex * cey;
      const double da2 = dex * aey - aex * dey, ac2 = aex * cey - cex * aey, bd2 = bex * dey - dex * bey;
      const double ab_t = d2(aex, aey, bex, bey, aext, aeyt, bext, beyt);
      const double bc_t = d2(bex, bey, cex, cey, bext, beyt, cext, ceyt);
      const double cd_t = d2(cex, cey, dex, dey, cext, ceyt, dext, deyt);
      const double da_t = d2(dex, dey, aex, aey, dext, deyt, aext, aeyt);
      const double ac_t = d2(aex, aey, cex, cey, aext, aeyt, cext, ceyt);
      const double bd_t = d2(bex, bey, dex, dey, bext, beyt, dext, deyt);
      const double abc3 = aez * bc2 - bez * ac2 + cez * ab2;
      const double bcd3 = bez * cd2 - cez * bd2 + dez * bc2;
      const double cda3 = cez * da2 + dez * ac2 + aez * cd2;
      const double dab3 = dez * ab2 + aez * bd2 + bez * da2;
      const double abc_t = ((aez * bc_t + aezt * bc2) - (bez * ac_t + bezt * ac2)) + (cez * ab_t + cezt * ab2);
      const double bcd_t = ((bez * cd_t + bezt * cd2) - (cez * bd_t + cezt * bd2)) + (dez * bc_t + dezt * bc2);
      const double cda_t = ((cez * da_t + cezt * da2) + (dez * ac_t + dezt * ac2)) + (aez * cd_t + aezt * cd2);
      const double dab_t = ((dez * ab_t + dezt * ab2) + (aez * bd_t + aezt * bd2)) + (bez * da_t + bezt * da2);
      const double alift = aex * aex + aey * aey + aez * aez, blift = bex * bex + bey * bey + bez * bez;
      const double clift = cex * cex + cey * cey + cez * cez, dlift = dex * dex + dey * dey + dez * dez;
      const double alift_t = 2.0 * ((aex * aext + aey * aeyt) + aez * aezt);
      const double blift_t = 2.0 * ((bex * bext + bey * beyt) + bez * bezt);
      const double clift_t = 2.0 * ((cex * cext + cey * ceyt) + cez * cezt);
      const double dlift_t = 2.0 * ((dex * dext + dey * deyt) + dez * dezt);
      correction = ((dlift_t * abc3 + dlift * abc_t) - (clift_t * dab3 + clift * dab_t)) +
                   ((blift_t * cda3 + blift * cda_t) - (alift_t * bcd3 + alift * bcd_t));
    }
    const double det = D.hi + (D.lo + correction);
    if (std::fabs(det) > kIspBoundDD * permanent + kResultBound * std::fabs(det)) return -sign_of(det);
  }
  // Exact: D(r) as an expansion is the answer when no difference rounded.
  if (!exact_differences) return insphere_exact(a, b, c, d, e);

  double ab[4], bc[4], cd[4], da[4], ac[4], bd[4];
  const int abl = ex::two_products_diff(aex, bey, bex, aey, ab);
  const int bcl = ex::two_products_diff(bex, cey, cex, bey, bc);
  const int cdl = ex::two_products_diff(cex, dey, dex, cey, cd);
  const int dal = ex::two_products_diff(dex, aey, aex, dey, da);
  const int acl = ex::two_products_diff(aex, cey, cex, aey, ac);
  const int bdl = ex::two_products_diff(bex, dey, dex, bey, bd);

  // A 3x3 minor s1*p + s2*q + s3*r of 4-component minors: at most 24 components.
  auto minor3 = [](double s1, int pl, const double* p, double s2, int ql, const double* q,
                   double s3, int rl, const double* r, double* h) {
    double t1[8], t2[8], t3[8], t12[16];
    const int l1 = ex::scale(pl, p, s1, t1);
    const int l2 = ex::scale(ql, q, s2, t2);
    const int l3 = ex::scale(rl, r, s3, t3);
    const int l12 = ex::sum(l1, t1, l2, t2, t12);
    return ex::compress(ex::sum(l12, t12, l3, t3, h), h);
  };
  double abc[24], bcd[24], cda[24], dab[24];
  const int abcl = minor3(aez, bcl, bc, -bez, acl, ac, cez, abl, ab, abc);
  const int bcdl = minor3(bez, cdl, cd, -cez, bdl, bd, dez, bcl, bc, bcd);
  const int cdal = minor3(cez, dal, da, dez, acl, ac, aez, cdl, cd, cda);
  const int dabl = minor3(dez, abl, ab, aez, bdl, bd, bez, dal, da, dab);

  // D = (dlift abc - clift dab) + (blift cda - alift bcd)
  double t[288], u[288], v[576], w[576], fin[1152];
  int tl = lift_times(abcl, abc, dex, dey, dez, t);
  ex::negate(dabl, dab);
  int ul = lift_times(dabl, dab, cex, cey, cez, u);
  const int vl = ex::sum(tl, t, ul, u, v);
  tl = lift_times(cdal, cda, bex, bey, bez, t);
  ex::negate(bcdl, bcd);
  ul = lift_times(bcdl, bcd, aex, aey, aez, u);
  const int wl = ex::sum(tl, t, ul, u, w);
  const int flen = ex::sum(vl, v, wl, w, fin);
  return -ex::sign(flen, fin);
}

}  // namespace snowglobe::predicates::detail
