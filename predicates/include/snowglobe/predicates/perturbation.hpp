#pragma once
// Symbolic perturbation (simulation of simplicity, Edelsbrunner–Mücke 1990) for
// orient3d and insphere, so that a triangulation can always ask "which side" and get a
// nonzero answer for distinct vertices.
//
// The scheme. Every point p with global index i is lifted to (x, y, z, w), w = |p|²,
// and perturbed to
//     (x + d(i,x), y + d(i,y), z + d(i,z), w + e(i)),
// with infinitesimals ordered   e(i) >> e(j) for i > j,   every e >> every d,
// d(i,x) >> d(i,y) >> d(i,z) >> d(j,x) for i > j   (a larger index moves more),
// and each infinitesimal far smaller than any product of the larger ones (doubly
// exponential orders, as in SoS). orient3d_sos is the sign of the orientation of the
// perturbed (x, y, z); insphere_sos is the sign of the orientation of the perturbed
// lifted points in R^4, negated as insphere is (insphere.hpp). Both perturb the same
// points by the same amounts, so they are consistent: the perturbed configuration is
// in general position and its Delaunay triangulation is the lower hull of its lift.
// The lift perturbation dominates, which is Devillers–Teillaud's rule for insphere:
// for cospherical points the sign is that of orient3d of the four points other than
// the highest-indexed point (times a fixed sign), falling to the next index when those
// are coplanar.
//
// Invariants (tested): the result is never Zero for distinct indices; it equals the
// unperturbed sign whenever that is nonzero; it flips under odd permutations of the
// (point, index) pairs and is unchanged under even ones; it depends only on the
// relative order of the indices. Precondition: indices pairwise distinct.

#include <cstdint>

#include <snowglobe/predicates/sign.hpp>

namespace snowglobe::predicates {

// Perturbed orient3d. Exact; O(1) when the unperturbed sign is nonzero.
Sign orient3d_sos(const double* a, const double* b, const double* c, const double* d,
                  std::uint32_t ia, std::uint32_t ib, std::uint32_t ic, std::uint32_t id);

// Perturbed insphere. Exact; O(1) when the unperturbed sign is nonzero, one or a few
// orient3d calls when the points are cospherical but not coplanar.
Sign insphere_sos(const double* a, const double* b, const double* c, const double* d,
                  const double* e, std::uint32_t ia, std::uint32_t ib, std::uint32_t ic,
                  std::uint32_t id, std::uint32_t ie);

}  // namespace snowglobe::predicates
