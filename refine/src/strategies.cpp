// The Steiner strategies of issue 5, one class each behind SteinerStrategy.
#include <snowglobe/refine/construction.hpp>
#include <snowglobe/refine/strategy.hpp>
#include <snowglobe/solver/kkt_enumerator.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace snowglobe::refine {

namespace {

using core::TetId;
using core::VertexId;

// Constructions aimed exactly at a bound leave tets on it up to rounding, which another
// order of the tet's vertices evaluates on the wrong side (a mesh read back from its
// files then fails its bounds, and in the run such tets went back to the queue): the
// snow globe's sphere (rho = rho_bar), the forbidden regions' slab boundaries (sigma =
// sigma_bar) and the off-centre (rho = rho_bar). They aim this far inside instead, a
// relative margin far above the rounding of the quality measures (a few ulps) and far
// below anything a bound means. Measured on the README example: 64 tets within 1e-12 of
// rho_bar 1.4 (9 poor read back) and 15 of sigma_bar with the snow globe, 29 (8 poor)
// with the off-centre; none with the margin.
constexpr double kBoundMargin = 0x1p-40;

// Circumballs of the tets one placement problem looks at, keyed by tet, in an
// open-addressing table kept per thread: a problem looks at a few hundred tets, and a
// node-based map allocated for each (a tenth of building the problem). Entries of
// earlier problems are told apart by a generation stamp, so starting one costs nothing.
struct Circumball {
  double c[3], r;
  bool valid;
  bool ball_known;        // c, r and valid are set (computed on first use)
  bool member;            // the tet is one of the problem's members
  std::int8_t in_domain;  // BoundaryView::in_domain, once asked (-1: not yet)
};
class CircumballTable {
 public:
  void start() {
    if (++generation_ == 0) {  // wrapped: forget every stamp
      std::fill(stamp_.begin(), stamp_.end(), 0u);
      generation_ = 1;
    }
    size_ = 0;
  }
  // The entry of tet u, and whether it was just created (then only u is set).
  std::pair<Circumball*, bool> find_or_add(TetId u) {
    if (2 * (size_ + 1) > stamp_.size()) grow();
    const std::size_t mask = stamp_.size() - 1;
    for (std::size_t i = hash(u) & mask;; i = (i + 1) & mask) {
      if (stamp_[i] != generation_) {
        stamp_[i] = generation_;
        key_[i] = u;
        ++size_;
        return {&value_[i], true};
      }
      if (key_[i] == u) return {&value_[i], false};
    }
  }
  bool contains(TetId u) const {
    if (stamp_.empty()) return false;
    const std::size_t mask = stamp_.size() - 1;
    for (std::size_t i = hash(u) & mask;; i = (i + 1) & mask) {
      if (stamp_[i] != generation_) return false;
      if (key_[i] == u) return true;
    }
  }

 private:
  static std::size_t hash(TetId u) { return static_cast<std::size_t>(u * 0x9E3779B1u) ^ (u >> 16); }
  void grow() {
    std::vector<std::uint32_t> stamp = std::move(stamp_);
    std::vector<TetId> key = std::move(key_);
    std::vector<Circumball> value = std::move(value_);
    const std::size_t n = stamp.empty() ? 512 : 2 * stamp.size();
    stamp_.assign(n, 0u);
    key_.resize(n);
    value_.resize(n);
    const std::uint32_t g = generation_;
    size_ = 0;
    for (std::size_t i = 0; i < stamp.size(); ++i)
      if (stamp[i] == g) *find_or_add(key[i]).first = value[i];
  }
  std::vector<std::uint32_t> stamp_;
  std::vector<TetId> key_;
  std::vector<Circumball> value_;
  std::uint32_t generation_ = 0;
  std::size_t size_ = 0;
};

double dist2(const double* p, const double* q) {
  const double dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
  return dx * dx + dy * dy + dz * dz;
}
double dist(const double* p, const double* q) { return std::sqrt(dist2(p, q)); }

bool balls_meet(const double* c1, double r1, const double* c2, double r2) {
  // A superset test (relative slack): a tet wrongly kept costs a site, one wrongly
  // dropped could hide the nearest vertex.
  const double r = (r1 + r2) * (1 + 1e-9);
  return dist2(c1, c2) <= r * r;
}

// The boundary part of a placement problem (placement_problem's contract): stay on the
// domain's side of the facet planes that cut the search region, and outside the
// diametral balls that meet it of the subfacets among faces and the subsegments among
// the members' edges. The margins (relative 1e-9 of the radii) keep the rounded optimum
// off the engine's exact tests, which reject points on a plane or strictly inside a ball.
// True when the region is certainly empty: a diametral ball holds the whole picking ball
// or globe, or the picking ball lies beyond a facet plane (by relative margins far above
// the rounding of these tests).
template <class Faces, class InDomain>
bool add_boundary_constraints(const core::Delaunay& mesh, const BoundaryView& boundary, const std::vector<TetId>& members,
                              const Faces& faces, const InDomain& in_domain, const Ball& pick, const Ball& globe,
                              solver::Problem& pb, std::vector<int>& region) {
  constexpr double kMargin = 1e-9;
  auto meets = [&](const double* c, double r) {
    return balls_meet(c, r, pick.centre.data(), pick.radius) && balls_meet(c, r, globe.centre.data(), globe.radius);
  };
  std::vector<int> planes;
  // Each diametral ball once: a right triangle's circumball is its hypotenuse's, and a
  // subsegment is an edge of several members -- a repeated ball adds nothing to the
  // region but makes every candidate on its sphere a tie the solver settles in
  // exact arithmetic (most of refinement's escalations).
  std::vector<std::pair<Point3, double>> balls;
  bool empty = false;
  auto add_outside = [&](const Point3& centre, double r) {
    for (const auto& [c, s] : balls)
      if (s == r && c == centre) return;
    balls.push_back({centre, r});
    region.push_back(pb.outside(pb.add_ball(centre, r)));
    const double hold = r * (1 - kMargin);
    empty |= dist(centre.data(), pick.centre.data()) + pick.radius < hold ||
             dist(centre.data(), globe.centre.data()) + globe.radius < hold;
  };
  for (const auto& [key, sides] : faces) {
    // (A subfacet's vertices are on the boundary: most faces fail that cheaper test.)
    if (!boundary.on_boundary(key[0]) || !boundary.on_boundary(key[1]) || !boundary.on_boundary(key[2])) continue;
    if (in_domain(sides[0]) == in_domain(sides[1])) continue;
    const double *a = mesh.point(key[0]), *b = mesh.point(key[1]), *c = mesh.point(key[2]);
    const int f = boundary.facet_of(key.data());
    if (f >= 0 && std::find(planes.begin(), planes.end(), f) == planes.end()) {
      planes.push_back(f);
      std::array<double, 3> n;
      double d;
      boundary.facet_plane(f, n, d);
      const double off = n[0] * pick.centre[0] + n[1] * pick.centre[1] + n[2] * pick.centre[2] - d;
      if (off > -pick.radius * (1 + kMargin)) region.push_back(pb.inside(pb.add_halfspace(n, d - kMargin * pick.radius)));
      empty |= off > pick.radius * (1 + kMargin) + kMargin * std::fabs(d);
    }
    Point3 cc;
    double r;
    if (triangle_circumcircle(a, b, c, cc, r) && meets(cc.data(), r)) add_outside(cc, r * (1 + kMargin));
  }
  std::vector<std::pair<VertexId, VertexId>> segs;
  for (TetId t : members) {
    const VertexId* v = mesh.vertices(t);
    int on = 0;  // a subsegment's two vertices are on the boundary
    for (int i = 0; i < 4; ++i) on += boundary.on_boundary(v[i]);
    if (on < 2) continue;
    for (const auto& e : kTetEdges) {
      const VertexId p = std::min(v[e[0]], v[e[1]]), q = std::max(v[e[0]], v[e[1]]);
      if (!boundary.subsegment(p, q)) continue;
      segs.push_back({p, q});
    }
  }
  std::sort(segs.begin(), segs.end());
  segs.erase(std::unique(segs.begin(), segs.end()), segs.end());
  for (const auto& [p, q] : segs) {
    const double *a = mesh.point(p), *b = mesh.point(q);
    const Point3 m = {0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]), 0.5 * (a[2] + b[2])};
    const double r = 0.5 * dist(a, b);
    if (meets(m.data(), r)) add_outside(m, r * (1 + kMargin));
  }
  return empty;
}

// Whether forbidden region fr, its slab of half-width 3 sigma l_g^3 / area, can meet the
// search region (inside both balls): its slab meets both, and one of its balls each.
// off: fr's plane's distance to the picking centre. The slab grows with sigma.
bool region_meets(ForbiddenRegion& fr, double sigma, const Ball& pick, const Ball& globe, double& off) {
  // (forbidden_region's own expression, so that the slab is the same to the bit, for a
  // bound kBoundMargin above sigma.)
  const double lg = fr.shortest_edge;
  fr.half_width = 3.0 * (sigma * (1 + kBoundMargin)) * lg * lg * lg / fr.area;
  off = std::fabs(fr.normal[0] * pick.centre[0] + fr.normal[1] * pick.centre[1] + fr.normal[2] * pick.centre[2] - fr.offset);
  const double off_globe = std::fabs(fr.normal[0] * globe.centre[0] + fr.normal[1] * globe.centre[1] +
                                     fr.normal[2] * globe.centre[2] - fr.offset);
  const bool slab_meets = off <= (fr.half_width + pick.radius) * (1 + 1e-9) &&
                          off_globe <= (fr.half_width + globe.radius) * (1 + 1e-9);
  if (!slab_meets) return false;
  {
    // Inside the slab (|z| < w, z the height over g's plane) the symmetric difference of
    // the balls is |s^2 + z^2 - r_g^2| < 2 |z| h (s: the distance from the axis through
    // g's circumcentre; h: the balls' centres' height), so the region lies in the washer
    // r_g^2 - 2 w h - w^2 < s^2 < r_g^2 + 2 w h around g's circumcircle. A ball misses
    // it when its range of s does: 5.1 -> 4.4 regions per solve on the README example,
    // 1.3% fewer instructions, the same mesh. (Margins far above the rounding, inside
    // the square roots where r_g^2 = radius^2 - h^2 cancels.)
    double cg[3], h2 = 0;
    for (int k = 0; k < 3; ++k) {
      cg[k] = 0.5 * (fr.plus.centre[k] + fr.minus.centre[k]);
      h2 += (fr.plus.centre[k] - cg[k]) * (fr.plus.centre[k] - cg[k]);
    }
    const double h = std::sqrt(h2), w = fr.half_width, big2 = fr.plus.radius * fr.plus.radius;
    const double rg2 = big2 - h2, tol2 = 1e-9 * (big2 + w * w);
    const double s_hi = std::sqrt(std::max(0.0, rg2 + 2 * w * h + tol2));
    const double s_lo = std::sqrt(std::max(0.0, rg2 - 2 * w * h - w * w - tol2));
    auto washer_meets = [&](const Ball& b) {
      double d[3], along = 0;
      for (int k = 0; k < 3; ++k) d[k] = b.centre[k] - cg[k], along += d[k] * fr.normal[k];
      double q2 = 0;
      for (int k = 0; k < 3; ++k) q2 += (d[k] - along * fr.normal[k]) * (d[k] - along * fr.normal[k]);
      const double q = std::sqrt(q2), slack = 1e-9 * (std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) + b.radius);
      return q + b.radius + slack >= s_lo && q - b.radius - slack <= s_hi;
    };
    if (!washer_meets(pick) || !washer_meets(globe)) return false;
  }
  return (balls_meet(fr.plus.centre.data(), fr.plus.radius, pick.centre.data(), pick.radius) ||
          balls_meet(fr.minus.centre.data(), fr.minus.radius, pick.centre.data(), pick.radius)) &&
         (balls_meet(fr.plus.centre.data(), fr.plus.radius, globe.centre.data(), globe.radius) ||
          balls_meet(fr.minus.centre.data(), fr.minus.radius, globe.centre.data(), globe.radius));
}

// Whether the slab of face abc's forbidden region at sigma certainly misses the picking
// ball, so that region_meets would drop the face: region_meets' slab test multiplied
// by |N| for the face's normal N = (b - a) x (c - a) (|N| = 2 area, half-width
// 6 sigma l³ / |N|), with margins far above the rounding of either test. It needs no
// circumcircle, and most faces fail it (the README example: 36 of 41 per placement).
bool slab_misses(const double* a, const double* b, const double* c, double sigma, const Ball& pick) {
  const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  const double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  const double nn = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  const double l2 = std::min({u[0] * u[0] + u[1] * u[1] + u[2] * u[2], v[0] * v[0] + v[1] * v[1] + v[2] * v[2], dist2(b, c)});
  const double* x = pick.centre.data();
  const double off = std::fabs(n[0] * (x[0] - a[0]) + n[1] * (x[1] - a[1]) + n[2] * (x[2] - a[2]));
  const double scale = std::max({std::fabs(x[0]), std::fabs(x[1]), std::fabs(x[2]), std::fabs(a[0]), std::fabs(a[1]), std::fabs(a[2])});
  return off > (6.0 * sigma * l2 * std::sqrt(l2) + pick.radius * nn) * (1 + 1e-6) + 1e-9 * nn * scale;
}

// A facet's forbidden region with the facet's sorted vertex ids.
using KeyedRegion = std::pair<std::array<VertexId, 3>, ForbiddenRegion>;

// A placement problem's parts that do not depend on sigma_bar, gathered once per poor
// tet (placement_problem's contract): the snow-globe strategy poses up to five problems
// for one tet (sigma_bar, no forbidden regions, sigma_bar halved three times), and
// gathering the members, faces, sites and boundary constraints was most of building each.
class PlacementBuilder {
 public:
  // sigma_cap: the largest sigma_bar problem() will be asked for (its slabs are the
  // widest: facets whose region misses the search region even then are dropped here).
  // cache: the engine's circumballs (StrategyContext::circumballs), or null. boundary:
  // the domain (the member search leaves its flat boundary tets out), or null; constrain:
  // whether the problem also holds the boundary's constraints (needs boundary).
  PlacementBuilder(const core::Delaunay& mesh, const RefineParams& params, const PoorTet& t,
                   PlacementObjective objective, const BoundaryView* boundary, bool constrain, double sigma_cap,
                   const std::vector<CachedCircumball>* cache);
  // The problem for this sigma_bar, at most sigma_cap (empty when the tet has no picking
  // region, or no snow globe and the torus fallback is off). Copies the gathered base and
  // adds the facets' forbidden regions (or, for Angle, their weighted planes). widened
  // (Distance with forbid only): facets whose forbidden region is stated with the slab
  // half-width given there instead, when that is wider -- each facet once, whether or
  // not the builder kept it.
  std::optional<PlacementProblem> problem(double sigma_bar, bool forbid, std::size_t max_facets,
                                          const std::vector<KeyedRegion>* widened = nullptr) const;
  // Whether x certainly lies outside every forbidden region problem(sigma_bar, true, -)
  // states (double evaluation with margins far above its rounding; false when unsure).
  // Such an x in the region without forbidden regions lies in that problem's region. O(facets).
  bool clear_of_forbidden(const Point3& x, double sigma_bar) const;

 private:
  const RefineParams& params_;
  PlacementObjective objective_;
  bool ready_ = false, torus_ = false;
  bool empty_ = false;  // the boundary's constraints leave nothing (add_boundary_constraints)
  std::optional<Ball> pick_, globe_;
  solver::Problem base_;
  std::vector<int> region_;               // base_'s conjuncts
  std::vector<Point3> sites_;             // Angle: the sites, used when no facet can become a sliver
  double sigma_cap_;
  // The facets that can bound x's cavity and whose region (at sigma_cap) meets the
  // search region, in the faces' order.
  std::vector<ForbiddenRegion> regions_;
  std::vector<std::array<VertexId, 3>> region_keys_;  // regions_'s facets (sorted vertex ids)
  std::size_t cavity_dropped_ = 0;        // facets that cannot, or whose region misses it
};

Placement circumcentre_of(const PoorTet& t) { return {t.circumcentre, Branch::Circumcenter}; }

class CircumcenterStrategy final : public SteinerStrategy {
 public:
  const char* name() const noexcept override { return "circumcenter"; }
  bool removes_slivers() const noexcept override { return false; }
  Placement place(const StrategyContext&, const PoorTet& t) override { return circumcentre_of(t); }
};

// Üngör's off-centre, in 3D on the smallest facet f: on the line from f's circumcentre
// towards the tet's circumcentre (the line normal to f), the point x where the tet (f, x)
// has radius-edge ratio rho_bar (a hair below) — its circumsphere the sphere of radius
// rho_bar l_f through f's circumcircle, x at its far pole — when that is nearer to f than
// the circumcentre; else the circumcentre.
class OffCenterStrategy final : public SteinerStrategy {
 public:
  const char* name() const noexcept override { return "offcenter"; }
  bool removes_slivers() const noexcept override { return false; }
  Placement place(const StrategyContext& ctx, const PoorTet& t) override {
    const int opp = smallest_facet(t.p.data());
    const double* f[3];
    for (int s = 0, n = 0; s < 4; ++s)
      if (s != opp) f[n++] = t.p[s].data();
    Point3 cc;
    double rf;
    if (!triangle_circumcircle(f[0], f[1], f[2], cc, rf)) return circumcentre_of(t);
    const double lf = std::sqrt(std::min({dist2(f[0], f[1]), dist2(f[1], f[2]), dist2(f[0], f[2])}));
    const double big = ctx.params.rho_bar * (1 - kBoundMargin) * lf;
    if (rf >= big) return circumcentre_of(t);
    const double far = std::sqrt(big * big - rf * rf) + big;
    const double to_c = dist(cc.data(), t.circumcentre.data());
    if (!(to_c > far)) return circumcentre_of(t);
    Placement out{{}, Branch::OffCenter};
    for (int k = 0; k < 3; ++k) out.point[k] = cc[k] + (t.circumcentre[k] - cc[k]) * (far / to_c);
    return out;
  }
};

// How near the new tets an insertion of x would create with the finite facets of its
// cavity come to being slivers: among those with rho < rho_bar (the slivers Li–Teng
// avoid), the smallest sigma over sigma_bar and, with a dihedral bound (min_dihedral >
// 0, radians: a tet with a smaller angle is a sliver too), the smallest angle over the
// bound. x makes no sliver when the result is >= 1; +inf when no such tet exists.
double sliver_margin(const core::Delaunay& mesh, const double* x, double rho_bar, double sigma_bar, double min_dihedral,
                     std::vector<core::Delaunay::CavityFacet>& facets, VertexId hint) {
  mesh.conflict_boundary(x, facets, hint);
  double worst = std::numeric_limits<double>::infinity();
  for (const core::Delaunay::CavityFacet& g : facets) {
    if (mesh.is_ghost(g.inside)) continue;
    const TetQuality q = tet_quality(mesh.point(g.v[0]), mesh.point(g.v[1]), mesh.point(g.v[2]), x);
    if (!(q.rho < rho_bar)) continue;
    if (sigma_bar > 0) worst = std::min(worst, q.sigma / sigma_bar);
    if (min_dihedral > 0) worst = std::min(worst, q.min_dihedral / min_dihedral);
  }
  return worst;
}

// Li and Teng: random points of the picking region until one makes no new tet a small
// sliver (sigma < sigma_bar, or a dihedral angle under the bound, among those with rho <
// rho_bar); after kTries, the best.
class LiTengStrategy final : public SteinerStrategy {
 public:
  const char* name() const noexcept override { return "liteng"; }
  bool removes_slivers() const noexcept override { return true; }
  Placement place(const StrategyContext& ctx, const PoorTet& t) override {
    const auto pick = picking_region(t.p.data(), ctx.params.gamma, ctx.params.delta);
    if (!pick) return circumcentre_of(t);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const double min_dihedral = ctx.params.min_dihedral_deg * (std::numbers::pi / 180.0);
    Placement best{t.circumcentre, Branch::PickingBestRandom};
    double best_value = -1;
    for (int i = 0; i < kTries; ++i) {
      Point3 x;
      double r2;
      do {
        for (int k = 0; k < 3; ++k) x[k] = u(ctx.rng);
        r2 = x[0] * x[0] + x[1] * x[1] + x[2] * x[2];
      } while (r2 > 1.0);
      for (int k = 0; k < 3; ++k) x[k] = pick->centre[k] + pick->radius * x[k];
      ++ctx.stats.liteng_tries;
      const core::Location loc = ctx.mesh.locate(x.data(), t.v[0]);
      if (loc.outside || loc.vertex != core::kNone) continue;
      const double w = sliver_margin(ctx.mesh, x.data(), ctx.params.rho_bar, ctx.params.sigma_bar, min_dihedral, cavity_facets_,
                                     t.v[0]);
      if (w >= 1) return {x, Branch::PickingRandom};
      if (w > best_value) best_value = w, best.point = x;
    }
    return best_value >= 0 ? best : circumcentre_of(t);  // no try inside the domain: the circumcentre
  }

 private:
  static constexpr int kTries = 16;
  std::vector<core::Delaunay::CavityFacet> cavity_facets_;  // scratch for conflict_boundary
};

// The facets g of x's cavity whose new tet (g, x) would be good by rho and sigma_bar but
// have a dihedral angle below the bound (RefineParams::dihedral_retries), each with its
// forbidden region at sigma (the problem's) widened to 1.3 times x's distance from g's
// plane. (A tet good by rho
// has x inside g's pair of balls, so the widened region holds x.) The factor was chosen
// on the README example at 10 degrees: 1.1 / 1.3 / 1.6 / 2.5 gave 8,605 / 8,535 / 8,573 /
// 8,642 vertices. The cavity search is the engine's next one (Delaunay reuses it).
// O(cavity).
std::vector<KeyedRegion> dihedral_offenders(const core::Delaunay& mesh, const double* x, const RefineParams& params,
                                            double sigma, double cos_bound, double sin_bound, VertexId hint,
                                            std::vector<core::Delaunay::CavityFacet>& facets) {
  constexpr double kWiden = 1.3;
  std::vector<KeyedRegion> out;
  mesh.conflict_boundary(x, facets, hint);
  // In the cavity tets' id order (each tet's facets in its own): the widened regions'
  // order is the problem's, and a torus problem's approximate answer can depend on it.
  std::stable_sort(facets.begin(), facets.end(),
                   [](const core::Delaunay::CavityFacet& p, const core::Delaunay::CavityFacet& q) { return p.inside < q.inside; });
  for (const core::Delaunay::CavityFacet& g : facets) {
    if (mesh.is_ghost(g.inside)) continue;
    const double* a = mesh.point(g.v[0]);
    const double* b = mesh.point(g.v[1]);
    const double* d = mesh.point(g.v[2]);
    if (!has_dihedral_below(a, b, d, x, cos_bound, sin_bound)) continue;  // (first: no atan2)
    const TetQuality q = tet_quality(a, b, d, x);
    if (!(q.rho < params.rho_bar) || !(q.sigma >= params.sigma_bar)) continue;  // poor anyway
    auto fr = forbidden_region(a, b, d, params.rho_bar, sigma);  // (the problem's slab, at least)
    if (!fr) continue;
    const double off = std::fabs(fr->normal[0] * x[0] + fr->normal[1] * x[1] + fr->normal[2] * x[2] - fr->offset);
    fr->half_width = std::max(fr->half_width, kWiden * off);
    std::array<VertexId, 3> key = g.v;
    std::sort(key.begin(), key.end());
    out.push_back({key, *fr});
  }
  return out;
}

// One solve of a placement problem in the statistics (facets: whether its facets were
// forbidden regions or weighted planes, rather than left out).
void count_solve(RefineStats& st, const solver::SolverResult& r, const PlacementProblem& pp, bool facets) {
  ++st.solves;
  st.solver_combinations += r.stats.combinations;
  st.solver_candidates += r.stats.candidates;
  st.solver_escalated += r.stats.escalated;
  st.solver_mpfr_signs += r.stats.decided_in_mpfr;
  st.solver_approximate += r.approximate;
  st.solver_exact_signs += r.stats.exact_signs;
  st.solver_seconds += r.stats.seconds;
  st.solver_sites += pp.problem.sites().size();
  st.solver_forbidden += facets ? pp.facets : 0;
}

// Strategies 4 and 5: the certified optimizer over the placement problem, with the
// fallbacks of DESIGN.md section 3 when the feasible set is empty. Distance: sigma_bar
// halved up to three times, then the region without forbidden regions; when even that is
// empty (the boundary's diametral balls and planes, or the two balls, leave nothing) no
// sigma could help and the circumcentre goes to the engine, which splits what it
// encroaches. Angle has no forbidden regions to relax.
class SnowGlobeStrategy final : public SteinerStrategy {
  static constexpr int kRelaxations = 3;

 public:
  explicit SnowGlobeStrategy(PlacementObjective objective) : objective_(objective) {}
  const char* name() const noexcept override {
    return objective_ == PlacementObjective::Distance ? "snowglobe" : "snowglobe-angle";
  }
  bool removes_slivers() const noexcept override { return true; }

  Placement place(const StrategyContext& ctx, const PoorTet& t) override {
    RefineStats& st = ctx.stats;
    const double sigma_bar = ctx.params.sigma_bar;
    bool torus = false, no_problem = false, empty = false;
    // (Every sigma it asks for is sigma_bar or less: relaxations halve it, and 0 stands
    // for sigma_bar.)
    const PlacementBuilder builder(ctx.mesh, ctx.params, t, objective_, ctx.boundary,
                                   ctx.boundary && ctx.params.boundary_constraints, sigma_bar, ctx.circumballs);
    const solver::SolverOptions options = placement_solver_options();
    // The optimum of one placement problem, or nothing (no problem, or an empty region).
    auto attempt = [&](double sigma, bool forbid, bool first) -> std::optional<Point3> {
      auto pp = builder.problem(sigma, forbid, std::numeric_limits<std::size_t>::max());
      if (first) {
        const bool globe =
            snow_globe(t.p.data(), smallest_facet(t.p.data()), ctx.params.rho_bar * (1 - kBoundMargin)).has_value();
        if (globe) ++st.snow_globes_built;
        else ++st.snow_globes_absent;
        if (pp && pp->torus) ++st.torus_fallbacks;
        if (!pp && !picking_region(t.p.data(), ctx.params.gamma, ctx.params.delta)) ++st.picking_empty;
        if (pp) st.forbidden_dropped += pp->forbidden_dropped;
      }
      if (!pp) {
        no_problem = true;
        return std::nullopt;
      }
      torus = pp->torus;
      empty = pp->empty;
      if (pp->empty) {
        ++st.placements_found_empty;
        return std::nullopt;
      }
      const solver::SolverResult r = solver::solve_branch_and_bound(pp->problem, options);
      count_solve(st, r, *pp, forbid || objective_ == PlacementObjective::Angle);
      if (r.status != solver::SolverResult::Status::Optimal) return std::nullopt;
      return Point3{r.point[0], r.point[1], r.point[2]};
    };
    const bool forbid = objective_ == PlacementObjective::Distance && sigma_bar > 0;
    // An optimum of a problem with forbidden regions at this sigma, steered clear of
    // small dihedral angles when asked (RefineParams::dihedral_retries).
    const bool retry = forbid && ctx.params.dihedral_retries > 0 && ctx.params.min_dihedral_deg > 0;
    auto placed = [&](const Point3& x, double sigma, Branch branch) -> Placement {
      return {retry ? avoid_small_dihedrals(ctx, t, builder, options, x, sigma) : x, torus ? Branch::Torus : branch};
    };
    if (auto x = attempt(sigma_bar, forbid, true)) return placed(*x, sigma_bar, Branch::SnowGlobe);
    // No picking region, or no snow globe without the torus fallback: the circumcentre.
    if (no_problem) return circumcentre_of(t);
    // (A region the boundary certainly empties stays empty for every sigma.)
    if (!forbid || empty) {
      ++st.optimizer_failed;
      return circumcentre_of(t);
    }
    // The region without forbidden regions before the relaxations: each relaxed region
    // is it minus some forbidden regions, so when it is empty they all are (a third of
    // the tets that get here), and when its optimum lies outside a relaxed problem's
    // forbidden regions that is the relaxed problem's optimum too, with no solve (the
    // optimum of a superset lying in the subset; among equal optima the smallest point
    // of the superset's is the smallest of the subset's; a torus problem's approximate
    // answer may differ). Its solves are also cheap: no forbidden regions. README
    // example: a third fewer solves after a failed first attempt (4,673 solves in all
    // instead of 5,191), 1.2% fewer instructions.
    const std::optional<Point3> free = attempt(0, false, false);
    if (!free) {
      ++st.optimizer_failed;
      return circumcentre_of(t);
    }
    double sigma = sigma_bar;
    for (int k = 0; k < kRelaxations; ++k) {
      sigma *= 0.5;
      ++st.sigma_relaxations;
      if (builder.clear_of_forbidden(*free, sigma)) return placed(*free, sigma, Branch::SnowGlobeRelaxed);
      if (auto x = attempt(sigma, true, false)) return placed(*x, sigma, Branch::SnowGlobeRelaxed);
    }
    return {*free, torus ? Branch::Torus : Branch::SnowGlobeUnforbidden};
  }

 private:
  // RefineParams::dihedral_retries, from x, an optimum of the problem at sigma (its
  // forbidden regions, a torus problem's too): the first point that makes no offender
  // (dihedral_offenders), else the one making fewest (the earlier on a tie). Each round
  // widens the offenders found so far (a facet's widest) and solves that problem again:
  // the same snow globe (or torus) and picking region.
  Point3 avoid_small_dihedrals(const StrategyContext& ctx, const PoorTet& t, const PlacementBuilder& builder,
                               const solver::SolverOptions& options, const Point3& x, double sigma) {
    RefineStats& st = ctx.stats;
    const double bound = ctx.params.min_dihedral_deg * (std::numbers::pi / 180.0);
    const double cos_bound = std::cos(bound), sin_bound = std::sin(bound);
    std::vector<KeyedRegion> widened;
    Point3 point = x, best = x;
    std::size_t best_count = std::numeric_limits<std::size_t>::max();
    for (int round = 0;; ++round) {
      const std::vector<KeyedRegion> found =
          dihedral_offenders(ctx.mesh, point.data(), ctx.params, sigma, cos_bound, sin_bound, t.v[0], cavity_facets_);
      if (found.size() < best_count) best = point, best_count = found.size();
      if (round == 0 && !found.empty()) ++st.dihedral_offending;
      if (found.empty()) {
        if (round > 0) ++st.dihedral_cleared;
        break;
      }
      if (round == ctx.params.dihedral_retries) break;
      for (const KeyedRegion& o : found) {
        auto same = std::find_if(widened.begin(), widened.end(), [&](const KeyedRegion& w) { return w.first == o.first; });
        if (same == widened.end()) widened.push_back(o);
        else same->second.half_width = std::max(same->second.half_width, o.second.half_width);
      }
      const auto pp = builder.problem(sigma, true, std::numeric_limits<std::size_t>::max(), &widened);
      if (!pp || pp->empty) break;
      const solver::SolverResult r = solver::solve_branch_and_bound(pp->problem, options);
      count_solve(st, r, *pp, true);
      ++st.dihedral_resolves;
      if (r.status != solver::SolverResult::Status::Optimal) break;  // widened out of room
      point = Point3{r.point[0], r.point[1], r.point[2]};
    }
    return best;
  }

  PlacementObjective objective_;
  std::vector<core::Delaunay::CavityFacet> cavity_facets_;  // scratch for conflict_boundary
};

}  // namespace

solver::SolverOptions placement_solver_options() {
  // A torus placement only has to land inside the torus for the next round to get a
  // snow globe: large leaves (1% of the picking radius) and a small box budget.
  // Measured on the three bench_refine inputs (2026-12-15): 40 boxes instead of 600 is
  // 17-24% faster with 0.6-2.8% fewer vertices, every bound still met; (2026-12-17) 10
  // instead of 40 another 8-16% faster (README example: 11% fewer instructions),
  // vertices -0.9%, +1.7%, -0.6%. At 5 the search more often finds no certainly
  // feasible point (the circumcentre then goes to the engine) and is no faster.
  solver::SolverOptions options;
  options.torus_box_budget = 10;
  options.torus_leaf = 1e-2;
  // Nearly degenerate placements (nearly coplanar facets: the hull of a thin box whose
  // faces are not axis-parallel) escalated thousands of combinations and examined
  // millions of boxes per solve, and refinement seemed to hang. No solve of the
  // bench_refine inputs, the README example or the bundled surfaces reaches either budget
  // (their meshes are the same with and without them).
  options.exact_budget = 64;
  options.box_budget = 20000;
  return options;
}

PlacementBuilder::PlacementBuilder(const core::Delaunay& mesh, const RefineParams& params, const PoorTet& t,
                                   PlacementObjective objective, const BoundaryView* boundary, bool constrain, double sigma_cap,
                                   const std::vector<CachedCircumball>* cache)
    : params_(params), objective_(objective), sigma_cap_(sigma_cap) {
  pick_ = picking_region(t.p.data(), params.gamma, params.delta);
  if (!pick_) return;
  const int opp = smallest_facet(t.p.data());
  // (The optimum often lies on the globe's sphere: kBoundMargin.)
  globe_ = snow_globe(t.p.data(), opp, params.rho_bar * (1 - kBoundMargin));
  // Without a snow globe (section 5.2.1): the spindle torus of the shortest edge, whose
  // interior is where the next round finds a snow globe. `globe_` is then its bounding
  // ball (centred at the edge's midpoint, radius s + r), used only to gather sites and
  // facets; the region itself is the torus.
  std::optional<SpindleTorus> torus;
  if (!globe_) {
    if (!params.torus_fallback) return;
    const int e = t.quality.shortest_edge_index;
    torus = spindle_torus(t.p[kTetEdges[e][0]].data(), t.p[kTetEdges[e][1]].data(), params.rho_bar);
    Ball bound;
    for (int k = 0; k < 3; ++k) bound.centre[k] = 0.5 * (torus->a[k] + torus->b[k]);
    bound.radius = torus->axis_offset + torus->radius;
    globe_ = bound;
  }
  const Ball& pick = *pick_;
  const Ball& globe = *globe_;
  ready_ = true;
  torus_ = torus.has_value();

  // The sigma-independent part of every problem, in the order problem() appends to it:
  // the sites, the two balls (or the picking ball and the torus), the boundary's constraints.
  //
  // Only the sites that can be nearest somewhere in the search region: at every x of a
  // ball B(c, r) holding the region, the nearest site is at most u = min |p - c| + r
  // away, and a site with |p - c| - r > u is farther than that everywhere in it -- never
  // the minimum, so it changes no value and no optimum. On the README example that is
  // 59% of the members' vertices, which the solver would otherwise set up and bound on
  // its first boxes. (Margins: a relative 1e-9 keeps every site rounding could make
  // nearest.) Whole refinement: 1.6% fewer instructions, the same meshes.
  const Ball& holder = torus || globe.radius > pick.radius ? pick : globe;
  auto add_sites_and_balls = [&](const std::vector<VertexId>& site) {
    double nearest = std::numeric_limits<double>::infinity();
    for (VertexId v : site) nearest = std::min(nearest, dist(mesh.point(v), holder.centre.data()));
    const double limit = (nearest + 2 * holder.radius) * (1 + 1e-9);
    base_.reserve(site.size(), 2 + 16, 3 + 16);  // 16: a guess at the boundary's constraints
    for (VertexId v : site) {
      const double* p = mesh.point(v);
      if (!(dist(p, holder.centre.data()) <= limit)) continue;
      if (objective == PlacementObjective::Distance) base_.add_site({p[0], p[1], p[2]});
      else sites_.push_back({p[0], p[1], p[2]});
    }
    // The smaller ball first: the solver's branch and bound starts from the first ball of
    // the conjunction.
    if (torus) {
      region_.push_back(base_.inside(base_.add_ball(pick.centre, pick.radius)));
      region_.push_back(base_.inside(base_.add_spindle_torus(torus->a, torus->b, torus->radius)));
    } else {
      const bool globe_first = globe.radius <= pick.radius;
      const Ball& first = globe_first ? globe : pick;
      const Ball& second = globe_first ? pick : globe;
      region_.push_back(base_.inside(base_.add_ball(first.centre, first.radius)));
      // The larger ball only when it cuts the smaller (in 85% of the problems the picking
      // ball lies inside the globe): a redundant sphere is a surface the solver tests on
      // its boxes and may count in its leaves' active sets. The margin covers the rounding
      // of the test, so the region is the same either way.
      if (!(dist(first.centre.data(), second.centre.data()) + first.radius < second.radius * (1 - 1e-9)))
        region_.push_back(base_.inside(base_.add_ball(second.centre, second.radius)));
    }
  };
  // A tet next to the boundary is often emptied by the diametral balls or facet planes
  // of its own subfacets and subsegments (829 of the README example's 5,080 placements):
  // the boundary's constraints of the tet alone decide that before the members are
  // gathered. The problem then holds the tet's vertices, the balls and those
  // constraints -- still a problem the solver finds empty -- and the full gathering
  // would have flagged it too (the tet is a member, and emptiness only accumulates).
  // (A subsegment has two boundary vertices: a tet with fewer has no such constraint.)
  int on_boundary = 0;
  if (constrain)
    for (VertexId v : t.v) on_boundary += boundary->on_boundary(v);
  if (on_boundary >= 2) {
    std::vector<VertexId> own(t.v.begin(), t.v.end());
    std::sort(own.begin(), own.end());
    std::vector<std::pair<std::array<VertexId, 3>, std::array<TetId, 2>>> own_faces;
    const VertexId* v = mesh.vertices(t.tet);
    for (int f = 0; f < 4; ++f) {
      std::array<VertexId, 3> key = {v[core::kFacetVertex[f][0]], v[core::kFacetVertex[f][1]], v[core::kFacetVertex[f][2]]};
      std::sort(key.begin(), key.end());
      own_faces.push_back({key, std::array<TetId, 2>{t.tet, core::tet_of(mesh.neighbors(t.tet)[f])}});
    }
    add_sites_and_balls(own);
    const std::vector<TetId> alone{t.tet};
    if (add_boundary_constraints(mesh, *boundary, alone, own_faces, [&](TetId u) { return boundary->in_domain(u); }, pick,
                                 globe, base_, region_)) {
      empty_ = true;
      return;
    }
    base_ = solver::Problem();
    region_.clear();
    sites_.clear();
  }

  // Circumballs of the tets looked at, each looked up once (the member search and the
  // faces' test below both need them): the engine's when it has them (it computed every
  // domain tet's at its creation: computing them again was 2% of a refinement), else
  // computed the same way. valid: finite tet with a circumcentre. A reference stays
  // valid until the next lookup.
  thread_local CircumballTable circumballs;
  circumballs.start();
  auto compute = [&](TetId u, Circumball& b) {
    const VertexId* v = mesh.vertices(u);
    b.valid = circumcenter(mesh.point(v[0]), mesh.point(v[1]), mesh.point(v[2]), mesh.point(v[3]), b.c);
    if (b.valid) b.r = dist(b.c, mesh.point(v[0]));
  };
  // The entry of u, its ball not necessarily known (a flat boundary tet's is seldom
  // needed, and often takes exact arithmetic: four nearly coplanar points).
  auto entry_of = [&](TetId u) -> Circumball& {
    auto [entry, fresh] = circumballs.find_or_add(u);
    if (fresh) {
      entry->ball_known = false;
      entry->member = false;
      entry->in_domain = -1;
    }
    return *entry;
  };
  // b: u's entry, its ball filled in if not yet known.
  auto ensure_ball = [&](TetId u, Circumball& b) -> Circumball& {
    if (!b.ball_known) {
      b.ball_known = true;
      b.valid = false;
      if (!mesh.is_ghost(u)) {
        const CachedCircumball* cached = cache && u < cache->size() ? &(*cache)[u] : nullptr;
        if (cached && !std::isnan((*cached)[3])) {
          b.valid = (*cached)[3] >= 0;
          if (b.valid) b.c[0] = (*cached)[0], b.c[1] = (*cached)[1], b.c[2] = (*cached)[2], b.r = (*cached)[3];
          if (params.debug_checks) {
            Circumball fresh_b{};
            compute(u, fresh_b);
            if (fresh_b.valid != b.valid ||
                (b.valid && (fresh_b.r != b.r || fresh_b.c[0] != b.c[0] || fresh_b.c[1] != b.c[1] || fresh_b.c[2] != b.c[2])))
              throw std::logic_error("PlacementBuilder: the engine's cached circumball of a tet is stale");
          }
        } else {
          compute(u, b);
        }
      }
    }
    return b;
  };
  auto circumball = [&](TetId u) -> Circumball& { return ensure_ball(u, entry_of(u)); };
  // BoundaryView::in_domain, asked once per tet (the member search and the boundary's
  // constraints both need it). Only with a boundary.
  auto cached_in_domain = [&](TetId u, Circumball& b) {  // b: u's entry
    if (b.in_domain < 0) b.in_domain = boundary->in_domain(u) ? 1 : 0;
    return b.in_domain == 1;
  };
  auto in_domain = [&](TetId u) { return cached_in_domain(u, entry_of(u)); };
  // The tets whose circumballs meet both balls: a face-connected set containing t.
  std::vector<TetId> members{t.tet}, stack{t.tet};
  circumball(t.tet).member = true;
  while (!stack.empty()) {
    const TetId c = stack.back();
    stack.pop_back();
    for (int f = 0; f < 4; ++f) {
      const TetId u = core::tet_of(mesh.neighbors(c)[f]);
      if (circumballs.contains(u)) continue;  // seen
      Circumball& b = entry_of(u);
      // Flat boundary tets (domain.hpp) are left out like ghosts: four nearly coplanar
      // points have a circumball of any size rounding gives them -- often one meeting
      // everything, and the search then crossed every flat tet of a facet (about 350 of
      // 380 members on the hull of a mechanical part). Their vertices belong to the
      // domain tets beside them too. (Tested first: their circumballs are not needed.)
      // Without the boundary's constraints too: there the search crossed the flat tets of
      // two clusters' hull, each circumball in exact arithmetic, and 3,000 points took 99 s.
      if (boundary && !cached_in_domain(u, b)) continue;
      if (!ensure_ball(u, b).valid) continue;
      if (!balls_meet(b.c, b.r, pick.centre.data(), pick.radius) || !balls_meet(b.c, b.r, globe.centre.data(), globe.radius))
        continue;
      b.member = true;
      members.push_back(u);
      stack.push_back(u);
    }
  }

  // The members' vertices (ascending ids), and each face of a member tet -- its vertex
  // ids sorted -- with the tets on its two sides, in the members' order (a face two
  // members share appears once, from the one with the smaller id).
  std::vector<VertexId> site;
  std::vector<std::pair<std::array<VertexId, 3>, std::array<TetId, 2>>> faces;
  site.reserve(4 * members.size());
  faces.reserve(4 * members.size());
  // Each vertex once (stamped by placement), then sorted: sorting the members' four
  // vertices each, repeats and all, was 1.7% of a refinement's time.
  thread_local std::vector<std::uint32_t> seen_at;
  thread_local std::uint32_t stamp = 0;
  if (seen_at.size() < mesh.vertex_capacity()) seen_at.resize(mesh.vertex_capacity(), 0);
  if (++stamp == 0) {  // wrapped: forget every stamp
    std::fill(seen_at.begin(), seen_at.end(), 0u);
    stamp = 1;
  }
  for (TetId c : members) {
    const VertexId* v = mesh.vertices(c);
    for (int i = 0; i < 4; ++i)
      if (seen_at[v[i]] != stamp) {
        seen_at[v[i]] = stamp;
        site.push_back(v[i]);
      }
    for (int f = 0; f < 4; ++f) {
      const TetId u = core::tet_of(mesh.neighbors(c)[f]);
      if (u < c && entry_of(u).member) continue;  // u's copy of the face
      std::array<VertexId, 3> key = {v[core::kFacetVertex[f][0]], v[core::kFacetVertex[f][1]], v[core::kFacetVertex[f][2]]};
      std::sort(key.begin(), key.end());
      faces.push_back({key, std::array<TetId, 2>{c, u}});
    }
  }
  std::sort(site.begin(), site.end());
  // A face becomes a face of x's star only when x conflicts with exactly one of its two
  // tets. It cannot for any x of the search region when both circumballs contain the
  // picking ball, or when neither meets the region (a ghost tet never conflicts with a
  // point inside the domain).
  auto can_bound_cavity = [&](const std::array<TetId, 2>& sides) {
    bool all_contain = true, any_meets = false;
    for (TetId u : sides) {
      if (mesh.is_ghost(u)) {
        all_contain = false;
        continue;
      }
      const Circumball& b = circumball(u);
      if (!b.valid) return true;
      const double reach = dist(b.c, pick.centre.data()) + pick.radius;
      if (!(reach < b.r * (1 - 1e-9))) all_contain = false;
      if (balls_meet(b.c, b.r, pick.centre.data(), pick.radius) && balls_meet(b.c, b.r, globe.centre.data(), globe.radius))
        any_meets = true;
    }
    return any_meets && !all_contain;
  };
  add_sites_and_balls(site);
  if (constrain) {
    empty_ = add_boundary_constraints(mesh, *boundary, members, faces, in_domain, pick, globe, base_, region_);
  }
  if (empty_) return;  // no forbidden region can matter
  // Each potential sliver facet's forbidden region, computed with params.sigma_bar: only
  // the slab's half-width depends on sigma_bar, and problem() recomputes it.
  for (const auto& [key, sides] : faces) {
    // (The slab test first: it needs no circumball, and drops most faces.)
    if (slab_misses(mesh.point(key[0]), mesh.point(key[1]), mesh.point(key[2]), sigma_cap_, pick)) {
      ++cavity_dropped_;
      continue;
    }
    if (!can_bound_cavity(sides)) {
      ++cavity_dropped_;
      continue;
    }
    auto fr = forbidden_region(mesh.point(key[0]), mesh.point(key[1]), mesh.point(key[2]), params.rho_bar, params.sigma_bar);
    if (!fr) continue;
    double off;
    if (region_meets(*fr, sigma_cap_, pick, globe, off)) regions_.push_back(*fr), region_keys_.push_back(key);
    else ++cavity_dropped_;
  }
}

std::optional<PlacementProblem> PlacementBuilder::problem(double sigma_bar, bool forbid, std::size_t max_facets,
                                                          const std::vector<KeyedRegion>* widened) const {
  if (!ready_) return std::nullopt;
  const Ball& pick = *pick_;
  const Ball& globe = *globe_;
  PlacementProblem out;
  out.torus = torus_;
  out.empty = empty_;
  out.forbidden_dropped = cavity_dropped_;
  const double sig = objective_ == PlacementObjective::Distance ? sigma_bar : params_.sigma_bar;
  const double sigma = sig > 0 ? sig : params_.sigma_bar;
  if (sigma > sigma_cap_) throw std::logic_error("PlacementBuilder::problem: sigma_bar above the builder's cap");
  std::vector<std::pair<double, ForbiddenRegion>> kept;
  // A widened facet the builder kept is stated once, with the wider slab (two copies of
  // its spheres would be coincident surfaces, degenerate active sets the solver escalates
  // to exact arithmetic: on the README example 1,855 escalations in 1,011 solves).
  const bool widen = widened && forbid && objective_ == PlacementObjective::Distance;
  std::vector<char> merged(widen ? widened->size() : 0, 0);
  for (std::size_t i = 0; i < regions_.size(); ++i) {
    ForbiddenRegion fr = regions_[i];
    double off;
    bool wide = false;
    if (widen)
      for (std::size_t j = 0; j < widened->size(); ++j)
        if ((*widened)[j].first == region_keys_[i]) {
          merged[j] = 1;
          const double l = fr.shortest_edge;
          fr.half_width = std::max((*widened)[j].second.half_width, 3.0 * sigma * l * l * l / fr.area);
          wide = true;
        }
    if (wide) {  // it holds a point of the search region: kept, nearest first
      kept.push_back({0.0, fr});
      continue;
    }
    if (!region_meets(fr, sigma, pick, globe, off)) {
      ++out.forbidden_dropped;
      continue;
    }
    kept.push_back({off, fr});
  }
  // Nearest the picking centre first (a stable order: faces are visited in the members' order).
  std::stable_sort(kept.begin(), kept.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  if (kept.size() > max_facets) {
    out.forbidden_dropped += kept.size() - max_facets;
    kept.resize(max_facets);
  }
  solver::Problem& pb = out.problem;
  // (Room first: assigning into it then keeps the capacity.)
  pb.reserve(base_.sites().size() + sites_.size(), base_.primitives().size() + 4 * kept.size(),
             base_.nodes().size() + 10 * kept.size() + 1);
  pb = base_;
  std::vector<int> region = region_;
  region.reserve(region.size() + kept.size());
  for (const auto& [unused, fr] : kept) {
    ++out.facets;
    if (objective_ == PlacementObjective::Angle) {
      // area / (3 l^3) * dist: with the unit normal, the weight is area / (3 l^3).
      const double l = fr.shortest_edge;
      pb.add_weighted_plane(fr.normal, fr.offset, fr.area / (3.0 * l * l * l));
    } else if (forbid) {
      const int node = pb.forbidden_region(fr.plus.centre, fr.plus.radius, fr.minus.centre, fr.minus.radius,
                                           fr.normal, fr.offset, fr.half_width);
      region.push_back(pb.negation(node));
    }
  }
  if (widen)
    for (std::size_t j = 0; j < widened->size(); ++j) {
      if (merged[j]) continue;
      const ForbiddenRegion& fr = (*widened)[j].second;
      ++out.facets;
      const int node = pb.forbidden_region(fr.plus.centre, fr.plus.radius, fr.minus.centre, fr.minus.radius,
                                           fr.normal, fr.offset, fr.half_width);
      region.push_back(pb.negation(node));
    }
  if (objective_ == PlacementObjective::Angle && pb.weighted_planes().empty())
    for (const Point3& p : sites_) pb.add_site({p[0], p[1], p[2]});  // nothing can become a sliver: maximise the distance
  pb.set_feasible_region(pb.all_of(std::move(region)));
  return out;
}

bool PlacementBuilder::clear_of_forbidden(const Point3& x, double sigma_bar) const {
  if (!ready_) return false;
  const double sigma = sigma_bar > 0 ? sigma_bar : params_.sigma_bar;
  // Rounding of these few operations is a few ulps of the magnitudes summed; 1e-12 of
  // them is far above it (a point this close to a surface just gets its solve).
  constexpr double kTol = 1e-12;
  auto certain_ball_side = [&](const Ball& b) {  // -1 inside, +1 outside, 0 unsure
    const double d2 = dist2(x.data(), b.centre.data()), r2 = b.radius * b.radius;
    const double g = d2 - r2, tol = kTol * (d2 + r2);
    return g > tol ? 1 : (g < -tol ? -1 : 0);
  };
  for (ForbiddenRegion fr : regions_) {
    double off;
    if (!region_meets(fr, sigma, *pick_, *globe_, off)) continue;  // not in that problem
    const double s = fr.normal[0] * x[0] + fr.normal[1] * x[1] + fr.normal[2] * x[2] - fr.offset;
    const double mag = std::fabs(fr.normal[0] * x[0]) + std::fabs(fr.normal[1] * x[1]) + std::fabs(fr.normal[2] * x[2]) +
                       std::fabs(fr.offset) + fr.half_width;
    if (std::fabs(s) - fr.half_width > kTol * mag) continue;  // off the slab
    // In (or near) the slab: outside the region only if on the same side of both spheres.
    const int a = certain_ball_side(fr.plus), b = certain_ball_side(fr.minus);
    if (a == 0 || a != b) return false;
  }
  return true;
}

std::optional<PlacementProblem> placement_problem(const core::Delaunay& mesh, const RefineParams& params,
                                                  const PoorTet& t, PlacementObjective objective,
                                                  double sigma_bar, bool forbid, std::size_t max_facets,
                                                  const BoundaryView* boundary) {
  return PlacementBuilder(mesh, params, t, objective, boundary, boundary != nullptr, std::max(sigma_bar, params.sigma_bar), nullptr)
      .problem(sigma_bar, forbid, max_facets);
}

std::unique_ptr<SteinerStrategy> make_strategy(StrategyKind kind) {
  switch (kind) {
    case StrategyKind::Circumcenter: return std::make_unique<CircumcenterStrategy>();
    case StrategyKind::OffCenter: return std::make_unique<OffCenterStrategy>();
    case StrategyKind::LiTeng: return std::make_unique<LiTengStrategy>();
    case StrategyKind::SnowGlobeDistance: return std::make_unique<SnowGlobeStrategy>(PlacementObjective::Distance);
    case StrategyKind::SnowGlobeAngle: return std::make_unique<SnowGlobeStrategy>(PlacementObjective::Angle);
  }
  return std::make_unique<CircumcenterStrategy>();
}

}  // namespace snowglobe::refine
