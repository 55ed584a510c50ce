#pragma once
// incircle and insphere: exact signs on double coordinates, after Shewchuk's adaptive
// predicates. Stage A is a floating-point evaluation with an a-priori bound (for
// insphere a semi-static bound from the coordinate extents first); then stage B, the
// exact determinant of the rounded differences, which is the exact answer whenever the
// differences were exact (always for points on a common binade or an integer grid);
// then stage D, the full exact expansion. insphere puts a stage B' in front of B: the
// determinant of the rounded differences in double-double plus the first-order effect
// of their roundoff, with a bound of order eps² (src/insphere.cpp derives it), which
// decides nearly every input that is not exactly cospherical without expansions, and
// exact small-integer differences (grids) are recognised as already exact in stage A.
// incircle goes from B straight to D, which costs time on inputs whose differences
// round, never correctness. Exact for admissible coordinates (range.hpp).
//
// Conventions:
//   incircle(a, b, c, d) > 0 iff d is inside the circle through a, b, c when
//     orient2d(a, b, c) > 0 (sign flips with the orientation of a, b, c).
//   insphere(a, b, c, d, e) > 0 iff e is inside the sphere through a, b, c, d when
//     orient3d(a, b, c, d) > 0 (sign flips with the orientation). Zero: cospherical.
// Equivalently insphere = -det[1 x y z x²+y²+z²] over the rows a, b, c, d, e.

#include <cmath>

#include <snowglobe/predicates/orient.hpp>
#include <snowglobe/predicates/sign.hpp>

namespace snowglobe::predicates {

namespace detail {
inline constexpr double kIccBoundA = (10.0 + 96.0 * kEps) * kEps * kMargin;
inline constexpr double kIspBoundA = (16.0 + 224.0 * kEps) * kEps * kMargin;
// Semi-static: permanent <= 24 * mx * my * mz * (mx² + my² + mz²); 17 eps for 16 eps.
inline constexpr double kIspSemiStatic = 24.0 * 17.0 * kEps;

Sign incircle_adapt(const double* a, const double* b, const double* c, const double* d,
                    double permanent) noexcept;
Sign insphere_adapt(const double* a, const double* b, const double* c, const double* d,
                    const double* e, double permanent) noexcept;
}  // namespace detail

// Exact incircle sign. O(1).
inline Sign incircle(const double* a, const double* b, const double* c, const double* d) noexcept {
  const double adx = a[0] - d[0], bdx = b[0] - d[0], cdx = c[0] - d[0];
  const double ady = a[1] - d[1], bdy = b[1] - d[1], cdy = c[1] - d[1];
  const double bdxcdy = bdx * cdy, cdxbdy = cdx * bdy;
  const double cdxady = cdx * ady, adxcdy = adx * cdy;
  const double adxbdy = adx * bdy, bdxady = bdx * ady;
  const double alift = adx * adx + ady * ady;
  const double blift = bdx * bdx + bdy * bdy;
  const double clift = cdx * cdx + cdy * cdy;
  const double det = alift * (bdxcdy - cdxbdy) + blift * (cdxady - adxcdy) +
                     clift * (adxbdy - bdxady);
  const double permanent = (std::fabs(bdxcdy) + std::fabs(cdxbdy)) * alift +
                           (std::fabs(cdxady) + std::fabs(adxcdy)) * blift +
                           (std::fabs(adxbdy) + std::fabs(bdxady)) * clift;
  if (std::fabs(det) > detail::kIccBoundA * permanent) return sign_of(det);
  return detail::incircle_adapt(a, b, c, d, permanent);
}

// Exact insphere sign. O(1); about 70 flops unless nearly cospherical.
inline Sign insphere(const double* a, const double* b, const double* c, const double* d,
                     const double* e) noexcept {
  const double aex = a[0] - e[0], bex = b[0] - e[0], cex = c[0] - e[0], dex = d[0] - e[0];
  const double aey = a[1] - e[1], bey = b[1] - e[1], cey = c[1] - e[1], dey = d[1] - e[1];
  const double aez = a[2] - e[2], bez = b[2] - e[2], cez = c[2] - e[2], dez = d[2] - e[2];
  const double aexbey = aex * bey, bexaey = bex * aey;
  const double bexcey = bex * cey, cexbey = cex * bey;
  const double cexdey = cex * dey, dexcey = dex * cey;
  const double dexaey = dex * aey, aexdey = aex * dey;
  const double aexcey = aex * cey, cexaey = cex * aey;
  const double bexdey = bex * dey, dexbey = dex * bey;
  const double ab = aexbey - bexaey, bc = bexcey - cexbey, cd = cexdey - dexcey;
  const double da = dexaey - aexdey, ac = aexcey - cexaey, bd = bexdey - dexbey;
  const double abc = aez * bc - bez * ac + cez * ab;
  const double bcd = bez * cd - cez * bd + dez * bc;
  const double cda = cez * da + dez * ac + aez * cd;
  const double dab = dez * ab + aez * bd + bez * da;
  const double alift = aex * aex + aey * aey + aez * aez;
  const double blift = bex * bex + bey * bey + bez * bez;
  const double clift = cex * cex + cey * cey + cez * cez;
  const double dlift = dex * dex + dey * dey + dez * dez;
  // D = det[p-e, |p-e|²] over a, b, c, d; insphere = -D in this library's convention.
  const double det = (dlift * abc - clift * dab) + (blift * cda - alift * bcd);
  const double mx = detail::max_abs(detail::max_abs(aex, bex, cex), dex, 0.0);
  const double my = detail::max_abs(detail::max_abs(aey, bey, cey), dey, 0.0);
  const double mz = detail::max_abs(detail::max_abs(aez, bez, cez), dez, 0.0);
  const double semi = detail::kIspSemiStatic * ((mx * my) * mz) * ((mx * mx + my * my) + mz * mz);
  if (std::fabs(det) > semi) return -sign_of(det);
  const double ab_p = std::fabs(aexbey) + std::fabs(bexaey);
  const double bc_p = std::fabs(bexcey) + std::fabs(cexbey);
  const double cd_p = std::fabs(cexdey) + std::fabs(dexcey);
  const double da_p = std::fabs(dexaey) + std::fabs(aexdey);
  const double ac_p = std::fabs(aexcey) + std::fabs(cexaey);
  const double bd_p = std::fabs(bexdey) + std::fabs(dexbey);
  const double permanent =
      ((cd_p * std::fabs(bez) + bd_p * std::fabs(cez) + bc_p * std::fabs(dez)) * alift +
       (da_p * std::fabs(cez) + ac_p * std::fabs(dez) + cd_p * std::fabs(aez)) * blift) +
      ((ab_p * std::fabs(dez) + bd_p * std::fabs(aez) + da_p * std::fabs(bez)) * clift +
       (bc_p * std::fabs(aez) + ac_p * std::fabs(bez) + ab_p * std::fabs(cez)) * dlift);
  if (std::fabs(det) > detail::kIspBoundA * permanent) return -sign_of(det);
  return detail::insphere_adapt(a, b, c, d, e, permanent);
}

}  // namespace snowglobe::predicates
