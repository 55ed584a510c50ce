#include <snowglobe/core/delaunay.hpp>

#include <algorithm>
#include <array>
#include <cassert>
#include <string>

#include <snowglobe/core/spatial_sort.hpp>
#include <snowglobe/predicates/insphere.hpp>
#include <snowglobe/predicates/orient.hpp>
#include <snowglobe/predicates/perturbation.hpp>
#include <snowglobe/predicates/range.hpp>

namespace snowglobe::core {

namespace {
namespace sp = snowglobe::predicates;
using sp::Sign;

bool same_point(const double* a, const double* b) {
  return a[0] == b[0] && a[1] == b[1] && a[2] == b[2];
}

constexpr std::uint64_t kEmptyKey = ~std::uint64_t{0};
}  // namespace

std::size_t Delaunay::num_finite_tets() const noexcept { return num_live_tets() - num_ghost_; }

// Construction -------------------------------------------------------------------------

std::vector<VertexId> Delaunay::insert_range(std::span<const double> xyz) {
  const std::size_t n = xyz.size() / 3;
  for (std::size_t i = 0; i < n; ++i) sp::validate_point(&xyz[3 * i], i);
  const auto first = static_cast<VertexId>(vertex_capacity());
  // About 6.7 tets per point for uniform points; reserving avoids doubling the arrays.
  reserve(vertex_capacity() + n, num_live_tets() + 7 * n + 64);
  for (std::size_t i = 0; i < n; ++i) add_vertex(&xyz[3 * i]);
  const std::size_t dups_before = duplicates_.size();
  for (const std::uint32_t k : brio_order(xyz)) {
    const VertexId v = first + k;
    if (dimension_ < 3) {
      pending_.push_back(v);
      try_initialize();
    } else {
      insert_vertex(v, last_tet_);
    }
  }
  if (dimension_ < 3) {
    static const char* const kWhat[] = {"", "coincident", "collinear", "coplanar"};
    if (pending_.empty()) throw DegenerateInputError("cannot triangulate: no points were given");
    throw DegenerateInputError("cannot triangulate: all " + std::to_string(pending_.size()) +
                               " points seen so far are " + kWhat[init_count_] +
                               " (a 3D triangulation needs four affinely independent points)");
  }
  debug_check("insert_range");
  std::vector<VertexId> result(n);
  for (std::size_t i = 0; i < n; ++i) result[i] = first + static_cast<VertexId>(i);
  for (std::size_t d = dups_before; d < duplicates_.size(); ++d)
    if (duplicates_[d].first >= first) result[duplicates_[d].first - first] = duplicates_[d].second;
  return result;
}

InsertResult Delaunay::insert(const double* p, VertexId hint) {
  sp::validate_point(p, vertex_capacity());
  const VertexId v = add_vertex(p);
  if (dimension_ < 3) {
    pending_.push_back(v);
    try_initialize();
    return {v, true};
  }
  const VertexId r = insert_vertex(v, start_tet(hint));
  debug_check("insert");
  return {r, r == v};
}

// Collects four affinely independent points among the buffered ones, incrementally
// (O(1) per point), then builds the first tet, closes it with four ghost tets and
// inserts the rest of the buffer.
void Delaunay::try_initialize() {
  const VertexId v = pending_.back();
  const double* p = point(v);
  switch (init_count_) {
    case 0: init_[init_count_++] = v; break;
    case 1: if (!same_point(point(init_[0]), p)) init_[init_count_++] = v; break;
    case 2: if (!sp::collinear(point(init_[0]), point(init_[1]), p)) init_[init_count_++] = v; break;
    default:
      if (sp::orient3d(point(init_[0]), point(init_[1]), point(init_[2]), p) != Sign::Zero)
        init_[init_count_++] = v;
  }
  if (init_count_ < 4) return;

  VertexId a = init_[0], b = init_[1];
  const VertexId c = init_[2], d = init_[3];
  if (sp::orient3d(point(a), point(b), point(c), point(d)) == Sign::Negative) std::swap(a, b);
  if (mark_.size() < tet_capacity() + 5) mark_.resize(tet_capacity() + 5, kUnmarked);
  const TetId t0 = new_tet();
  VertexId* tv = vertices_mut(t0);
  tv[0] = a, tv[1] = b, tv[2] = c, tv[3] = d;
  new_tets_.clear();
  for (int f = 0; f < 4; ++f) {
    const TetId g = new_tet();
    VertexId* gv = vertices_mut(g);
    tv = vertices_mut(t0);
    // The hull facet seen from outside: reversed, so kGhost lies on its positive side.
    gv[0] = tv[kFacetVertex[f][0]], gv[1] = tv[kFacetVertex[f][2]], gv[2] = tv[kFacetVertex[f][1]];
    gv[3] = kGhost;
    link(half_facet(g, 3), half_facet(t0, f));
    new_tets_.push_back(g);
  }
  pair_apex_facets(new_tets_, kGhost);
  for (int i = 0; i < 4; ++i) vertex_tet_[vertices(t0)[i]] = t0;
  dimension_ = 3;
  num_vertices_ = 4;
  num_ghost_ = 4;
  last_tet_ = t0;
  stats_.insertions += 4;

  std::vector<VertexId> rest;
  for (VertexId w : pending_)
    if (w != a && w != b && w != c && w != d) rest.push_back(w);
  pending_.clear();
  for (VertexId w : rest) insert_vertex(w, last_tet_);
}

// Insertion ----------------------------------------------------------------------------

VertexId Delaunay::insert_vertex(VertexId v, TetId start) {
  const double* p = point(v);
  if (cavity_cached(p, v)) {
    // conflict_region found this point's cavity (it is no duplicate: that query stops
    // at a vertex), and nothing changed since.
    cavity_cache_.valid = false;
    stellate(v);
    clear_marks();
    ++num_vertices_;
    ++stats_.insertions;
    return v;
  }
  std::uint64_t steps = 0;
  const TetId t = walk(p, start, steps);
  stats_.walk_steps += steps;
  if (!is_ghost(t)) {
    // A point equal to a vertex lies in the closure of a tet only as its vertex.
    for (int i = 0; i < 4; ++i) {
      const VertexId w = vertices(t)[i];
      if (same_point(point(w), p)) {
        ++stats_.duplicates;
        duplicates_.emplace_back(v, w);
        return w;
      }
    }
  }
  // The located tet contains p (or p lies strictly beyond its hull facet), so it is in
  // conflict without a predicate call: the circumball contains the closed tet.
  find_cavity(t, p, v);
  stellate(v);
  clear_marks();
  ++num_vertices_;
  ++stats_.insertions;
  return v;
}

TetId Delaunay::start_tet(VertexId hint) const {
  if (hint != kNone && in_mesh(hint)) return vertex_tet_[hint];
  return last_tet_;
}

// Remembering stochastic visibility walk: leave through a facet that has p strictly on
// its far side, never back through the facet just entered, trying facets from a
// reproducible pseudo-random start so the walk cannot cycle.
TetId Delaunay::walk(const double* p, TetId t, std::uint64_t& steps) const {
  if (is_ghost(t)) t = tet_of(neighbors(t)[3]);
  int entered = -1;
  std::uint32_t rng = 0x2545F491u;
  for (;;) {
    ++steps;
    const VertexId* v = vertices(t);
    if (v[3] == kGhost) return t;
    rng = rng * 1664525u + 1013904223u;
    const int r = static_cast<int>(rng >> 30);
    int exit = -1;
    for (int k = 0; k < 4; ++k) {
      const int f = (r + k) & 3;
      if (f == entered) continue;
      if (sp::orient3d(point(v[kFacetVertex[f][0]]), point(v[kFacetVertex[f][1]]),
                       point(v[kFacetVertex[f][2]]), p) == Sign::Negative) {
        exit = f;
        break;
      }
    }
    if (exit < 0) return t;
    const HalfFacet h = neighbors(t)[exit];
    t = tet_of(h);
    entered = facet_of(h);
  }
}

bool Delaunay::in_conflict(TetId t, const double* p, VertexId pid) const {
  const VertexId* v = vertices(t);
  if (v[3] == kGhost) {
    const Sign o = sp::orient3d(point(v[0]), point(v[1]), point(v[2]), p);
    if (o != Sign::Zero) return o == Sign::Positive;
    // On the hull plane: the ghost tet behaves as the finite tet behind the facet,
    // whose circumsphere meets the plane in the facet's circumcircle.
    v = vertices(tet_of(neighbors(t)[3]));
  }
  // The inline filter first: the perturbation (out of line) is needed only on a tie.
  const Sign s = sp::insphere(point(v[0]), point(v[1]), point(v[2]), point(v[3]), p);
  if (s != Sign::Zero) return s == Sign::Positive;
  return sp::insphere_sos(point(v[0]), point(v[1]), point(v[2]), point(v[3]), p, v[0], v[1],
                          v[2], v[3], pid) == Sign::Positive;
}

void Delaunay::find_cavity(TetId seed, const double* p, VertexId pid) const {
  cavity_cache_.valid = false;  // cavity_ and boundary_ are overwritten
  if (mark_.size() < tet_capacity()) mark_.resize(tet_capacity(), kUnmarked);
  cavity_.clear();
  outside_.clear();
  boundary_.clear();
  stack_.clear();
  mark_[seed] = kInCavity;
  cavity_.push_back(seed);
  stack_.push_back(seed);
  while (!stack_.empty()) {
    const TetId t = stack_.back();
    stack_.pop_back();
    for (int f = 0; f < 4; ++f) {
      const HalfFacet h = neighbors(t)[f];
      const TetId u = tet_of(h);
      if (mark_[u] == kInCavity) continue;
      if (mark_[u] == kUnmarked) {
        if (in_conflict(u, p, pid)) {
          mark_[u] = kInCavity;
          cavity_.push_back(u);
          stack_.push_back(u);
          continue;
        }
        mark_[u] = kOutside;
        outside_.push_back(u);
      }
      const VertexId* v = vertices(t);
      boundary_.push_back({v[kFacetVertex[f][0]], v[kFacetVertex[f][1]], v[kFacetVertex[f][2]], h});
    }
  }
}

void Delaunay::clear_marks() const {
  for (TetId t : cavity_) mark_[t] = kUnmarked;
  for (TetId t : outside_) mark_[t] = kUnmarked;
}

// For a tet whose apex (the vertex all new tets share) is in slot s, facet g != s
// passes through the apex and the edge kApexEdge[s][g] (two other slots).
constexpr int kApexEdge[4][4][2] = {
    {{0, 0}, {2, 3}, {1, 3}, {1, 2}},
    {{2, 3}, {0, 0}, {0, 3}, {0, 2}},
    {{1, 3}, {0, 3}, {0, 0}, {0, 1}},
    {{1, 2}, {0, 2}, {0, 1}, {0, 0}},
};

// Cones every boundary facet of the cavity to the apex, reusing the cavity's slots.
void Delaunay::stellate(VertexId apex) {
  touch_topology();
  std::size_t removed_ghosts = 0;
  for (TetId t : cavity_) removed_ghosts += is_ghost(t);
  new_tets_.clear();
  std::size_t reuse = 0, added_ghosts = 0;
  EdgeTable table = begin_edge_pairing(boundary_.size());
  for (const BoundaryFacet& bf : boundary_) {
    const TetId n = reuse < cavity_.size() ? cavity_[reuse++] : new_tet();
    VertexId tv[4] = {bf.a, bf.b, bf.c, apex};
    int apex_slot = 3;
    for (int g = 0; g < 3; ++g) {
      if (tv[g] != kGhost) continue;
      // Even permutation that moves the ghost to slot 3.
      std::swap(tv[g], tv[3]);
      std::swap(tv[(g + 1) % 3], tv[(g + 2) % 3]);
      apex_slot = g;
      ++added_ghosts;
      break;
    }
    std::copy(tv, tv + 4, vertices_mut(n));
    link(half_facet(n, apex_slot), bf.outer);
    for (int g = 0; g < 4; ++g) {
      if (g == apex_slot) continue;
      pair_edge(table, tv[kApexEdge[apex_slot][g][0]], tv[kApexEdge[apex_slot][g][1]], half_facet(n, g));
    }
    for (int i = 0; i < 4; ++i)
      if (tv[i] != kGhost) vertex_tet_[tv[i]] = n;
    new_tets_.push_back(n);
  }
  end_edge_pairing();
  for (std::size_t i = reuse; i < cavity_.size(); ++i) free_tet(cavity_[i]);
  num_ghost_ = num_ghost_ + added_ghosts - removed_ghosts;
  stats_.cavity_tets += cavity_.size();
  stats_.new_tets += new_tets_.size();
  last_tet_ = new_tets_.front();
}

// Two facets through the apex meet when they have the same edge opposite the apex:
// open addressing on the edge's vertex pair, cleared after each use.
Delaunay::EdgeTable Delaunay::begin_edge_pairing(std::size_t tets) {
  std::size_t cap = 16;
  int shift = 60;
  while (cap < 6 * tets) cap *= 2, --shift;
  if (edge_table_.size() < cap) edge_table_.assign(cap, EdgeSlot{kEmptyKey, kNone, 0});
  if (++edge_stamp_ == 0) {  // wrapped: forget every old stamp
    for (EdgeSlot& slot : edge_table_) slot.stamp = 0;
    edge_stamp_ = 1;
  }
  return {cap - 1, shift};
}

void Delaunay::pair_edge(const EdgeTable& table, VertexId u, VertexId w, HalfFacet h) {
  const std::uint64_t key = u < w ? (std::uint64_t{u} << 32) | w : (std::uint64_t{w} << 32) | u;
  for (std::size_t s = static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> table.shift);;
       s = (s + 1) & table.mask) {
    EdgeSlot& slot = edge_table_[s];
    if (slot.stamp != edge_stamp_) {
      slot = {key, h, edge_stamp_};
      return;
    }
    if (slot.key == key) {
      link(slot.h, h);
      return;
    }
  }
}

void Delaunay::end_edge_pairing() {
  // Nothing to clear: the next pairing takes a new stamp.
}

void Delaunay::pair_apex_facets(std::span<const TetId> tets, VertexId apex) {
  const EdgeTable table = begin_edge_pairing(tets.size());
  for (const TetId t : tets) {
    const VertexId* v = vertices(t);
    int a = 0;
    while (v[a] != apex) ++a;
    for (int g = 0; g < 4; ++g)
      if (g != a) pair_edge(table, v[kApexEdge[a][g][0]], v[kApexEdge[a][g][1]], half_facet(t, g));
  }
  end_edge_pairing();
}

// Queries ------------------------------------------------------------------------------

Location Delaunay::locate(const double* p, VertexId hint) const {
  Location loc;
  if (dimension_ < 3) return loc;
  std::uint64_t steps = 0;
  loc.tet = walk(p, start_tet(hint), steps);
  loc.outside = is_ghost(loc.tet);
  if (!loc.outside)
    for (int i = 0; i < 4; ++i)
      if (same_point(point(vertices(loc.tet)[i]), p)) loc.vertex = vertices(loc.tet)[i];
  return loc;
}

bool Delaunay::cavity_cached(const double* p, VertexId pid) const {
  const CavityCache& cc = cavity_cache_;
  return cc.valid && cc.pid == pid && cc.version == topology_version() && cc.point[0] == p[0] && cc.point[1] == p[1] &&
         cc.point[2] == p[2];
}

bool Delaunay::search_conflict(const double* p, VertexId hint) const {
  const auto pid = static_cast<VertexId>(vertex_capacity());
  if (cavity_cached(p, pid)) return true;  // the same question since the last search, and nothing changed
  const Location loc = locate(p, hint);
  if (loc.tet == kNone || loc.vertex != kNone) return false;
  find_cavity(loc.tet, p, pid);
  clear_marks();
  cavity_cache_ = {true, {p[0], p[1], p[2]}, pid, topology_version()};
  return true;
}

void Delaunay::conflict_region(const double* p, std::vector<TetId>& out, VertexId hint) const {
  out.clear();
  if (search_conflict(p, hint)) out = cavity_;
}

void Delaunay::conflict_boundary(const double* p, std::vector<CavityFacet>& out, VertexId hint) const {
  out.clear();
  if (!search_conflict(p, hint)) return;
  out.reserve(boundary_.size());
  for (const BoundaryFacet& f : boundary_) {
    const HalfFacet back = neighbors(tet_of(f.outer))[facet_of(f.outer)];  // the cavity tet's side
    out.push_back({{f.a, f.b, f.c}, tet_of(back)});
  }
}

void Delaunay::incident_tets(VertexId v, std::vector<TetId>& out) const {
  out.clear();
  if (!in_mesh(v)) return;
  if (mark_.size() < tet_capacity()) mark_.resize(tet_capacity(), kUnmarked);
  const TetId t0 = vertex_tet_[v];
  out.push_back(t0);
  mark_[t0] = kInCavity;
  for (std::size_t i = 0; i < out.size(); ++i) {
    const TetId t = out[i];
    const VertexId* tv = vertices(t);
    for (int f = 0; f < 4; ++f) {
      if (tv[f] == v) continue;  // the facet opposite v does not contain it
      const TetId u = tet_of(neighbors(t)[f]);
      if (mark_[u] == kUnmarked) {
        mark_[u] = kInCavity;
        out.push_back(u);
      }
    }
  }
  for (TetId t : out) mark_[t] = kUnmarked;
}

void Delaunay::incident_vertices(VertexId v, std::vector<VertexId>& out) const {
  out.clear();
  std::vector<TetId>& tets = stack_;
  incident_tets(v, tets);
  for (TetId t : tets)
    for (int i = 0; i < 4; ++i) {
      const VertexId w = vertices(t)[i];
      if (w != v && w != kGhost) out.push_back(w);
    }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
}

VertexId Delaunay::nearest_vertex(const double* p, VertexId hint) const {
  const Location loc = locate(p, hint);
  if (loc.tet == kNone) return kNone;
  if (loc.vertex != kNone) return loc.vertex;
  auto dist2 = [&](VertexId w) {
    const double* q = point(w);
    const double dx = q[0] - p[0], dy = q[1] - p[1], dz = q[2] - p[2];
    return dx * dx + dy * dy + dz * dz;
  };
  VertexId best = kNone;
  double best_d = 0.0;
  for (int i = 0; i < 4; ++i) {
    const VertexId w = vertices(loc.tet)[i];
    if (w != kGhost && (best == kNone || dist2(w) < best_d)) best = w, best_d = dist2(w);
  }
  // Greedy descent on the Delaunay graph, which contains the nearest-neighbour graph.
  std::vector<VertexId> adj;
  for (bool improved = true; improved;) {
    improved = false;
    incident_vertices(best, adj);
    for (VertexId w : adj) {
      const double d = dist2(w);
      if (d < best_d) best = w, best_d = d, improved = true;
    }
  }
  return best;
}

}  // namespace snowglobe::core
