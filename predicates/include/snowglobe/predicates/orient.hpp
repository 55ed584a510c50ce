#pragma once
// orient2d and orient3d: exact signs on double coordinates, after Shewchuk's adaptive
// predicates (1997). Stage A is a floating-point evaluation with an a-priori error
// bound (a semi-static bound from the coordinate extents first, then Shewchuk's
// permanent-based bound); the adaptive stages (src/orient.cpp: an exact small-integer
// path, double-double, then expansions) run only when the sign is in doubt. Exact for
// admissible coordinates (range.hpp).
//
// Conventions (the whole library uses these):
//   orient2d(a, b, c) > 0  iff a, b, c turn counterclockwise:  det[b-a; c-a] > 0.
//   orient3d(a, b, c, d) > 0 iff (a, b, c, d) is right-handed: det[b-a; c-a; d-a] > 0,
//   i.e. seen from d, the triangle a, b, c turns counterclockwise.
// (orient3d is the opposite of Shewchuk's sign, orient2d the same.)
// Points are pointers to 2 or 3 contiguous doubles. No state, thread-safe.

#include <cmath>
#include <limits>

#include <snowglobe/predicates/sign.hpp>

namespace snowglobe::predicates {

namespace detail {
inline constexpr double kEps = std::numeric_limits<double>::epsilon() / 2;  // 2^-53
// Shewchuk's stage-A bounds, times a 2^-40 safety margin that absorbs any difference
// in the summation order of the permanent.
inline constexpr double kMargin = 1.0 + 1.0 / 1099511627776.0;
inline constexpr double kCcwBoundA = (3.0 + 16.0 * kEps) * kEps * kMargin;
inline constexpr double kO3dBoundA = (7.0 + 56.0 * kEps) * kEps * kMargin;
// Semi-static: the permanent is at most 6 * mx * my * mz (maximal |differences| per
// axis); 8 eps instead of 7 eps leaves far more room than the rounding of the bound.
inline constexpr double kO3dSemiStatic = 6.0 * 8.0 * kEps;

// max(|a|, |b|, |c|) without std::fmax, whose NaN rules cost a library call; inputs
// are finite (range.hpp).
inline double max_abs(double a, double b, double c) noexcept {
  a = std::fabs(a), b = std::fabs(b), c = std::fabs(c);
  const double m = a > b ? a : b;
  return m > c ? m : c;
}

Sign orient2d_adapt(const double* a, const double* b, const double* c, double detsum) noexcept;
Sign orient3d_adapt(const double* a, const double* b, const double* c, const double* d,
                    double permanent) noexcept;
}  // namespace detail

// Exact sign of det[b-a; c-a]. O(1); a few flops unless nearly degenerate.
inline Sign orient2d(const double* a, const double* b, const double* c) noexcept {
  const double detleft = (b[0] - a[0]) * (c[1] - a[1]);
  const double detright = (b[1] - a[1]) * (c[0] - a[0]);
  const double det = detleft - detright;
  const double detsum = std::fabs(detleft) + std::fabs(detright);
  if (std::fabs(det) > detail::kCcwBoundA * detsum) return sign_of(det);
  return detail::orient2d_adapt(a, b, c, detsum);
}

// Exact sign of det[b-a; c-a; d-a]. O(1); about 30 flops unless nearly degenerate.
inline Sign orient3d(const double* a, const double* b, const double* c, const double* d) noexcept {
  const double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
  const double vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
  const double wx = d[0] - a[0], wy = d[1] - a[1], wz = d[2] - a[2];
  const double vxwy = vx * wy, wxvy = wx * vy;
  const double wxuy = wx * uy, uxwy = ux * wy;
  const double uxvy = ux * vy, vxuy = vx * uy;
  const double det = uz * (vxwy - wxvy) + vz * (wxuy - uxwy) + wz * (uxvy - vxuy);
  const double mx = detail::max_abs(ux, vx, wx);
  const double my = detail::max_abs(uy, vy, wy);
  const double mz = detail::max_abs(uz, vz, wz);
  if (std::fabs(det) > detail::kO3dSemiStatic * (mx * my * mz)) return sign_of(det);
  // Four points in one axis-parallel plane (a box's facets, which refinement fills with
  // points): a difference of doubles rounds to 0 only when they are equal (gradual
  // underflow), so a zero column makes the determinant exactly 0.
  if (mx == 0 || my == 0 || mz == 0) return Sign::Zero;
  const double permanent = (std::fabs(vxwy) + std::fabs(wxvy)) * std::fabs(uz) +
                           (std::fabs(wxuy) + std::fabs(uxwy)) * std::fabs(vz) +
                           (std::fabs(uxvy) + std::fabs(vxuy)) * std::fabs(wz);
  if (std::fabs(det) > detail::kO3dBoundA * permanent) return sign_of(det);
  return detail::orient3d_adapt(a, b, c, d, permanent);
}

// Exact: whether three points in space are collinear (all three axis projections are).
// Coincident points count as collinear.
inline bool collinear(const double* a, const double* b, const double* c) noexcept {
  constexpr int kAxes[3][2] = {{0, 1}, {1, 2}, {2, 0}};
  for (const auto& ax : kAxes) {
    const double pa[2] = {a[ax[0]], a[ax[1]]}, pb[2] = {b[ax[0]], b[ax[1]]}, pc[2] = {c[ax[0]], c[ax[1]]};
    if (orient2d(pa, pb, pc) != Sign::Zero) return false;
  }
  return true;
}

}  // namespace snowglobe::predicates
