#pragma once
// Exact tests and snapping for the domain boundary (refiner.cpp): encroachment must not
// waver between calls, and a boundary point placed exactly on its facet or segment
// leaves no flat boundary tets (domain.hpp), so it is snapped there when a double is.

#include <array>

namespace snowglobe::refine::detail {

using P3 = std::array<double, 3>;

// p strictly inside the diametral ball of segment ab: (p - a).(p - b) < 0. Exact
// (double filter, then double intervals, rationals last).
bool in_diametral_ball(const double* a, const double* b, const double* p);

// p strictly inside the diametral ball of triangle abc (the smallest sphere through a,
// b, c: centred at the circumcentre in the triangle's plane). Exact, staged as above.
// abc not collinear.
bool in_diametral_ball(const double* a, const double* b, const double* c, const double* p);

// A double point exactly on the line ab (collinear, exactly) within a few ulps of p in
// every coordinate; false when there is none that close. p is on it if it can be.
bool snap_to_line(const double* a, const double* b, P3& p);

// A double point exactly on the plane of abc (orient3d = 0) near p; false when none is
// found within a few ulps of p.
bool snap_to_plane(const double* a, const double* b, const double* c, P3& p);

// p moved to its orthogonal projection onto the plane of abc, rounded (within a few ulps
// of the plane), unless p lies on the plane exactly (orient3d). abc not collinear. A
// circumcentre of points a rounding error (or a coplanarity tolerance) off their
// facet's plane is off it by more, most where it lies outside its triangle: without
// the projection, facet splits built on such points drift further from the plane at
// every generation, and snap_to_plane, which looks a few ulps around p, fails on them.
void project_to_plane(const double* a, const double* b, const double* c, P3& p);

}  // namespace snowglobe::refine::detail
