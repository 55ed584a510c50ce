#pragma once
// The geometry of one insertion (DESIGN.md section 3): the smallest facet, the snow
// globe, the picking region, the forbidden region of a facet, the spindle torus. These
// are constructions in double precision (approximate by nature); what must be exact is
// decided later by the solver, which treats their doubles as exact rationals.

#include <array>
#include <optional>

namespace snowglobe::refine {

using Point3 = std::array<double, 3>;

struct Ball {
  Point3 centre{};
  double radius = 0;
};

// The facet of a tet through its shortest edge that also contains the next-shortest
// edge adjacent to it. Returns the slot of the tet's vertex opposite that facet
// (facet = the other three slots). p: the tet's four vertices.
int smallest_facet(const Point3 p[4]);

// Circumcentre and circumradius of a triangle, in its plane. False when flat.
bool triangle_circumcircle(const double* a, const double* b, const double* c, Point3& centre, double& radius);

// The snow globe of a tet (section 3): the ball of radius rho_bar * l_f whose sphere
// passes through the circumcircle of the smallest facet f, centred on the side of f
// where the tet's fourth vertex lies; l_f is f's shortest edge (the tet's shortest
// edge). Empty when rho(f) = r_f / l_f >= rho_bar: then no such ball exists.
std::optional<Ball> snow_globe(const Point3 p[4], int opposite, double rho_bar);

// The picking region: the ball at the circumcentre c of radius min(R - gamma * l,
// delta * R); every point of it is at least max(gamma * l, (1 - delta) R) from the
// tet's vertices and hence, the circumball being empty, from every vertex (gamma = 0
// gives Li and Teng's delta * R alone, delta = 1 the paper's R - gamma * l alone).
// Empty when the radius is not positive or the tet is flat.
std::optional<Ball> picking_region(const Point3 p[4], double gamma, double delta);

// The forbidden region of a triangle g (section 3, Fig. 1): the points x where the tet
// (g, x) would be a sliver — circumradius below rho_bar * l_g, i.e. x in the symmetric
// difference of the two balls of radius rho_bar * l_g through g's circumcircle, and
// volume-edge ratio below sigma_bar, i.e. |n.x - d| < half_width with n the unit normal.
// Empty when g has rho(g) >= rho_bar (no such balls) or is flat.
struct ForbiddenRegion {
  Ball plus, minus;
  Point3 normal{};  // unit
  double offset = 0, half_width = 0;
  double area = 0, shortest_edge = 0;  // of g
};
std::optional<ForbiddenRegion> forbidden_region(const double* a, const double* b, const double* c, double rho_bar,
                                                double sigma_bar);

// The spindle torus of an edge ab for the radius-edge bound rho_bar (section 5.2.1):
// the points x from which ab subtends more than the angle theta with
// sin(theta) = 1 / (2 rho_bar), so that the triangle (a, b, x) has radius-edge ratio
// below rho_bar — the union of all balls of radius rho_bar |ab| whose spheres pass
// through a and b (the solid of revolution of the petal about ab). The meridian ball is
// the one of these whose centre lies in the half-plane through ab towards `towards`
// (the union's part nearest that point), a ball inside the torus; the refinement
// optimises over the torus itself (Problem::add_spindle_torus).
struct SpindleTorus {
  Point3 a{}, b{};
  double radius = 0;        // of the generating circle: rho_bar |ab|
  double axis_offset = 0;   // distance of the circle's centre from the axis: sqrt(radius² - |ab|²/4)
};
SpindleTorus spindle_torus(const double* a, const double* b, double rho_bar);
// True when x lies strictly inside the torus (double precision; for tests and stats).
bool inside_spindle_torus(const SpindleTorus& torus, const double* x);
std::optional<Ball> torus_meridian_ball(const SpindleTorus& torus, const double* towards);

}  // namespace snowglobe::refine
