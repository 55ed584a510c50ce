#pragma once
// Plain floating-point determinants: the "fast" twins of the exact predicates, for
// benchmarks only. Their sign can be wrong; nothing in the library calls them.

#include <snowglobe/predicates/sign.hpp>

namespace snowglobe::predicates::naive {

inline double orient3d_det(const double* a, const double* b, const double* c, const double* d) noexcept {
  const double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
  const double vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
  const double wx = d[0] - a[0], wy = d[1] - a[1], wz = d[2] - a[2];
  return uz * (vx * wy - wx * vy) + vz * (wx * uy - ux * wy) + wz * (ux * vy - vx * uy);
}

inline double insphere_det(const double* a, const double* b, const double* c, const double* d,
                           const double* e) noexcept {
  const double aex = a[0] - e[0], bex = b[0] - e[0], cex = c[0] - e[0], dex = d[0] - e[0];
  const double aey = a[1] - e[1], bey = b[1] - e[1], cey = c[1] - e[1], dey = d[1] - e[1];
  const double aez = a[2] - e[2], bez = b[2] - e[2], cez = c[2] - e[2], dez = d[2] - e[2];
  const double ab = aex * bey - bex * aey, bc = bex * cey - cex * bey;
  const double cd = cex * dey - dex * cey, da = dex * aey - aex * dey;
  const double ac = aex * cey - cex * aey, bd = bex * dey - dex * bey;
  const double abc = aez * bc - bez * ac + cez * ab;
  const double bcd = bez * cd - cez * bd + dez * bc;
  const double cda = cez * da + dez * ac + aez * cd;
  const double dab = dez * ab + aez * bd + bez * da;
  const double alift = aex * aex + aey * aey + aez * aez;
  const double blift = bex * bex + bey * bey + bez * bez;
  const double clift = cex * cex + cey * cey + cez * cez;
  const double dlift = dex * dex + dey * dey + dez * dez;
  return -((dlift * abc - clift * dab) + (blift * cda - alift * bcd));
}

inline Sign orient3d(const double* a, const double* b, const double* c, const double* d) noexcept {
  return sign_of(orient3d_det(a, b, c, d));
}
inline Sign insphere(const double* a, const double* b, const double* c, const double* d,
                     const double* e) noexcept {
  return sign_of(insphere_det(a, b, c, d, e));
}

}  // namespace snowglobe::predicates::naive
