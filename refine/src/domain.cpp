#include "domain.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include <snowglobe/predicates/orient.hpp>

namespace snowglobe::refine::detail {

namespace {
int find(std::vector<int>& parent, int x) {
  while (parent[static_cast<std::size_t>(x)] != x) {
    parent[static_cast<std::size_t>(x)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
    x = parent[static_cast<std::size_t>(x)];
  }
  return x;
}
}  // namespace

void Domain::init(const core::Delaunay& mesh, double coplanar_tolerance) {
  using predicates::Sign;
  segment_facets_.clear();
  subsegments_ = PairTable{};
  near_vertices_ = 0;
  fold_sine_ = INFINITY, fold_distance_ = 0, fold_width_ = INFINITY;
  flat_folds_ = 0;
  diagonal_ = bounding_diagonal(mesh);
  // At least the coordinates' own precision (2^-kPrecisionBits of the largest magnitude,
  // 16 ulps): a small domain far from the origin has hull triangles that rounding
  // folds by more than tolerance * diagonal, and facets that far apart cannot be told
  // from rounding. Taken apart, such a fold is a segment across a face, near-flat
  // pieces on either side that Steiner points rounded by an ulp no longer tell apart:
  // tets with four vertices of one piece ended up between domain tets, left out as flat,
  // and the mesh written had cracks (a 1e-3 box at 5e5 from the origin: its boundary
  // had 21% more area than the box).
  double largest = 0;
  for (VertexId v = 0; v < mesh.vertex_capacity(); ++v)
    if (mesh.in_mesh(v))
      for (int k = 0; k < 3; ++k) largest = std::max(largest, std::fabs(mesh.point(v)[k]));
  const double precision = std::ldexp(largest, -kPrecisionBits);
  const bool raise = coplanar_tolerance > 0 && precision > coplanar_tolerance * diagonal_;
  const double limit = coplanar_tolerance > 0 ? (raise ? precision : coplanar_tolerance * diagonal_) : 0.0;
  // (The tolerance asked for, not limit / diagonal_, when not raised: the round trip can
  // land an ulp above it -- 1e-7 on a unit cube -- and read as raised.)
  tolerance_ = raise && diagonal_ > 0 ? precision / diagonal_ : coplanar_tolerance;
  std::vector<TetId> ghosts;
  std::unordered_map<TetId, int> index;
  for (TetId t = 0; t < mesh.tet_capacity(); ++t)
    if (!mesh.is_dead(t) && mesh.is_ghost(t)) {
      index[t] = static_cast<int>(ghosts.size());
      ghosts.push_back(t);
    }
  // Hull triangles sharing an edge and exactly coplanar belong to one piece.
  std::vector<int> parent(ghosts.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto apex_across = [&](TetId g, int i, VertexId& d) {
    const TetId h = core::tet_of(mesh.neighbors(g)[i]);
    const VertexId* gv = mesh.vertices(g);
    const VertexId* hv = mesh.vertices(h);
    for (int k = 0; k < 3; ++k)
      if (hv[k] != gv[(i + 1) % 3] && hv[k] != gv[(i + 2) % 3]) d = hv[k];
    return h;
  };
  for (TetId g : ghosts) {
    const VertexId* v = mesh.vertices(g);
    for (int i = 0; i < 3; ++i) {
      VertexId d = core::kNone;
      const TetId h = apex_across(g, i, d);
      if (predicates::orient3d(mesh.point(v[0]), mesh.point(v[1]), mesh.point(v[2]), mesh.point(d)) == Sign::Zero)
        parent[static_cast<std::size_t>(find(parent, index[g]))] = find(parent, index[h]);
    }
  }
  piece_plane_.clear();
  std::vector<int> piece_of(ghosts.size(), -1), root_piece(ghosts.size(), -1);
  for (std::size_t i = 0; i < ghosts.size(); ++i) {
    const int r = find(parent, static_cast<int>(i));
    if (root_piece[static_cast<std::size_t>(r)] < 0) {
      root_piece[static_cast<std::size_t>(r)] = static_cast<int>(piece_plane_.size());
      const VertexId* v = mesh.vertices(ghosts[i]);
      Plane plane;
      for (int k = 0; k < 3; ++k) {
        const double* p = mesh.point(v[k]);
        plane[static_cast<std::size_t>(k)] = {p[0], p[1], p[2]};
      }
      piece_plane_.push_back(plane);
    }
    piece_of[i] = root_piece[static_cast<std::size_t>(r)];
  }
  group_pieces(mesh, ghosts, index, piece_of, limit);
  std::vector<int> facet_of(ghosts.size());
  for (std::size_t i = 0; i < ghosts.size(); ++i) facet_of[i] = piece_facet_[static_cast<std::size_t>(piece_of[i])];
  features_.assign(mesh.vertex_capacity(), Feature{});
  input_facets_.assign(mesh.vertex_capacity(), {});
  input_pieces_.assign(mesh.vertex_capacity(), {});
  auto add_once = [](std::vector<int>& list, int x) {
    if (std::find(list.begin(), list.end(), x) == list.end()) list.push_back(x);
  };
  for (std::size_t i = 0; i < ghosts.size(); ++i) {
    const VertexId* v = mesh.vertices(ghosts[i]);
    for (int k = 0; k < 3; ++k) {
      features_[v[k]] = {Feature::Input, 0};
      add_once(input_facets_[v[k]], facet_of[i]);
      add_once(input_pieces_[v[k]], piece_of[i]);
    }
  }
  if (limit > 0) attach_near_vertices(mesh, limit);
  // Hull edges between two facets are the input segments (with the vertices that
  // attach_near_vertices put on them).
  std::vector<VertexId> on_edge;
  for (std::size_t i = 0; i < ghosts.size(); ++i) {
    const TetId g = ghosts[i];
    const VertexId* v = mesh.vertices(g);
    for (int k = 0; k < 3; ++k) {
      const TetId h = core::tet_of(mesh.neighbors(g)[k]);
      const auto j = static_cast<std::size_t>(index[h]);
      if (facet_of[j] == facet_of[i] || h < g) continue;
      const VertexId a = v[(k + 1) % 3], b = v[(k + 2) % 3];
      const auto seg = static_cast<std::uint32_t>(segment_facets_.size());
      segment_facets_.push_back({facet_of[i], facet_of[j]});
      segment_ends_.push_back({a, b});
      if (limit > 0) vertices_along(mesh, a, b, facet_of[i], facet_of[j], limit, on_edge);
      VertexId from = a;
      for (VertexId w : on_edge) subsegments_.set(key(from, w), seg), from = w;
      subsegments_.set(key(from, b), seg);
    }
  }
  note_folds(mesh, ghosts, facet_of);
  protect_acute_vertices(mesh);
  protect_sharp_segments(mesh);
  walk_ = piece_plane_.size() > kWalkFacets;
  input_ = walk_ ? mesh : core::Delaunay{};
  walk_hint_ = core::kNone;
  input_near_.clear();
  if (walk_) {
    input_near_.resize(mesh.vertex_capacity(), core::kNone);
    for (VertexId v = 0; v < input_near_.size(); ++v)
      if (mesh.in_mesh(v)) input_near_[v] = v;
  }
}

namespace {
using Centre = std::array<double, 3>;
double dist2(const double* p, const double* q) {
  const double dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
  return dx * dx + dy * dy + dz * dz;
}
// An implicit k-d tree over items[lo, hi): the median by coordinate depth % 3 at the
// middle, the halves on either side.
template <class T>
void build_kd(std::vector<T>& items, std::size_t lo, std::size_t hi, int depth) {
  if (hi - lo <= 1) return;
  const std::size_t mid = lo + (hi - lo) / 2;
  const auto axis = static_cast<std::size_t>(depth % 3);
  std::nth_element(items.begin() + static_cast<std::ptrdiff_t>(lo), items.begin() + static_cast<std::ptrdiff_t>(mid),
                   items.begin() + static_cast<std::ptrdiff_t>(hi), [&](const T& a, const T& b) { return a.c[axis] < b.c[axis]; });
  build_kd(items, lo, mid, depth + 1);
  build_kd(items, mid + 1, hi, depth + 1);
}
// Whether a ball of items[lo, hi) (centre c, radius r, at most reach) holds x strictly
// (by a relative 1e-9 of its radius).
template <class T>
bool any_ball_kd(const std::vector<T>& items, std::size_t lo, std::size_t hi, int depth, const double* x, double reach) {
  if (lo >= hi) return false;
  const std::size_t mid = lo + (hi - lo) / 2;
  const double r = items[mid].r * (1 - 1e-9);
  if (dist2(x, items[mid].c.data()) < r * r) return true;
  const auto axis = static_cast<std::size_t>(depth % 3);
  // (Centres left of mid are at most its coordinate, those right of it at least.)
  const double diff = x[axis] - items[mid].c[axis];
  if (diff < reach && any_ball_kd(items, lo, mid, depth + 1, x, reach)) return true;
  return diff > -reach && any_ball_kd(items, mid + 1, hi, depth + 1, x, reach);
}
}  // namespace

void Domain::group_pieces(const core::Delaunay& mesh, const std::vector<TetId>& ghosts,
                          const std::unordered_map<TetId, int>& index, const std::vector<int>& piece_of,
                          double limit) {
  const std::size_t np = piece_plane_.size();
  piece_facet_.assign(np, -1);
  facet_plane_.clear();
  // Pieces adjacent across hull edges, and each piece's vertices.
  std::vector<std::vector<int>> next(np);
  std::vector<std::vector<VertexId>> corners(np);
  std::vector<double> area(np, 0.0);
  for (std::size_t i = 0; i < ghosts.size(); ++i) {
    const auto p = static_cast<std::size_t>(piece_of[i]);
    const VertexId* v = mesh.vertices(ghosts[i]);
    {
      const double *a = mesh.point(v[0]), *b = mesh.point(v[1]), *c = mesh.point(v[2]);
      const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
      area[p] += std::hypot(u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]);
    }
    for (int k = 0; k < 3; ++k) {
      corners[p].push_back(v[k]);
      const int q = piece_of[static_cast<std::size_t>(index.at(core::tet_of(mesh.neighbors(ghosts[i])[k])))];
      if (q != piece_of[i]) next[p].push_back(q);
    }
  }
  for (auto& c : corners) {
    std::sort(c.begin(), c.end());
    c.erase(std::unique(c.begin(), c.end()), c.end());
  }
  for (auto& n : next) {
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
  }
  // Larger pieces seed facets first: a sliver of nearly collinear points along an edge
  // has no plane to speak of, and as a seed it would stay a facet of its own; a face's
  // large piece takes it in.
  std::vector<std::size_t> order(np);
  std::iota(order.begin(), order.end(), std::size_t{0});
  if (limit > 0) std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return area[x] > area[y]; });
  std::vector<int> todo;
  for (std::size_t seed : order) {
    if (piece_facet_[seed] >= 0) continue;
    const int f = static_cast<int>(facet_plane_.size());
    const Plane& pl = piece_plane_[seed];
    facet_plane_.push_back(pl);
    piece_facet_[seed] = f;
    if (!(limit > 0)) continue;
    const UnitPlane plane(pl);
    auto near_plane = [&](std::size_t q) {
      for (VertexId v : corners[q])
        if (plane.distance(mesh.point(v)) > limit) return false;
      return true;
    };
    todo.assign(1, static_cast<int>(seed));
    while (!todo.empty()) {
      const auto p = static_cast<std::size_t>(todo.back());
      todo.pop_back();
      for (int q : next[p]) {
        const auto uq = static_cast<std::size_t>(q);
        if (piece_facet_[uq] >= 0 || !near_plane(uq)) continue;
        piece_facet_[uq] = f;
        todo.push_back(q);
      }
    }
  }
  facet_pieces_.assign(facet_plane_.size(), {});
  facet_units_.assign(facet_plane_.size(), {});
  std::vector<std::size_t> count(facet_plane_.size(), 0);
  for (std::size_t p = 0; p < np; ++p) ++count[static_cast<std::size_t>(piece_facet_[p])];
  for (std::size_t p = 0; p < np; ++p) {
    const auto f = static_cast<std::size_t>(piece_facet_[p]);
    if (count[f] < 2) continue;
    facet_pieces_[f].push_back(static_cast<int>(p));
    facet_units_[f].emplace_back(piece_plane_[p]);
  }
}

double Domain::bounding_diagonal(const core::Delaunay& mesh) {
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (VertexId v = 0; v < mesh.vertex_capacity(); ++v) {
    if (!mesh.in_mesh(v)) continue;
    const double* x = mesh.point(v);
    for (int c = 0; c < 3; ++c) lo[c] = std::min(lo[c], x[c]), hi[c] = std::max(hi[c], x[c]);
  }
  return lo[0] <= hi[0] ? std::sqrt(dist2(lo, hi)) : 0.0;
}

void Domain::attach_near_vertices(const core::Delaunay& mesh, double limit) {
  std::vector<UnitPlane> planes;
  for (const Plane& p : facet_plane_) planes.emplace_back(p);
  auto near_plane = [&](const double* x, int f) { return planes[static_cast<std::size_t>(f)].distance(x) <= limit; };
  // A vertex within the tolerance of a facet is a Delaunay neighbour of a vertex on the
  // facet (nothing lies between it and the facet): the candidates are the facets of its
  // neighbours, in rounds until none is added (a point in the middle of a face's grid
  // may have only such points around it). Each round decides from the lists of the one
  // before: the result does not depend on the vertex order.
  std::vector<std::vector<int>> extra(input_facets_.size());
  std::vector<std::uint8_t> joined(input_facets_.size(), 0);
  std::vector<VertexId> nbrs;
  for (bool changed = true; changed;) {
    changed = false;
    for (VertexId v = 0; v < input_facets_.size(); ++v) {
      if (!mesh.in_mesh(v)) continue;
      mesh.incident_vertices(v, nbrs);
      const double* x = mesh.point(v);
      const auto& own = input_facets_[v];
      for (VertexId w : nbrs) {
        if (w == core::kGhost || w >= input_facets_.size()) continue;
        for (int f : input_facets_[w]) {
          if (std::find(own.begin(), own.end(), f) != own.end() || std::find(extra[v].begin(), extra[v].end(), f) != extra[v].end())
            continue;
          if (near_plane(x, f)) extra[v].push_back(f);
        }
      }
    }
    for (VertexId v = 0; v < extra.size(); ++v) {
      if (extra[v].empty()) continue;
      auto& own = input_facets_[v];
      own.insert(own.end(), extra[v].begin(), extra[v].end());
      extra[v].clear();
      changed = true;
      if (!joined[v]) joined[v] = 1, ++near_vertices_;
      // An interior point a rounding error from the boundary is on it, as hull vertices
      // are; left inside, it would be a feature of that size.
      features_[v] = {Feature::Input, 0};
    }
  }
}

void Domain::vertices_along(const core::Delaunay& mesh, VertexId a, VertexId b, int f, int g, double limit,
                            std::vector<VertexId>& out) const {
  out.clear();
  // Candidates: vertices on both facets next to a or b in the mesh, and, from those found,
  // their neighbours (a chain of such points along the edge).
  const double *pa = mesh.point(a), *pb = mesh.point(b);
  const double e[3] = {pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]};
  const double ee = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
  std::vector<std::pair<double, VertexId>> found;
  std::vector<VertexId> todo{a, b}, nbrs;
  std::vector<VertexId> seen{a, b};
  auto on_both = [&](VertexId v) {
    if (v >= input_facets_.size()) return false;
    const auto& fs = input_facets_[v];
    return std::find(fs.begin(), fs.end(), f) != fs.end() && std::find(fs.begin(), fs.end(), g) != fs.end();
  };
  while (!todo.empty()) {
    const VertexId u = todo.back();
    todo.pop_back();
    mesh.incident_vertices(u, nbrs);
    for (VertexId w : nbrs) {
      // (On both facets first: that excludes nearly every neighbour, and keeps `seen` short.)
      if (w == core::kGhost || !on_both(w) || std::find(seen.begin(), seen.end(), w) != seen.end()) continue;
      seen.push_back(w);
      const double* x = mesh.point(w);
      const double r[3] = {x[0] - pa[0], x[1] - pa[1], x[2] - pa[2]};
      const double t = (r[0] * e[0] + r[1] * e[1] + r[2] * e[2]) / ee;
      if (!(t > 0 && t < 1)) continue;
      const double off[3] = {r[0] - t * e[0], r[1] - t * e[1], r[2] - t * e[2]};
      if (off[0] * off[0] + off[1] * off[1] + off[2] * off[2] > limit * limit) continue;
      found.push_back({t, w});
      todo.push_back(w);
    }
  }
  std::sort(found.begin(), found.end());
  for (const auto& [t, w] : found) out.push_back(w);
}

void Domain::note_folds(const core::Delaunay& mesh, const std::vector<TetId>& ghosts, const std::vector<int>& facet_of) {
  // The angle between two facets is read off their vector areas (their hull triangles'
  // cross products summed; the hull turns them all outwards), which their large
  // triangles decide. A hull triangle's own plane can be a rounding error's: a sliver of
  // nearly collinear points along a box's edge, taken in by the top face, lay nearly in
  // the side face's plane, and the two faces were said to meet 4e-5 degrees from flat.
  const std::size_t nf = facet_plane_.size();
  std::vector<std::array<double, 3>> area(nf, {0.0, 0.0, 0.0});
  for (std::size_t i = 0; i < ghosts.size(); ++i) {
    const VertexId* v = mesh.vertices(ghosts[i]);
    const double *a = mesh.point(v[0]), *b = mesh.point(v[1]), *c = mesh.point(v[2]);
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    auto& n = area[static_cast<std::size_t>(facet_of[i])];
    n[0] += u[1] * w[2] - u[2] * w[1], n[1] += u[2] * w[0] - u[0] * w[2], n[2] += u[0] * w[1] - u[1] * w[0];
  }
  std::vector<std::array<int, 2>> pairs = segment_facets_;
  for (auto& p : pairs)
    if (p[0] > p[1]) std::swap(p[0], p[1]);
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  std::vector<std::vector<VertexId>> on_facet(nf);  // input vertices by facet
  for (VertexId v = 0; v < input_facets_.size(); ++v)
    for (int f : input_facets_[v]) on_facet[static_cast<std::size_t>(f)].push_back(v);
  // Facets grow from seed pieces in the order of their numbers (group_pieces), taking in
  // a piece when its corners all lie within the tolerance of the seed's plane: the
  // earlier facet takes in the later one's pieces once they all lie that near its plane.
  // (The apex across the fold can be far nearer that plane than the facet's far corners
  // are: a jittered grid's facets met 3e-10 degrees from flat, and a tolerance 1e5 times
  // the apex's distance left them apart.)
  auto merge_distance = [&](int f, int g) {
    const UnitPlane plane(facet_plane_[static_cast<std::size_t>(std::min(f, g))]);
    double far = 0;
    for (VertexId v : on_facet[static_cast<std::size_t>(std::max(f, g))]) far = std::max(far, plane.distance(mesh.point(v)));
    return far;
  };
  // The hull's width across a facet's plane: the farthest hull vertex from it (the hull
  // lies on one side). Asked of a few facets only: a surface sample's hull has thousands.
  std::vector<int> widths_of;
  auto width_across = [&](int f) {
    const UnitPlane plane(facet_plane_[static_cast<std::size_t>(f)]);
    double far = 0;
    for (VertexId v = 0; v < input_facets_.size(); ++v)
      if (!input_facets_[v].empty()) far = std::max(far, plane.distance(mesh.point(v)));
    return far;
  };
  for (const auto& [f, g] : pairs) {
    const auto& m = area[static_cast<std::size_t>(f)];
    const auto& n = area[static_cast<std::size_t>(g)];
    const double c[3] = {m[1] * n[2] - m[2] * n[1], m[2] * n[0] - m[0] * n[2], m[0] * n[1] - m[1] * n[0]};
    const double lengths = std::hypot(m[0], m[1], m[2]) * std::hypot(n[0], n[1], n[2]);
    if (!(lengths > 0)) continue;
    // Normals turned apart (a knife edge, nearly 0 degrees inside the hull) are as far from flat as can be.
    const bool apart = m[0] * n[0] + m[1] * n[1] + m[2] * n[2] < 0;
    const double sine = apart ? 1.0 : std::hypot(c[0], c[1], c[2]) / lengths;
    fold_sine_ = std::min(fold_sine_, sine);
    if (!(sine < kFlatFoldSine)) continue;
    ++flat_folds_;
    fold_distance_ = std::max(fold_distance_, merge_distance(f, g));
    if (widths_of.size() < kFoldWidths && std::find(widths_of.begin(), widths_of.end(), f) == widths_of.end()) {
      widths_of.push_back(f);
      fold_width_ = std::min(fold_width_, width_across(f));
    }
  }
}

void Domain::protect_acute_vertices(const core::Delaunay& mesh) {
  // The input segments out of each vertex, as unit directions.
  std::unordered_map<VertexId, std::vector<Centre>> out;
  subsegments_.for_each([&](std::uint64_t k, std::uint32_t) {
    const auto a = static_cast<VertexId>(k >> 32), b = static_cast<VertexId>(k & 0xFFFFFFFFu);
    const double *pa = mesh.point(a), *pb = mesh.point(b);
    const double len = std::sqrt(dist2(pa, pb));
    const Centre u = {(pb[0] - pa[0]) / len, (pb[1] - pa[1]) / len, (pb[2] - pa[2]) / len};
    out[a].push_back(u);
    out[b].push_back({-u[0], -u[1], -u[2]});
  });
  protect_radius_.assign(mesh.vertex_capacity(), 0.0);
  protected_.clear();
  std::vector<VertexId> near;
  for (const auto& [v, dirs] : out) {
    // (A right angle, rounded, must not count: cos > 1e-9, below 90 - 6e-8 degrees.)
    bool acute = false;
    for (std::size_t i = 0; i < dirs.size() && !acute; ++i)
      for (std::size_t j = 0; j < i && !acute; ++j)
        acute = dirs[i][0] * dirs[j][0] + dirs[i][1] * dirs[j][1] + dirs[i][2] * dirs[j][2] > 1e-9;
    if (!acute) continue;
    // The nearest other vertex is a Delaunay neighbour (every vertex is an input vertex yet).
    mesh.incident_vertices(v, near);
    double nn = INFINITY;
    for (VertexId w : near) nn = std::min(nn, std::sqrt(dist2(mesh.point(v), mesh.point(w))));
    if (!(nn < INFINITY)) continue;
    const double r = std::ldexp(1.0, std::ilogb(0.4 * nn));  // the largest power of two <= 0.4 nn
    protect_radius_[v] = r;
    const double* p = mesh.point(v);
    protected_.push_back({{p[0], p[1], p[2]}, r});
  }
  num_acute_ = protected_.size();
}

void Domain::protect_sharp_segments(const core::Delaunay& mesh) {
  sharp_.assign(segment_facets_.size(), 0);
  num_sharp_ = 0;
  chain_.assign(segment_facets_.size(), {});
  // Each segment's vertices (its ends and the input vertices put on it), from the
  // subsegments.
  std::vector<std::vector<VertexId>> along(segment_facets_.size());
  subsegments_.for_each([&](std::uint64_t k, std::uint32_t s) {
    along[s].push_back(static_cast<VertexId>(k >> 32));
    along[s].push_back(static_cast<VertexId>(k & 0xFFFFFFFFu));
  });
  std::vector<VertexId> nbrs;
  std::vector<const double*> near;
  for (std::size_t s = 0; s < segment_facets_.size(); ++s) {
    // Facet planes are oriented with the domain on their negative side (outward normals):
    // an interior dihedral angle under 60 degrees is a dot product under -1/2.
    const UnitPlane f(facet_plane_[static_cast<std::size_t>(segment_facets_[s][0])]);
    const UnitPlane g(facet_plane_[static_cast<std::size_t>(segment_facets_[s][1])]);
    if (!(f.n[0] * g.n[0] + f.n[1] * g.n[1] + f.n[2] * g.n[2] < -0.5)) continue;
    sharp_[s] = 1;
    ++num_sharp_;
    std::vector<VertexId>& on = along[s];
    std::sort(on.begin(), on.end());
    on.erase(std::unique(on.begin(), on.end()), on.end());
    near.clear();
    for (VertexId v : on) {
      mesh.incident_vertices(v, nbrs);
      for (VertexId w : nbrs)
        if (w != core::kGhost && !std::binary_search(on.begin(), on.end(), w)) near.push_back(mesh.point(w));
    }
    const double *pa = mesh.point(segment_ends_[s][0]), *pb = mesh.point(segment_ends_[s][1]);
    const double len = std::sqrt(dist2(pa, pb));
    // Centres from a to b, each ball sized by its centre's nearest vertex off the segment
    // and the next centre at most its radius on (at most 4,096 a segment: a vertex nearly
    // on a long segment then lies inside a ball, and only refusals are lost next to it).
    // (A tenth of the distance: domain.hpp.)
    const double least = std::ldexp(len, -12);
    SharpChain chain{{pa[0], pa[1], pa[2]}, {pb[0], pb[1], pb[2]}, {}};
    for (double t = 0; t < len;) {
      Centre c;
      for (int k = 0; k < 3; ++k) c[static_cast<std::size_t>(k)] = pa[k] + (t / len) * (pb[k] - pa[k]);
      double nn = len;
      for (const double* q : near) nn = std::min(nn, std::sqrt(dist2(c.data(), q)));
      const double r = std::max(std::ldexp(1.0, std::ilogb(0.1 * nn)), least);
      protected_.push_back({c, r});
      if (t > 0 && len - t >= 0.5 * r) chain.centres.push_back({t / len, c});  // (not a's centre, nor one next to b)
      t += r;
    }
    protected_.push_back({{pb[0], pb[1], pb[2]}, protected_.back().r});
    // (Its pieces are split at the centres if its only vertices are its ends.)
    if (on.size() == 2) chain_[s] = std::move(chain);
  }
  // (The segments' and the map's orders are not deterministic, the tree is: sort first.)
  std::sort(protected_.begin(), protected_.end(), [](const Protected& a, const Protected& b) { return a.c < b.c || (a.c == b.c && a.r < b.r); });
  build_kd(protected_, 0, protected_.size(), 0);
  max_protect_radius_ = 0;
  for (const Protected& b : protected_) max_protect_radius_ = std::max(max_protect_radius_, b.r);
}

bool Domain::in_protected_ball(const double* x) const {
  if (protected_.empty()) return false;
  // A ball holding x has its centre within the largest radius: the search looks no
  // farther. (Searching from infinity for the many points far from every acute vertex,
  // refining the hull of couplingdown.off, these queries took 92M instructions instead
  // of 29M.)
  return any_ball_kd(protected_, 0, protected_.size(), 0, x, max_protect_radius_);
}

bool Domain::split_point(int s, VertexId a, VertexId b, const double* pa, const double* pb, std::array<double, 3>& out) const {
  if (sharp_segment(s)) {
    // The centre strictly inside ab nearest its midpoint, by fractions along the segment
    // (a piece's ends are the segment's or earlier centres, within rounding).
    const SharpChain& chain = chain_[static_cast<std::size_t>(s)];
    const double d[3] = {chain.b[0] - chain.a[0], chain.b[1] - chain.a[1], chain.b[2] - chain.a[2]};
    const double dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    auto fraction = [&](const double* p) {
      return ((p[0] - chain.a[0]) * d[0] + (p[1] - chain.a[1]) * d[1] + (p[2] - chain.a[2]) * d[2]) / dd;
    };
    double lo = fraction(pa), hi = fraction(pb);
    if (lo > hi) std::swap(lo, hi);
    const double mid = 0.5 * (lo + hi), slack = 1e-9;
    double best = INFINITY;
    for (const auto& [t, c] : chain.centres)
      if (t > lo + slack && t < hi - slack && std::fabs(t - mid) < best) best = std::fabs(t - mid), out = c;
    return best < INFINITY;
  }
  const double ra = protect_radius(a), rb = protect_radius(b);
  if ((ra > 0) == (rb > 0)) {
    // Neither end protected, or both (an input segment: its midpoint is outside both
    // balls, each at most 0.4 of its length).
    for (int k = 0; k < 3; ++k) out[static_cast<std::size_t>(k)] = pa[k] + 0.5 * (pb[k] - pa[k]);
    return true;
  }
  const double* v = ra > 0 ? pa : pb;
  const double* w = ra > 0 ? pb : pa;
  const double r = ra > 0 ? ra : rb;
  const double len = std::sqrt(dist2(v, w));
  if (len <= r * (1 + 1e-9)) return false;  // the piece inside the ball
  // The shell nearest the midpoint (within [len / sqrt 8, len / sqrt 2]), never inside
  // the ball: powers of two in absolute units, so pieces out of v meet on common shells.
  const double d = std::max(r, std::ldexp(1.0, static_cast<int>(std::lround(std::log2(0.5 * len)))));
  const double t = d / len;
  for (int k = 0; k < 3; ++k) out[static_cast<std::size_t>(k)] = v[k] + t * (w[k] - v[k]);
  return true;
}

void Domain::add_vertex(VertexId v, Feature f, VertexId near) {
  if (features_.size() <= v) features_.resize(std::size_t{v} + 1);
  features_[v] = f;
  if (walk_) {
    if (input_near_.size() <= v) input_near_.resize(std::size_t{v} + 1, core::kNone);
    input_near_[v] = near < input_near_.size() ? input_near_[near] : core::kNone;
  }
}

bool Domain::on_facet(VertexId v, int facet) const {
  const Feature f = feature(v);
  switch (f.kind) {
    case Feature::Interior: return false;
    case Feature::Input: {
      const auto& fs = input_facets_[v];
      return std::find(fs.begin(), fs.end(), facet) != fs.end();
    }
    case Feature::Segment: {
      const auto& fs = segment_facets_[f.id];
      return fs[0] == facet || fs[1] == facet;
    }
    case Feature::Facet: return static_cast<int>(f.id) == facet;
  }
  return false;
}

int Domain::common_facet(const VertexId* v, int n) const {
  const Feature f = feature(v[0]);
  int candidates[2];
  const int* begin = candidates;
  const int* end = candidates;
  switch (f.kind) {
    case Feature::Interior: return -1;
    case Feature::Input:
      begin = input_facets_[v[0]].data();
      end = begin + input_facets_[v[0]].size();
      break;
    case Feature::Segment:
      candidates[0] = segment_facets_[f.id][0], candidates[1] = segment_facets_[f.id][1];
      end = candidates + 2;
      break;
    case Feature::Facet:
      candidates[0] = static_cast<int>(f.id);
      end = candidates + 1;
      break;
  }
  for (const int* c = begin; c != end; ++c) {
    bool all = true;
    for (int i = 1; i < n && all; ++i) all = on_facet(v[i], *c);
    if (all) return *c;
  }
  return -1;
}

bool Domain::strictly_inside(const double* x, VertexId near) const {
  using predicates::Sign;
  if (walk_) {
    const core::Location loc = input_.locate(x, walk_start(near));
    if (loc.tet != core::kNone) {
      if (loc.outside) return false;  // strictly beyond a hull triangle
      // x is in the closure of this tet of the input's triangulation, so inside the
      // closed hull; it is on the hull's boundary only on a face, edge or vertex of the
      // tet there, which lies in a piece through one of the tet's vertices.
      const VertexId* v = input_.vertices(loc.tet);
      walk_hint_ = v[0];
      for (int i = 0; i < 4; ++i)
        for (int f : input_pieces_[v[i]]) {
          const auto& p = piece_plane_[static_cast<std::size_t>(f)];
          if (predicates::orient3d(p[0].data(), p[1].data(), p[2].data(), x) != Sign::Negative) return false;
        }
      return true;
    }
  }
  for (const auto& p : piece_plane_)
    if (predicates::orient3d(p[0].data(), p[1].data(), p[2].data(), x) != Sign::Negative) return false;
  return true;
}

bool Domain::inside_or_on(const double* x, int skip, VertexId near) const {
  if (walk_) {
    const core::Location loc = input_.locate(x, walk_start(near));
    if (loc.tet != core::kNone) {
      const VertexId* v = input_.vertices(loc.tet);
      walk_hint_ = v[0];
      if (!loc.outside) return true;  // in the closed hull: beyond no facet plane
      // Strictly beyond this hull triangle's facet: the answer unless that is `skip`
      // (a point on skip rounded outwards), where the other facets decide. (Its facet is
      // its piece's: the one piece through its three vertices. Their facet lists may
      // hold more, the facets they are within the tolerance of.)
      if (piece_facet_of(v) != skip) return false;
    }
  }
  return all_below(x, skip);
}

const std::array<std::array<double, 3>, 3>& Domain::surface_plane(int f, const double* x) const {
  const auto uf = static_cast<std::size_t>(f);
  if (facet_pieces_[uf].empty()) return facet_plane_[uf];
  const std::vector<UnitPlane>& units = facet_units_[uf];
  // Over f every piece's plane is within the tolerance of the seed's (its corners are);
  // beyond f's edges a tilted piece's (a sliver of nearly collinear points along an edge)
  // rises away, and is not the surface there: only planes within twice the tolerance of
  // the seed's at x count, and the seed's always does.
  const double seed = UnitPlane(facet_plane_[uf]).height(x);
  const double band = 2 * tolerance_ * diagonal_;
  const Plane* best = &facet_plane_[uf];
  double top = seed;
  for (std::size_t i = 0; i < units.size(); ++i) {
    const double h = units[i].height(x);
    if (h > top && h - seed <= band) top = h, best = &piece_plane_[static_cast<std::size_t>(facet_pieces_[uf][i])];
  }
  return *best;
}

int Domain::piece_facet_of(const VertexId* v) const {
  for (int p : input_pieces_[v[0]]) {
    const auto& p1 = input_pieces_[v[1]];
    const auto& p2 = input_pieces_[v[2]];
    if (std::find(p1.begin(), p1.end(), p) != p1.end() && std::find(p2.begin(), p2.end(), p) != p2.end())
      return piece_facet_[static_cast<std::size_t>(p)];
  }
  return -1;
}

bool Domain::all_below(const double* x, int skip) const {
  for (std::size_t f = 0; f < piece_plane_.size(); ++f) {
    if (piece_facet_[f] == skip) continue;
    const auto& p = piece_plane_[f];
    if (predicates::orient3d(p[0].data(), p[1].data(), p[2].data(), x) == predicates::Sign::Positive) return false;
  }
  return true;
}

void Domain::split_subsegment(VertexId a, VertexId b, VertexId m, int s) {
  subsegments_.erase(key(a, b));
  subsegments_.set(key(a, m), static_cast<std::uint32_t>(s));
  subsegments_.set(key(m, b), static_cast<std::uint32_t>(s));
}

}  // namespace snowglobe::refine::detail
