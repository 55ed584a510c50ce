// The refinement loop of refiner.hpp: one engine for every strategy.
#include <snowglobe/refine/construction.hpp>
#include <snowglobe/refine/refiner.hpp>
#include <snowglobe/refine/strategy.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <limits>
#include <numbers>
#include <set>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <unordered_set>

#include <snowglobe/predicates/orient.hpp>
#include <snowglobe/predicates/range.hpp>

#include "boundary_geometry.hpp"
#include "domain.hpp"
#include "poor_tet_queue.hpp"

namespace snowglobe::refine {

StrategyKind parse_strategy(const std::string& name) {
  if (name == "circumcenter" || name == "circumcentre") return StrategyKind::Circumcenter;
  if (name == "offcenter" || name == "off-center" || name == "offcentre") return StrategyKind::OffCenter;
  if (name == "liteng" || name == "li-teng") return StrategyKind::LiTeng;
  if (name == "snowglobe" || name == "snowglobe-distance") return StrategyKind::SnowGlobeDistance;
  if (name == "snowglobe-angle") return StrategyKind::SnowGlobeAngle;
  throw std::invalid_argument("unknown strategy '" + name +
                              "' (circumcenter, offcenter, liteng, snowglobe, snowglobe-angle)");
}

const char* strategy_name(StrategyKind kind) noexcept {
  switch (kind) {
    case StrategyKind::Circumcenter: return "circumcenter";
    case StrategyKind::OffCenter: return "offcenter";
    case StrategyKind::LiTeng: return "liteng";
    case StrategyKind::SnowGlobeDistance: return "snowglobe";
    case StrategyKind::SnowGlobeAngle: return "snowglobe-angle";
  }
  return "?";
}

const char* branch_name(Branch b) noexcept {
  switch (b) {
    case Branch::Circumcenter: return "circumcenter";
    case Branch::OffCenter: return "offcenter";
    case Branch::PickingRandom: return "picking-random";
    case Branch::PickingBestRandom: return "picking-best-random";
    case Branch::SnowGlobe: return "snowglobe";
    case Branch::SnowGlobeRelaxed: return "snowglobe-relaxed-sigma";
    case Branch::SnowGlobeUnforbidden: return "snowglobe-no-forbidden";
    case Branch::Torus: return "torus";
    case Branch::SegmentSplit: return "segment-split";
    case Branch::FacetSplit: return "facet-split";
  }
  return "?";
}

namespace {

using core::Delaunay;
using core::TetId;
using core::VertexId;
using core::kGhost;
using core::kNone;
using detail::Entry;
using detail::Feature;
using detail::P3;
using detail::PoorTetQueue;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::uint32_t kPayloadSteiner = 1;

void validate(const RefineParams& p) {
  auto bad = [](const std::string& what) { throw std::invalid_argument("refine: " + what); };
  if (!(p.rho_bar > kRegularRho)) bad("rho_bar must exceed sqrt(6)/4 = 0.612 (no tet has a smaller radius-edge ratio)");
  if (!(p.sigma_bar >= 0)) bad("sigma_bar must be >= 0");
  if (!(p.gamma >= 0 && p.gamma <= 1)) bad("gamma must be in [0, 1]");
  if (!(p.delta > 0 && p.delta <= 1)) bad("delta must be in (0, 1]");
  // The picking region's points are at least max(gamma l, (1 - delta) R) >= max(gamma,
  // (1 - delta) rho_bar) l from every vertex; below l new edges may be shorter than the
  // shortest one and the packing argument for termination is gone. Measured on the README
  // example: gamma 0.1 (or 0) with delta 1, and gamma 0 with delta 0.9, did not end in
  // 60 s (the radius-edge ratio of the worst tet grew into the thousands); gamma 0.75
  // with delta 1 ended, with 11% more vertices than the defaults.
  const double spacing = std::max(p.gamma, (1 - p.delta) * p.rho_bar);
  if (!(spacing >= 1 - 1e-12)) {
    char why[256];
    std::snprintf(why, sizeof why,
                  "gamma %g and delta %g keep the picking region's points only %.3g times the shortest edge from the "
                  "vertices at rho_bar %g; termination needs gamma = 1 or delta <= 1 - 1/rho_bar = %.4g",
                  p.gamma, p.delta, spacing, p.rho_bar, 1 - 1 / p.rho_bar);
    bad(why);
  }
  if (!(p.max_volume >= 0)) bad("max_volume must be >= 0");
  if (p.progress && p.progress_interval == 0) bad("progress_interval must be >= 1");
  if (!(p.coplanar_tolerance >= 0 && p.coplanar_tolerance < 1)) bad("coplanar_tolerance must be in [0, 1)");
  if (!(p.min_dihedral_deg >= 0 && p.min_dihedral_deg < 70.5))
    bad("min_dihedral_deg must be in [0, 70.5) (no tet has a larger minimum dihedral angle)");
  if (!(p.dihedral_retries >= 0 && p.dihedral_retries <= 16)) bad("dihedral_retries must be in [0, 16]");
}

// What the queue needs of a tet, cheaply (no angles).
struct Measure {
  double shortest = 0, shortest2 = 0, R = kInf, volume = 0;
  P3 centre{};
  bool has_centre = false;  // else R is +inf
};
Measure measure(const double* p[4]) {
  Measure m;
  double l2 = kInf;
  for (const auto& e : kTetEdges) {
    const double dx = p[e[0]][0] - p[e[1]][0], dy = p[e[0]][1] - p[e[1]][1], dz = p[e[0]][2] - p[e[1]][2];
    l2 = std::min(l2, dx * dx + dy * dy + dz * dz);
  }
  m.shortest2 = l2;
  m.shortest = std::sqrt(l2);
  if (circumcenter(p[0], p[1], p[2], p[3], m.centre.data())) {
    m.has_centre = true;
    const double dx = m.centre[0] - p[0][0], dy = m.centre[1] - p[0][1], dz = m.centre[2] - p[0][2];
    m.R = std::sqrt(dx * dx + dy * dy + dz * dz);
  }
  const double u[3] = {p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]};
  const double v[3] = {p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]};
  const double w[3] = {p[3][0] - p[0][0], p[3][1] - p[0][1], p[3][2] - p[0][2]};
  m.volume = (u[0] * (v[1] * w[2] - v[2] * w[1]) + u[1] * (v[2] * w[0] - v[0] * w[2]) +
              u[2] * (v[0] * w[1] - v[1] * w[0])) / 6.0;
  return m;
}

using Key3 = std::array<VertexId, 3>;  // a boundary element; segments have [2] = kNone
Key3 seg_key(VertexId a, VertexId b) { return {std::min(a, b), std::max(a, b), kNone}; }
Key3 tri_key(VertexId a, VertexId b, VertexId c) {
  Key3 k = {a, b, c};
  std::sort(k.begin(), k.end());
  return k;
}

// A queued boundary element. Forced: a proposed Steiner point encroaches it (or left the
// domain through it), so it is split even when no vertex encroaches it.
struct Split {
  Key3 k;
  bool forced;
};

// The engine's boundary as strategies see it (strategy.hpp).
class DomainView final : public BoundaryView {
 public:
  // flat: the engine's per-tet record of Domain::flat, kept for every tet it examined.
  DomainView(const Delaunay& m, const detail::Domain& d, const std::vector<std::uint8_t>& flat) : m_(m), d_(d), flat_(flat) {}
  bool in_domain(TetId t) const override { return m_.is_finite(t) && !flat_[t]; }
  bool subsegment(VertexId a, VertexId b) const override { return d_.subsegment(a, b) >= 0; }
  bool on_boundary(VertexId v) const override { return d_.on_boundary(v); }
  int facet_of(const VertexId* v) const override { return d_.common_facet(v, 3); }
  void facet_plane(int f, std::array<double, 3>& n, double& d) const override {
    // orient3d(a, b, c, x) has the sign of ((b - a) x (c - a)).(x - a), and the domain
    // is negative: UnitPlane's n points outwards.
    const detail::UnitPlane u(d_.facet_plane(f));
    n = {u.n[0], u.n[1], u.n[2]};
    d = u.offset();
  }

 private:
  const Delaunay& m_;
  const detail::Domain& d_;
  const std::vector<std::uint8_t>& flat_;
};

// RefineStats' counters of the domain (describe_domain's).
void set_domain_stats(const detail::Domain& d, RefineStats& st) {
  st.protected_vertices = d.num_protected();
  st.protected_segments = d.num_sharp_segments();
  st.facets = d.num_facets();
  st.facet_pieces = d.num_pieces();
  st.coplanar_tolerance = d.tolerance();
  st.segments = d.num_segments();
  st.points_put_on_facets = d.num_near_vertices();
  st.fold_sine = d.fold_sine();
  st.fold_distance = d.fold_distance();
  st.flat_folds = d.flat_folds();
  st.fold_width = d.fold_width();
}

class Engine {
 public:
  Engine(Delaunay& m, const RefineParams& p, SteinerStrategy& s, EventLog* log)
      : m_(m), p_(p), s_(s), log_(log), rng_(p.seed), view_(m, domain_, flat_), ctx_{m, p, stats_, rng_, &view_, &balls_} {}

  RefineResult run() {
    const auto start = std::chrono::steady_clock::now();
    if (m_.dimension() != 3) throw core::DegenerateInputError("refine: the mesh is not three-dimensional");
    m_.set_debug_checks(p_.debug_checks);
    // Off again however run() ends (a size field's bad value throws mid-refinement).
    struct DebugChecksOff {
      Delaunay& m;
      ~DebugChecksOff() { m.set_debug_checks(false); }
    } debug_checks_off{m_};
    domain_.init(m_, p_.coplanar_tolerance);
    hull_area_ = 0;
    for (const core::FaceRecord& f : core::hull_faces(m_)) hull_area_ += area(f);
    set_domain_stats(domain_, stats_);
    {
      // (RefineStats::size_floor.) The last term is the coordinates' precision: 256 ulps
      // of the largest magnitude, where a domain far from the origin (a unit cube at
      // 2^30, whose ulp is 2^-22) reaches its rounding scale long before 2^-40 of its
      // diagonal.
      double shortest = kInf, largest = 0;
      m_.for_each_finite_edge([&](VertexId a, VertexId b) {
        const double *pa = m_.point(a), *pb = m_.point(b);
        shortest = std::min(shortest, std::hypot(pa[0] - pb[0], pa[1] - pb[1], pa[2] - pb[2]));
      });
      for (VertexId v = 0; v < m_.vertex_capacity(); ++v)
        if (m_.in_mesh(v))
          for (int k = 0; k < 3; ++k) largest = std::max(largest, std::fabs(m_.point(v)[k]));
      size_floor_ = std::max(std::min(std::ldexp(domain_.diagonal(), -40), std::ldexp(shortest, -10)), std::ldexp(largest, -44));
      stats_.size_floor = size_floor_;
    }
    gen_.assign(m_.tet_capacity(), 0);
    balls_.assign(m_.tet_capacity(), kNotCached);
    flat_.assign(m_.tet_capacity(), 0);
    std::vector<TetId> all;
    m_.for_each_finite_tet([&](TetId t) { all.push_back(t); });
    examine(all);
    // A hull flat within the coplanarity tolerance is one facet (or a few) with every tet
    // on it: no domain is left to refine, and the empty mesh would meet every bound.
    if (!all.empty() && std::none_of(all.begin(), all.end(), [&](TetId t) { return domain_tet(t); })) {
      char tol[32];
      std::snprintf(tol, sizeof tol, "%g", domain_.tolerance());
      const bool raised = domain_.tolerance() > p_.coplanar_tolerance;
      throw core::DegenerateInputError(
          "refine: the convex hull is flat within the coplanarity tolerance " + std::string(tol) +
          " (relative to the bounding-box diagonal" + (raised ? "; raised to 16 ulps of the largest coordinate" : "") +
          "): its triangles form " + std::to_string(domain_.num_facets()) + " facet" + (domain_.num_facets() == 1 ? "" : "s") +
          " and all " + std::to_string(all.size()) + " tets lie on one; " +
          (raised ? "the hull is thinner than its coordinates' precision (tolerance 0 takes only exactly coplanar triangles as one facet)"
                  : "a smaller coplanarity tolerance keeps the thin hull's facets apart"));
    }
    // Subsegments through input points that were put on the boundary (a hair inside the
    // hull) need not be edges of the mesh yet: missing ones are split like any other.
    if (domain_.num_near_vertices() > 0)
      domain_.for_each_subsegment([&](VertexId a, VertexId b) {
        if (edge_tet(a, b) == kNone) segments_.push_back({seg_key(a, b), true});
      });

    RefineResult result;
    std::uint64_t next_report = 0;
    while (true) {
      // (Before the budget's test: a zero budget still reports the domain.)
      if (p_.progress && stats_.steiner >= next_report) {
        next_report = stats_.steiner + p_.progress_interval;
        stats_.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        if (!p_.progress(stats_)) {
          result.stopped = true;
          break;
        }
      }
      if (stats_.steiner >= p_.max_steiner) {
        result.budget_exhausted = true;
        break;
      }
      if (!segments_.empty()) {
        const Split sp = segments_.front();
        segments_.pop_front();
        split_segment(sp.k, sp.forced);
      } else if (!facets_.empty()) {
        const Split sp = facets_.front();
        facets_.pop_front();
        split_facet(sp.k, sp.forced);
      } else if (!queue_.empty()) {
        const Entry e = queue_.top();
        queue_.pop();
        process(e);
      } else {
        break;
      }
    }
    m_.set_debug_checks(false);
    stats_.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    m_.for_each_finite_tet([&](TetId t) {
      if (flat_[t]) {
        result.flat_boundary_tets.push_back(t);
        return;
      }
      const VertexId* v = m_.vertices(t);
      for (int f = 0; f < 4; ++f) {
        if (!boundary_face(t, f)) continue;
        // kFacetVertex turns counterclockwise seen from v[f], inside: reversed, outside.
        const VertexId a = v[core::kFacetVertex[f][0]], b = v[core::kFacetVertex[f][1]], c = v[core::kFacetVertex[f][2]];
        const VertexId abc[3] = {a, b, c};
        result.boundary_faces.push_back({{a, c, b}, domain_.common_facet(abc, 3) + 1});
      }
    });
    check_boundary(result.boundary_faces);
    result.stats = stats_;
    result.quality = measure_quality(m_, p_, result.flat_boundary_tets);
    return result;
  }

 private:
  // --- Tets ----------------------------------------------------------------------------
  // p: the tet's vertices (the dihedral bound needs them).
  bool poor(const Measure& q, const double* const p[4], bool& sliver) const {
    sliver = false;
    const double rho = q.shortest > 0 ? q.R / q.shortest : kInf;
    if (rho >= p_.rho_bar) return true;
    if (p_.max_volume > 0 && q.volume > p_.max_volume) return true;
    if (p_.size_field && q.has_centre) {
      const double h = p_.size_field(q.centre.data());
      if (!(h > 0)) {  // 0 or below would refine without end, NaN would be ignored
        char why[160];
        std::snprintf(why, sizeof why, "refine: size_field returned %g at (%.17g, %.17g, %.17g); it must be positive", h,
                      q.centre[0], q.centre[1], q.centre[2]);
        throw std::invalid_argument(why);
      }
      if (q.R > h) return true;
    }
    if (s_.removes_slivers() && p_.sigma_bar > 0 && volume_edge_ratio(q.volume, q.shortest2) < p_.sigma_bar) {
      sliver = true;
      return true;
    }
    if (s_.removes_slivers() && min_dihedral_ > 0 && has_dihedral_below(p[0], p[1], p[2], p[3], cos_min_dihedral_, sin_min_dihedral_)) {
      sliver = true;
      return true;
    }
    return false;
  }

  void consider(TetId t) {
    if (flat_[t]) return;
    const VertexId* v = m_.vertices(t);
    const double* p[4] = {m_.point(v[0]), m_.point(v[1]), m_.point(v[2]), m_.point(v[3])};
    const Measure q = measure(p);
    balls_[t] = {q.centre[0], q.centre[1], q.centre[2], q.has_centre ? q.R : -1.0};
    bool sliver;
    if (!poor(q, p, sliver)) return;
    if (q.shortest < size_floor_) {  // (RefineStats::size_floor)
      ++stats_.below_size_floor;
      return;
    }
    Entry e{q.shortest, {v[0], v[1], v[2], v[3]}, t, gen_[t]};
    std::sort(e.ids.begin(), e.ids.end());
    queue_.push(e);
    pushed_min_ = std::min(pushed_min_, q.shortest);
    if (queue_.size() >= purge_at_) {
      stats_.stale_entries += queue_.purge([&](const Entry& x) { return stale(x); });
      purge_at_ = std::max(kPurgeMin, 2 * queue_.size());
    }
  }

  bool stale(const Entry& e) const { return m_.is_dead(e.tet) || m_.is_ghost(e.tet) || gen_[e.tet] != e.gen; }

  void process(const Entry& e) {
    if (stale(e)) {
      ++stats_.stale_entries;
      return;
    }
    ++stats_.tets_processed;
    PoorTet t;
    t.tet = e.tet;
    const VertexId* v = m_.vertices(e.tet);
    for (int i = 0; i < 4; ++i) {
      t.v[static_cast<std::size_t>(i)] = v[i];
      const double* x = m_.point(v[i]);
      t.p[static_cast<std::size_t>(i)] = {x[0], x[1], x[2]};
    }
    t.quality = tet_quality(t.p[0].data(), t.p[1].data(), t.p[2].data(), t.p[3].data());
    const double* pp[4] = {t.p[0].data(), t.p[1].data(), t.p[2].data(), t.p[3].data()};
    const Measure q = measure(pp);
    t.circumcentre = q.centre;
    poor(q, pp, t.sliver);
    // (poor() tests the dihedral bound last: a sliver by it alone has sigma >= sigma_bar.)
    if (t.sliver && min_dihedral_ > 0 && !(p_.sigma_bar > 0 && volume_edge_ratio(q.volume, q.shortest2) < p_.sigma_bar))
      ++stats_.dihedral_slivers_processed;

    Placement pl = s_.place(ctx_, t);
    const double* x = pl.point.data();
    if (!std::isfinite(x[0]) || !std::isfinite(x[1]) || !std::isfinite(x[2])) {
      ++stats_.unfixable;
      return;
    }
    // The tests below are exact only for coordinates in the predicates' range. Below it
    // a coordinate is 0, as insert() would make it (rounding next to 0 can produce
    // subnormals), so the tests judge the point that would be inserted. Beyond it the
    // point is outside the domain, whose vertices are all in range, and the subfacet to
    // split is sought from the point clamped into the range.
    bool beyond = false;
    for (double& c : pl.point) {
      if (std::fabs(c) < predicates::kMinMagnitude) c = 0.0;
      beyond |= std::fabs(c) > predicates::kMaxMagnitude;
    }
    if (beyond || !domain_.strictly_inside(x, v[0])) {
      // Outside (or on) the domain's boundary: split the subfacet it lies beyond.
      ++stats_.rejected_outside;
      ++stats_.rejected_by_branch[static_cast<int>(pl.branch)];
      P3 seek = pl.point;
      for (double& c : seek) c = std::clamp(c, -predicates::kMaxMagnitude, predicates::kMaxMagnitude);
      const Key3 k = nearest_subfacet(seek.data(), v[0]);
      if (k[0] == kNone || refused_.count(k)) {
        ++stats_.unfixable;
        return;
      }
      facets_.push_back({k, true});
      queue_.push(e);
      return;
    }
    if (domain_.in_protected_ball(x)) {
      // Next to a small input angle: only points there could improve the tet.
      ++stats_.protected_refusals;
      ++stats_.unfixable;
      return;
    }
    const core::Location loc = m_.locate(x, v[0]);
    if (loc.vertex != kNone) {
      ++stats_.unfixable;
      return;
    }
    std::vector<Key3> segs, tris;
    encroached(x, v[0], segs, tris);
    if (!segs.empty() || !tris.empty()) {
      ++stats_.rejected_encroaching;
      ++stats_.rejected_by_branch[static_cast<int>(pl.branch)];
      // One element is split, the one x lies deepest inside (a subsegment before any
      // subfacet, as Ruppert), and the tet is tried again: that split often removes the
      // tet or the other encroachments. Splitting all of them at once made 2-4% more
      // vertices with every strategy (bench_refine inputs, 2026-12-23).
      const Key3 k = deepest(x, segs, tris);
      if (k[0] == kNone) {
        ++stats_.unfixable;
        return;
      }
      (k[2] == kNone ? segments_ : facets_).push_back({k, true});
      queue_.push(e);
      return;
    }
    insert(pl.point, pl.branch, e.key, v[0], Feature{});
  }

  // x's conflict region into cavity_; the encroachment check and the insertion of the
  // same point share it (the mesh does not change in between).
  void conflict_region(const double* x, VertexId hint) {
    if (cavity_valid_ && cavity_point_ == P3{x[0], x[1], x[2]}) return;
    cavity_.clear();
    m_.conflict_region(x, cavity_, hint);
    cavity_point_ = {x[0], x[1], x[2]};
    cavity_valid_ = true;
  }

  // --- Boundary --------------------------------------------------------------------------
  // The subfacets (faces between a domain tet and a ghost or flat tet) and subsegments
  // that x lies strictly inside the diametral balls of, among the faces and edges of x's
  // cavity.
  void encroached(const double* x, VertexId hint, std::vector<Key3>& segs, std::vector<Key3>& tris) {
    conflict_region(x, hint);
    // Each element tested once, in the order first met. A cavity usually holds a handful
    // of boundary elements: a list, and a tree only past a few dozen.
    std::vector<Key3>& seen = seen_;
    seen.clear();
    std::set<Key3> many;
    auto first_time = [&](const Key3& k) {
      if (!many.empty()) return many.insert(k).second;
      if (std::find(seen.begin(), seen.end(), k) != seen.end()) return false;
      seen.push_back(k);
      if (seen.size() > 32) many.insert(seen.begin(), seen.end());
      return true;
    };
    for (TetId c : cavity_) {
      const VertexId* v = m_.vertices(c);
      // A subfacet has three boundary vertices, a subsegment two: most cavity tets have
      // fewer (a ghost vertex counts as none).
      const int nb = boundary_vertices(v);
      if (nb < 2) continue;
      const bool in_domain = domain_tet(c);
      for (int f = 0; f < 4 && nb >= 3; ++f) {
        const TetId u = core::tet_of(m_.neighbors(c)[f]);
        // The subfacet between a domain tet and a ghost or flat one, seen from either.
        if (in_domain ? !boundary_face(c, f) : !domain_tet(u)) continue;
        const VertexId a = v[core::kFacetVertex[f][0]], b = v[core::kFacetVertex[f][1]], d = v[core::kFacetVertex[f][2]];
        if (a == core::kGhost || b == core::kGhost || d == core::kGhost) continue;
        const Key3 k = tri_key(a, b, d);
        if (first_time(k) && detail::in_diametral_ball(m_.point(a), m_.point(b), m_.point(d), x)) tris.push_back(k);
      }
      if (m_.is_ghost(c)) continue;
      for (const auto& e : kTetEdges) {
        const VertexId a = v[e[0]], b = v[e[1]];
        if (domain_.subsegment(a, b) < 0) continue;
        const Key3 k = seg_key(a, b);
        if (first_time(k) && detail::in_diametral_ball(m_.point(a), m_.point(b), x)) segs.push_back(k);
      }
    }
  }

  // Of the elements x encroaches and that are not refused, the subsegment or else the
  // subfacet whose diametral ball x lies deepest in (by the distance to its centre over
  // its radius; ties: the first), or {kNone}.
  Key3 deepest(const double* x, const std::vector<Key3>& segs, const std::vector<Key3>& tris) const {
    Key3 best = {kNone, kNone, kNone};
    double depth = kInf;
    for (const auto* list : {&segs, &tris}) {
      for (const Key3& k : *list) {
        if (refused_.count(k)) continue;
        P3 c;
        double r;
        if (k[2] == kNone) {
          const double *a = m_.point(k[0]), *b = m_.point(k[1]);
          for (int i = 0; i < 3; ++i) c[static_cast<std::size_t>(i)] = 0.5 * (a[i] + b[i]);
          r = 0.5 * std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
        } else if (!triangle_circumcircle(m_.point(k[0]), m_.point(k[1]), m_.point(k[2]), c, r)) {
          r = 0;
        }
        // (A subfacet without a circumcircle in doubles is still encroached: last.)
        const double d = r > 0 ? std::hypot(c[0] - x[0], c[1] - x[1], c[2] - x[2]) / r : 1e300;
        if (d < depth) depth = d, best = k;
      }
      if (best[0] != kNone) return best;
    }
    return best;
  }

  // A domain tet (finite, not flat), and whether facet f of domain tet t is a subfacet
  // (the tet across is a ghost or flat), from the flat_ record: a tet's flatness is fixed
  // at its creation (its vertices' features never change), and Domain::flat walks four
  // vertices' features and facets -- asked on every call, 5% of refining a surface
  // sample's hull.
  bool domain_tet(TetId t) const { return m_.is_finite(t) && !flat_[t]; }
  bool boundary_face(TetId t, int f) const {
    const TetId u = core::tet_of(m_.neighbors(t)[f]);
    return m_.is_ghost(u) || flat_[u];
  }

  // How many of a tet's vertices lie on the boundary (a ghost vertex does not).
  int boundary_vertices(const VertexId* v) const {
    int n = 0;
    for (int i = 0; i < 4; ++i) n += v[i] != kGhost && domain_.on_boundary(v[i]);
    return n;
  }

  // The subfacet a point outside the domain is nearest to (by the distance to its
  // diametral ball), searching outwards from where the point lies; {kNone} if none.
  Key3 nearest_subfacet(const double* x, VertexId hint) {
    const core::Location loc = m_.locate(x, hint);
    if (loc.tet == kNone) return {kNone, kNone, kNone};
    std::vector<TetId> stack{loc.tet};
    std::unordered_set<TetId> seen{loc.tet};
    Key3 best = {kNone, kNone, kNone};
    double best_gap = kInf;
    for (std::size_t steps = 0; !stack.empty() && steps < 2000; ++steps) {
      const TetId c = stack.back();
      stack.pop_back();
      const bool dom = domain_tet(c);
      const VertexId* v = m_.vertices(c);
      for (int f = 0; f < 4; ++f) {
        const TetId u = core::tet_of(m_.neighbors(c)[f]);
        if (dom && boundary_face(c, f)) {
          const VertexId a = v[core::kFacetVertex[f][0]], b = v[core::kFacetVertex[f][1]], d = v[core::kFacetVertex[f][2]];
          P3 cc;
          double r;
          if (triangle_circumcircle(m_.point(a), m_.point(b), m_.point(d), cc, r)) {
            const double gap = std::hypot(cc[0] - x[0], cc[1] - x[1], cc[2] - x[2]) - r;
            if (gap < best_gap) best_gap = gap, best = tri_key(a, b, d);
          }
        }
        if (seen.insert(u).second && (best_gap > 0 || stack.size() < 64)) stack.push_back(u);
      }
    }
    return best;
  }

  // A domain tet with the face k on the boundary (the tet across ghost or flat), or kNone.
  TetId boundary_tet(const Key3& k, int& facet) {
    m_.incident_tets(k[0], scratch_);
    for (TetId t : scratch_) {
      if (!domain_tet(t)) continue;
      const VertexId* v = m_.vertices(t);
      for (int f = 0; f < 4; ++f) {
        if (v[f] == k[0] || v[f] == k[1] || v[f] == k[2]) continue;
        int hits = 0;
        for (int i = 0; i < 4; ++i) hits += v[i] == k[0] || v[i] == k[1] || v[i] == k[2];
        if (hits == 3 && boundary_face(t, f)) {
          facet = f;
          return t;
        }
      }
    }
    return kNone;
  }
  // A finite tet with edge ab, or kNone (the edge is missing).
  TetId edge_tet(VertexId a, VertexId b) {
    m_.incident_tets(a, scratch_);
    for (TetId t : scratch_) {
      if (m_.is_ghost(t)) continue;
      const VertexId* v = m_.vertices(t);
      if (std::find(v, v + 4, b) != v + 4) return t;
    }
    return kNone;
  }

  // The tets around edge ab, starting from t (which contains both); f sees each with its
  // two other vertices. False if the walk does not close (a bug guard).
  template <class F>
  bool around_edge(TetId t, VertexId a, VertexId b, F&& f) const {
    auto others = [&](TetId u, VertexId& x, VertexId& y) {
      int n = 0;
      for (int i = 0; i < 4; ++i) {
        const VertexId w = m_.vertices(u)[i];
        if (w != a && w != b) (n++ == 0 ? x : y) = w;
      }
    };
    VertexId x = kNone, y = kNone;
    others(t, x, y);
    TetId cur = t;
    for (int steps = 0; steps < 100000; ++steps) {
      f(cur, x, y);
      int sx = 0;
      while (m_.vertices(cur)[sx] != x) ++sx;
      const TetId next = core::tet_of(m_.neighbors(cur)[sx]);
      VertexId p = kNone, q = kNone;
      others(next, p, q);
      const VertexId z = p == y ? q : p;
      cur = next, x = y, y = z;
      if (cur == t) return true;
    }
    return false;
  }

  void split_segment(const Key3& k, bool forced) {
    const int seg = domain_.subsegment(k[0], k[1]);
    if (seg < 0) return;  // split already
    const double *a = m_.point(k[0]), *b = m_.point(k[1]);
    const TetId t = edge_tet(k[0], k[1]);
    bool enc = forced || t == kNone;  // a missing subsegment is encroached
    if (!enc) around_edge(t, k[0], k[1], [&](TetId, VertexId x, VertexId y) {
      for (VertexId w : {x, y})
        if (w != kGhost && detail::in_diametral_ball(a, b, m_.point(w))) enc = true;
    });
    if (!enc) return;
    P3 mid;
    if (!domain_.split_point(seg, k[0], k[1], a, b, mid)) {
      ++stats_.protected_refusals;
      refuse(k);  // the piece next to an acute vertex, or a sharp segment's shortest (domain.hpp)
      return;
    }
    if (!detail::snap_to_line(a, b, mid)) ++stats_.boundary_points_rounded;
    if (mid == P3{a[0], a[1], a[2]} || mid == P3{b[0], b[1], b[2]}) {
      refuse(k);  // a and b are neighbouring doubles
      return;
    }
    const double to_a = std::hypot(mid[0] - a[0], mid[1] - a[1], mid[2] - a[2]);
    const double to_b = std::hypot(mid[0] - b[0], mid[1] - b[1], mid[2] - b[2]);
    if (below_floor(std::min(to_a, to_b), k)) return;
    const VertexId m = insert(mid, Branch::SegmentSplit, 0.0, k[0], Feature{Feature::Segment, static_cast<std::uint32_t>(seg)});
    // (A split point that is a vertex already: refused, or a tet whose point encroaches
    // the piece would push the same split again and again, with nothing inserted.)
    if (m != kNone) domain_.split_subsegment(k[0], k[1], m, seg);
    else refuse(k);
  }

  void split_facet(const Key3& k, bool forced) {
    int f = -1;
    const TetId t = boundary_tet(k, f);
    if (t == kNone) return;  // no longer a subfacet: split already
    const double *a = m_.point(k[0]), *b = m_.point(k[1]), *c = m_.point(k[2]);
    if (!forced && !detail::in_diametral_ball(a, b, c, m_.point(m_.vertices(t)[f]))) return;
    const int facet = domain_.common_facet(k.data(), 3);
    P3 cc;
    double r;
    if (facet < 0 || !triangle_circumcircle(a, b, c, cc, r)) {
      refuse(k);
      return;
    }
    if (below_floor(r, k)) return;
    const auto& plane = domain_.surface_plane(facet, cc.data());
    detail::project_to_plane(plane[0].data(), plane[1].data(), plane[2].data(), cc);
    if (!detail::snap_to_plane(plane[0].data(), plane[1].data(), plane[2].data(), cc)) ++stats_.boundary_points_rounded;
    if (domain_.in_protected_ball(cc.data())) {
      ++stats_.protected_refusals;
      refuse(k);
      return;
    }
    // Ruppert's rule: a subfacet circumcentre that encroaches a subsegment splits the
    // subsegment instead (and then the subfacet is looked at again).
    const core::Location loc = m_.locate(cc.data(), k[0]);
    if (loc.vertex != kNone) {
      refuse(k);
      return;
    }
    std::vector<Key3> segs, tris;
    encroached(cc.data(), k[0], segs, tris);
    bool any = false;
    for (const Key3& s : segs)
      if (!refused_.count(s)) segments_.push_front({s, true}), any = true;
    if (any) {
      facets_.push_back({k, forced});
      return;
    }
    if (!domain_.inside_or_on(cc.data(), facet, k[0])) {
      refuse(k);  // beyond another facet, yet no subsegment to blame: leave it
      return;
    }
    if (insert(cc, Branch::FacetSplit, 0.0, k[0], Feature{Feature::Facet, static_cast<std::uint32_t>(facet)}) == kNone)
      refuse(k);  // (as a segment's split point that is a vertex already)
  }

  double area(const core::FaceRecord& f) const {
    const double *p = m_.point(f.v[0]), *q = m_.point(f.v[1]), *r = m_.point(f.v[2]);
    const double u[3] = {q[0] - p[0], q[1] - p[1], q[2] - p[2]}, w[3] = {r[0] - p[0], r[1] - p[1], r[2] - p[2]};
    return 0.5 * std::hypot(u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]);
  }
  // RefineStats::boundary_unpaired_edges and boundary_area_excess. O(boundary faces).
  void check_boundary(const std::vector<core::FaceRecord>& faces) {
    std::unordered_map<std::uint64_t, std::uint32_t> directed;
    directed.reserve(3 * faces.size());
    double total = 0;
    for (const core::FaceRecord& f : faces) {
      total += area(f);
      for (int i = 0; i < 3; ++i) ++directed[std::uint64_t{f.v[static_cast<std::size_t>(i)]} << 32 | f.v[static_cast<std::size_t>((i + 1) % 3)]];
    }
    std::uint64_t unpaired = 0;
    for (const auto& [e, n] : directed) {
      const auto back = directed.find((e & 0xffffffffu) << 32 | e >> 32);
      unpaired += n != 1 || back == directed.end() || back->second != 1;
    }
    stats_.boundary_unpaired_edges = unpaired;
    stats_.boundary_area_excess = hull_area_ > 0 ? total / hull_area_ - 1 : 0.0;
  }

  // Whether k was not refused before.
  bool refuse(const Key3& k) {
    const bool fresh = refused_.insert(k).second;
    if (fresh) ++stats_.boundary_splits_refused;
    return fresh;
  }

  // A boundary split whose point would be nearer than the size floor to the element's
  // own vertices is refused, as poor tets that short are left (RefineStats::size_floor).
  // Two segments a rounding error apart (a needle a few hundred ulps thick) otherwise
  // split each other down to neighbouring doubles, each split a cavity of thousands of
  // tets: 4,000 splits took 1.2 s and 5,000 did not end in 100 s.
  bool below_floor(double edge, const Key3& k) {
    if (!(edge < size_floor_)) return false;
    if (refuse(k)) ++stats_.boundary_below_size_floor;
    return true;
  }

  // --- Insertion -------------------------------------------------------------------------
  VertexId insert(const P3& x_in, Branch branch, double key, VertexId hint, Feature feature) {
    // Coordinates below the predicates' range (rounding next to 0 can produce subnormals)
    // are 0 for any mesh the range admits.
    P3 x = x_in;
    for (double& c : x)
      if (std::fabs(c) < predicates::kMinMagnitude) c = 0.0;
    InsertionEvent ev;
    if (log_) {
      const VertexId nv = m_.nearest_vertex(x.data(), hint);
      const double* q = m_.point(nv);
      ev.nearest = std::sqrt((x[0] - q[0]) * (x[0] - q[0]) + (x[1] - q[1]) * (x[1] - q[1]) + (x[2] - q[2]) * (x[2] - q[2]));
    }
    // Subsegments among the cavity's edges: an insertion off the exact boundary can take
    // one out of the mesh, and a missing subsegment must be split.
    conflict_region(x.data(), hint);
    at_risk_.clear();
    for (TetId c : cavity_) {
      if (m_.is_ghost(c)) continue;
      const VertexId* v = m_.vertices(c);
      if (boundary_vertices(v) < 2) continue;
      for (const auto& e : kTetEdges)
        if (domain_.subsegment(v[e[0]], v[e[1]]) >= 0) at_risk_.push_back(seg_key(v[e[0]], v[e[1]]));
    }
    const core::InsertResult r = m_.insert(x.data(), hint);
    cavity_valid_ = false;
    if (!r.inserted) {
      ++stats_.unfixable;
      return kNone;
    }
    ++stats_.steiner;
    ++stats_.by_branch[static_cast<int>(branch)];
    m_.set_payload(r.vertex, kPayloadSteiner);
    domain_.add_vertex(r.vertex, feature, hint);
    pushed_min_ = kInf;
    examine(m_.last_new_tets());
    // A cavity edge survives the insertion iff a new tet has it (it lay on a face of the
    // cavity's boundary, which a new tet now has): cheaper than looking for it around
    // its vertex, which on a surface's hull has dozens of tets, flat ones included.
    const std::vector<TetId>& fresh = m_.last_new_tets();
    auto survives = [&](const Key3& k) {
      for (TetId t : fresh) {
        const VertexId* v = m_.vertices(t);
        bool a = false, b = false;
        for (int i = 0; i < 4; ++i) a |= v[i] == k[0], b |= v[i] == k[1];
        if (a && b) return true;
      }
      return false;
    };
    for (const Key3& k : at_risk_)
      if (domain_.subsegment(k[0], k[1]) >= 0 && !survives(k)) segments_.push_back({k, true});
    if (log_) {
      ev.key = key;
      ev.point = x;
      ev.branch = branch;
      ev.vertex = r.vertex;
      ev.min_pushed_key = pushed_min_;
      log_->push_back(ev);
    }
    return r.vertex;
  }

  // New (or initial) tets: queue the poor ones, and the boundary elements on them that
  // their vertices encroach. For a subfacet the apex of its domain tet decides (if any
  // vertex is inside the diametral ball, that apex is); for a subsegment, the link
  // vertices, each seen from some new tet around it.
  void examine(const std::vector<TetId>& tets) {
    if (gen_.size() < m_.tet_capacity()) {
      gen_.resize(m_.tet_capacity(), 0);
      balls_.resize(m_.tet_capacity(), kNotCached);
      flat_.resize(m_.tet_capacity(), 0);
    }
    for (TetId t : tets) {
      ++gen_[t];
      balls_[t] = kNotCached;  // consider() caches the domain tets'
      flat_[t] = domain_.flat(m_, t);
    }
    for (TetId t : tets) {
      if (!domain_tet(t)) continue;
      consider(t);
      const VertexId* v = m_.vertices(t);
      const int nb = boundary_vertices(v);  // as in encroached()
      if (nb < 2) continue;
      for (int f = 0; f < 4 && nb >= 3; ++f) {
        if (!boundary_face(t, f)) continue;
        const VertexId a = v[core::kFacetVertex[f][0]], b = v[core::kFacetVertex[f][1]], c = v[core::kFacetVertex[f][2]];
        if (detail::in_diametral_ball(m_.point(a), m_.point(b), m_.point(c), m_.point(v[f])))
          facets_.push_back({tri_key(a, b, c), false});
      }
      for (const auto& e : kTetEdges) {
        const VertexId a = v[e[0]], b = v[e[1]];
        if (domain_.subsegment(a, b) < 0) continue;
        for (int i = 0; i < 4; ++i)
          if (v[i] != a && v[i] != b && detail::in_diametral_ball(m_.point(a), m_.point(b), m_.point(v[i]))) {
            segments_.push_back({seg_key(a, b), false});
            break;
          }
      }
    }
    // A flat tet created next to a domain tet turns that tet's face into a subfacet,
    // which the loop above saw from the domain side; nothing else to do for flat tets.
  }

  Delaunay& m_;
  const RefineParams& p_;
  SteinerStrategy& s_;
  EventLog* log_;
  RefineStats stats_;
  std::mt19937_64 rng_;
  detail::Domain domain_;
  DomainView view_;
  StrategyContext ctx_;
  PoorTetQueue queue_;
  // The queue is purged of stale entries when it reaches twice its size after the last
  // purge (amortised O(1) per push).
  static constexpr std::size_t kPurgeMin = 4096;
  std::size_t purge_at_ = kPurgeMin;
  std::deque<Split> segments_, facets_;
  std::set<Key3> refused_;
  std::vector<std::uint32_t> gen_;
  // Each live domain tet's circumball as consider() measured it, for the strategies
  // (StrategyContext::circumballs); kNotCached for the others.
  static constexpr CachedCircumball kNotCached = {0, 0, 0, std::numeric_limits<double>::quiet_NaN()};
  std::vector<CachedCircumball> balls_;
  // Per tet slot: whether the tet examine() last saw there is flat (Domain::flat).
  std::vector<std::uint8_t> flat_;
  std::vector<TetId> cavity_, scratch_;
  std::vector<Key3> seen_;  // encroached's scratch
  P3 cavity_point_{};
  bool cavity_valid_ = false;
  std::vector<Key3> at_risk_;
  double pushed_min_ = kInf;
  double size_floor_ = 0;
  double hull_area_ = 0;  // the input hull's surface area (check_boundary)
  const double min_dihedral_ = p_.min_dihedral_deg * (std::numbers::pi / 180.0);
  const double cos_min_dihedral_ = std::cos(min_dihedral_), sin_min_dihedral_ = std::sin(min_dihedral_);
};

Histogram make_hist(double lo, double width, std::size_t bins) { return {lo, width, std::vector<std::uint64_t>(bins, 0)}; }
void add(Histogram& h, double x) {
  if (!std::isfinite(x)) x = h.lo + h.width * static_cast<double>(h.counts.size());
  auto i = static_cast<std::ptrdiff_t>(std::floor((x - h.lo) / h.width));
  i = std::clamp<std::ptrdiff_t>(i, 0, static_cast<std::ptrdiff_t>(h.counts.size()) - 1);
  ++h.counts[static_cast<std::size_t>(i)];
}

}  // namespace

FinalQuality measure_quality(const core::Delaunay& mesh, const RefineParams& params, std::span<const core::TetId> skip) {
  FinalQuality fq;
  fq.vertices = mesh.num_vertices();
  fq.dihedral_deg = make_hist(0, 5, 36);
  fq.rho = make_hist(0.6, 0.1, 25);
  fq.sigma_normalized = make_hist(0, 0.1, 30);
  fq.min_dihedral_deg = 180, fq.min_sigma = kInf, fq.min_sigma_normalized = kInf;
  constexpr double kDeg = 180.0 / std::numbers::pi;
  const double bound = params.min_dihedral_deg * (std::numbers::pi / 180.0);  // the engine's min_dihedral_, to the bit
  const double cos_bound = std::cos(bound), sin_bound = std::sin(bound);
  mesh.for_each_finite_tet([&](TetId t) {
    if (std::binary_search(skip.begin(), skip.end(), t)) return;
    const VertexId* v = mesh.vertices(t);
    const TetQuality q = tet_quality(mesh.point(v[0]), mesh.point(v[1]), mesh.point(v[2]), mesh.point(v[3]));
    ++fq.tets;
    fq.min_dihedral_deg = std::min(fq.min_dihedral_deg, q.min_dihedral * kDeg);
    fq.max_dihedral_deg = std::max(fq.max_dihedral_deg, q.max_dihedral * kDeg);
    fq.max_rho = std::max(fq.max_rho, q.rho);
    fq.min_sigma = std::min(fq.min_sigma, q.sigma);
    fq.min_sigma_normalized = std::min(fq.min_sigma_normalized, q.sigma_normalized);
    if (q.rho >= params.rho_bar) ++fq.poor_rho;
    if (params.sigma_bar > 0 && q.sigma < params.sigma_bar) ++fq.slivers;
    // (The engine's own test, so that a tet it kept within rounding of the bound is not
    // reported as below it.)
    if (params.min_dihedral_deg > 0 &&
        has_dihedral_below(mesh.point(v[0]), mesh.point(v[1]), mesh.point(v[2]), mesh.point(v[3]), cos_bound, sin_bound))
      ++fq.small_dihedral;
    if (params.max_volume > 0 && q.volume > params.max_volume) {
      ++fq.too_large;
    } else if (params.size_field) {
      double c[3];
      if (circumcenter(mesh.point(v[0]), mesh.point(v[1]), mesh.point(v[2]), mesh.point(v[3]), c) &&
          q.circumradius > params.size_field(c))
        ++fq.too_large;
    }
    for (double d : q.dihedral) add(fq.dihedral_deg, d * kDeg);
    add(fq.rho, q.rho);
    add(fq.sigma_normalized, q.sigma_normalized);
  });
  if (fq.tets == 0) fq.min_dihedral_deg = fq.min_sigma = fq.min_sigma_normalized = 0;
  return fq;
}

RefineResult refine(core::Delaunay& mesh, const RefineParams& params, SteinerStrategy& strategy, EventLog* log) {
  validate(params);
  Engine engine(mesh, params, strategy, log);
  return engine.run();
}

RefineStats describe_domain(const core::Delaunay& mesh, const RefineParams& params) {
  validate(params);
  if (mesh.dimension() != 3) throw core::DegenerateInputError("refine: the mesh is not three-dimensional");
  detail::Domain d;
  d.init(mesh, params.coplanar_tolerance);
  RefineStats st;
  set_domain_stats(d, st);
  return st;
}

RefineResult refine(core::Delaunay& mesh, const RefineParams& params, EventLog* log) {
  validate(params);
  auto strategy = make_strategy(params.strategy);
  Engine engine(mesh, params, *strategy, log);
  return engine.run();
}

}  // namespace snowglobe::refine
