#include "kkt_internal.hpp"

#include <bit>
#include <map>
#include <set>

namespace snowglobe::solver {

using namespace detail;

namespace {


// Whether the surface of primitive q certainly misses the ball (c0, r0).
bool surface_misses(const Primitive& q, const V3<DI>& c0, const DI& r0) {
  const V3<DI> c{DI(q.v[0]), DI(q.v[1]), DI(q.v[2])};
  if (q.kind == Primitive::Kind::Ball) {
    // The sphere |x - c| = r misses the ball iff |c - c0| > r + r0 or r > |c - c0| + r0.
    const DI d2 = dot(sub(c, c0), sub(c, c0));
    const DI far = d2 - sqr(DI(q.s) + r0);
    const DI rr = DI(q.s) - r0;
    const bool contains_ball = rr.lo() > 0 && (sqr(rr) - d2).lo() > 0;
    return far.lo() > 0 || contains_ball;
  }
  // The plane n.x = d misses the ball iff |n.c0 - d| > r0 |n|.
  const DI off = dot(c, c0) - DI(q.s);
  return (sqr(off) - sqr(r0) * dot(c, c)).lo() > 0;
}

// Surfaces of primitives that cannot meet the bounding ball are never active.
std::vector<int> surfaces_meeting(const Problem& p, int bound, SolverStats& stats) {
  const Primitive& b = p.primitives()[static_cast<std::size_t>(bound)];
  const V3<DI> c0{DI(b.v[0]), DI(b.v[1]), DI(b.v[2])};
  std::vector<int> keep;
  for (std::size_t j = 0; j < p.primitives().size(); ++j) {
    if (surface_misses(p.primitives()[j], c0, DI(b.s))) ++stats.pruned_surfaces;
    else keep.push_back(static_cast<int>(j));
  }
  return keep;
}

// A ball covering a Voronoi feature (vertex, edge, facet or cell) of the hints'
// Delaunay triangulation: the feature is the convex hull of the circumcentres of the
// tets around the Delaunay face, when it is bounded (the face is off the hull).
struct Cover {
  bool bounded = false;
  V3<DI> centre;
  DI radius;
};

Cover cover_of(const std::vector<V3<DI>>& centres) {
  Cover c;
  if (centres.empty()) return c;
  double m[3] = {0, 0, 0};
  for (const auto& x : centres)
    for (std::size_t k = 0; k < 3; ++k) m[k] += 0.5 * (x[k].lo() + x[k].hi()) / static_cast<double>(centres.size());
  c.centre = {DI(m[0]), DI(m[1]), DI(m[2])};
  double r2 = 0;  // farthest corner of any circumcentre box, rounded up
  for (const auto& x : centres) {
    DI d2(0.0);
    for (std::size_t k = 0; k < 3; ++k) {
      // The subtraction rounds; one ulp up keeps the bound above the true distance.
      const double far = std::nextafter(std::max(std::fabs(x[k].lo() - m[k]), std::fabs(x[k].hi() - m[k])), INFINITY);
      d2 = d2 + sqr(DI(far));
    }
    r2 = std::max(r2, d2.hi());
  }
  c.radius = sqrt(DI(r2));
  c.radius = DI(c.radius.hi(), c.radius.hi());
  c.bounded = true;
  return c;
}

// Sites that are nowhere in the bounding ball the nearest: some other site q is nearer
// on all of it, max over the ball of |x - q|² - |x - p|² = 2 (p - q).c + 2 |p - q| r +
// |q|² - |p|² < 0. Their Voronoi cells miss the region, so they are never active.
std::vector<bool> sites_missing(const Problem& p, int bound, SolverStats& stats) {
  const Primitive& b = p.primitives()[static_cast<std::size_t>(bound)];
  const V3<DI> c{DI(b.v[0]), DI(b.v[1]), DI(b.v[2])};
  const DI r(b.s);
  const std::size_t n = p.sites().size();
  std::vector<V3<DI>> P(n);
  for (std::size_t i = 0; i < n; ++i) P[i] = {DI(p.sites()[i][0]), DI(p.sites()[i][1]), DI(p.sites()[i][2])};
  std::vector<bool> miss(n, false);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n && !miss[i]; ++j) {
      if (j == i) continue;
      const V3<DI> d = sub(P[i], P[j]);  // p - q
      const DI worst = DI(2.0) * dot(d, c) + DI(2.0) * sqrt(dot(d, d)) * r + dot(P[j], P[j]) - dot(P[i], P[i]);
      if (worst.hi() < 0) miss[i] = true;
    }
  for (bool m : miss) stats.pruned_sites += m;
  return miss;
}

}  // namespace


SolverResult solve_brute_force(const Problem& problem, const SolverOptions& options) {
  if (const auto u = unit_scaled(problem)) return scaled_back(solve_brute_force(u->problem, options), *u);
  if (objective_count(problem) == 0 || bounding_ball(problem, problem.root()) < 0) return trivial(problem);
  std::vector<int> all(problem.primitives().size());
  for (std::size_t j = 0; j < all.size(); ++j) all[j] = static_cast<int>(j);
  const std::size_t n = objective_count(problem);
  SolverResult r = run(problem, options, [&](auto&& visit, auto&&) {
    std::vector<int> sites(n), K;
    for (std::size_t i = 0; i < n; ++i) sites[i] = static_cast<int>(i);
    for_each_subset(sites, 4, K, [&](const std::vector<int>& k) {
      if (!k.empty()) visit(k, all);
    });
  });
  // A torus active set the interval Newton search left undecided (a singular solution)
  // may hide the optimum: branch and bound, which bounds it by boxes, answers instead.
  if (r.stats.unsupported > 0) return solve_branch_and_bound(problem, options);
  return r;
}

SolverResult solve_pruned(const Problem& problem, const SolverOptions& options) {
  if (const auto u = unit_scaled(problem)) return scaled_back(solve_pruned(u->problem, options), *u);
  if (problem.has_torus()) return solve_branch_and_bound(problem, options);
  const int bound = bounding_ball(problem, problem.root());
  if (objective_count(problem) == 0 || bound < 0) return trivial(problem);
  // Weighted planes have no Voronoi hints: only the surfaces are pruned.
  if (problem.delaunay_simplices().empty() || !problem.weighted_planes().empty()) return solve_brute_force(problem, options);
  SolverStats pruning;
  const std::vector<int> surfaces = surfaces_meeting(problem, bound, pruning);
  const std::vector<bool> missing = sites_missing(problem, bound, pruning);
  const Primitive& bb = problem.primitives()[static_cast<std::size_t>(bound)];
  const V3<DI> c0{DI(bb.v[0]), DI(bb.v[1]), DI(bb.v[2])};
  const DI r0(bb.s);

  // The hint tets and their circumcentres (interval enclosures; none for a flat tet).
  std::vector<std::array<int, 4>> tets;
  for (const auto& h : problem.delaunay_simplices())
    if (h.size() == 4) tets.push_back({h[0], h[1], h[2], h[3]});
  if (tets.empty()) return solve_brute_force(problem, options);  // hints without tets: no features
  std::vector<std::optional<V3<DI>>> centre(tets.size());
  const Inputs<DI> in = make_inputs<DI>(problem);
  for (std::size_t t = 0; t < tets.size(); ++t) {
    const V3<DI>& a = in.P[static_cast<std::size_t>(tets[t][0])];
    V3<DI> rows[3];
    DI rhs[3];
    for (int i = 0; i < 3; ++i) {
      const auto I = static_cast<std::size_t>(tets[t][static_cast<std::size_t>(i) + 1]);
      const V3<DI> d = sub(in.P[I], a);
      rows[i] = {DI(2.0) * d[0], DI(2.0) * d[1], DI(2.0) * d[2]};
      rhs[i] = in.P2[I] - in.P2[static_cast<std::size_t>(tets[t][0])];
    }
    const DI det = dot(rows[0], cross(rows[1], rows[2]));
    if (sgn(det) != Sgn::Pos && sgn(det) != Sgn::Neg) continue;
    const V3<DI> bc = cross(rows[1], rows[2]), ca = cross(rows[2], rows[0]), ab = cross(rows[0], rows[1]);
    V3<DI> x;
    for (std::size_t k = 0; k < 3; ++k) x[k] = (rhs[0] * bc[k] + rhs[1] * ca[k] + rhs[2] * ab[k]) / det;
    centre[t] = x;
  }
  // Every face of every tet, with the tets around it; a triangle in one tet is on the hull.
  std::map<std::vector<int>, std::vector<std::size_t>> around;
  for (std::size_t t = 0; t < tets.size(); ++t) {
    std::array<int, 4> v = tets[t];
    std::sort(v.begin(), v.end());
    for (std::uint32_t mask = 1; mask < 16; ++mask) {
      std::vector<int> face;
      for (std::size_t k = 0; k < 4; ++k)
        if (mask & (1u << k)) face.push_back(v[k]);
      around[face].push_back(t);
    }
  }
  std::set<std::vector<int>> on_hull;  // faces of hull triangles (their features are unbounded)
  for (const auto& [face, ts] : around) {
    if (face.size() != 3 || ts.size() != 1) continue;
    for (std::uint32_t mask = 1; mask < 8; ++mask) {
      std::vector<int> sub_face;
      for (std::size_t k = 0; k < 3; ++k)
        if (mask & (1u << k)) sub_face.push_back(face[k]);
      on_hull.insert(sub_face);
    }
  }

  // Larger sets first: Voronoi vertices and edges inside the region give a good
  // incumbent early, and a feature whose farthest point from its sites cannot beat it
  // is skipped (t = |x - p| <= |p - centre| + radius on the covering ball).
  std::vector<const std::pair<const std::vector<int>, std::vector<std::size_t>>*> order;
  for (const auto& entry : around) order.push_back(&entry);
  std::stable_sort(order.begin(), order.end(), [](auto* a, auto* b) { return a->first.size() > b->first.size(); });
  SolverResult r = run(problem, options, [&](auto&& visit, auto&& incumbent) {
    std::vector<int> allowed;
    for (const auto* entry : order) {
      const std::vector<int>& K = entry->first;
      const std::vector<std::size_t>& ts = entry->second;
      bool usable = true;
      for (int i : K) usable &= !missing[static_cast<std::size_t>(i)];
      if (!usable) continue;
      // The Voronoi feature of K: bounded when K is off the hull and every circumcentre is known.
      Cover cover;
      if (!on_hull.count(K)) {
        std::vector<V3<DI>> cs;
        bool known = true;
        for (std::size_t t : ts) {
          if (centre[t]) cs.push_back(*centre[t]);
          else known = false;
        }
        if (known) cover = cover_of(cs);
      }
      if (!cover.bounded) {
        visit(K, surfaces);
        continue;
      }
      const V3<DI>& p0 = in.P[static_cast<std::size_t>(K[0])];
      const DI reach = sqrt(dot(sub(p0, cover.centre), sub(p0, cover.centre))) + cover.radius;
      if (sqr(reach).hi() < incumbent()) {
        ++pruning.pruned_sites;
        continue;
      }
      // A feature outside the bounding ball holds no candidate; surfaces must meet it.
      const DI gap = dot(sub(cover.centre, c0), sub(cover.centre, c0)) - sqr(cover.radius + r0);
      if (gap.lo() > 0) {
        ++pruning.pruned_sites;
        continue;
      }
      allowed.clear();
      for (int j : surfaces)
        if (!surface_misses(problem.primitives()[static_cast<std::size_t>(j)], cover.centre, cover.radius))
          allowed.push_back(j);
      visit(K, allowed);
    }
  });
  r.stats.pruned_surfaces = pruning.pruned_surfaces;
  r.stats.pruned_sites = pruning.pruned_sites;
  return r;
}


}  // namespace snowglobe::solver
