#pragma once
// Quality measures of a tetrahedron (DESIGN.md section 2), the numbers the refinement
// queue and the experiments are made of. These are constructions in double precision,
// approximate by nature (as in CGAL's Exact_predicates_inexact_constructions_kernel):
// computed from differences to one vertex and with atan2 for angles, so that they stay
// accurate for well-shaped and nearly flat tets alike; a flat tet reports an infinite
// circumradius and radius-edge ratio, never NaN.

#include <array>
#include <cmath>

namespace snowglobe::refine {

inline constexpr double kRegularRho = 0.61237243569579452;    // sqrt(6) / 4
inline constexpr double kRegularSigma = 0.11785113019775792;  // 1 / (6 sqrt(2))

struct TetQuality {
  double volume = 0;         // signed: > 0 for positively oriented tets
  double shortest_edge = 0;  // l(t)
  double longest_edge = 0;
  double circumradius = 0;   // R(t)
  double rho = 0;            // R / l, radius-edge ratio; sqrt(6)/4 for the regular tet
  double sigma = 0;          // |V| / l^3, volume-edge ratio; 1/(6 sqrt 2) for the regular tet
  double sigma_normalized = 0;  // sigma / that of the regular tet (1 for the regular tet)
  double aspect_ratio = 0;   // R / (3 r), r the inradius: 1 for the regular tet
  std::array<double, 6> dihedral{};  // radians, at edges 01 02 03 12 13 23
  double min_dihedral = 0, max_dihedral = 0;
  int shortest_edge_index = 0;  // index into kTetEdges
};

// The volume-edge ratio |V| / l^3 from the signed volume and the squared shortest edge,
// evaluated this one way wherever it is compared: the queue's sliver test and the
// reported quality must agree to the bit, since snow-globe placements land on forbidden
// regions' boundaries and so make many tets with sigma within rounding of sigma_bar
// (evaluated as V / l^3 the queue kept a tet of a 212,000-vertex mesh that the report
// then counted as a sliver). 0 when l2 is 0. O(1).
inline double volume_edge_ratio(double volume, double shortest_edge2) {
  return shortest_edge2 > 0 ? std::fabs(volume) / (std::sqrt(shortest_edge2) * shortest_edge2) : 0.0;
}

// The six edges of a tet as vertex-slot pairs, in the order of TetQuality::dihedral.
inline constexpr int kTetEdges[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};

// All measures of the tet (a, b, c, d). O(1).
TetQuality tet_quality(const double* a, const double* b, const double* c, const double* d);

// Whether a dihedral angle of the tet is below angle (radians, in (0, pi)): the angles
// tet_quality measures, compared without inverse trigonometry (a few times cheaper;
// within rounding of the threshold the two may disagree). O(1).
bool has_dihedral_below(const double* a, const double* b, const double* c, const double* d, double angle);
// The same with the angle given by its cosine and sine (callers testing many tets
// against one bound compute them once).
bool has_dihedral_below(const double* a, const double* b, const double* c, const double* d, double cos_angle,
                        double sin_angle);

// The circumcentre, approximately (relative to a, for accuracy); for nearly flat tets,
// where the double determinant is mostly rounding error, computed in exact rationals
// and rounded once. Returns false, leaving centre untouched, when the tet is exactly flat
// or the centre overflows.
bool circumcenter(const double* a, const double* b, const double* c, const double* d, double centre[3]);

}  // namespace snowglobe::refine
