// Vertex removal (Devillers–Teillaud): the star of v is replaced by the part of the
// Delaunay triangulation of its link vertices that lies inside the hole. The link
// triangulation is built with the link vertices numbered in the order of their ids, so
// the symbolic perturbation (which depends only on that order) decides every
// degenerate case exactly as it would in the full triangulation. Everything is checked
// on the side triangulation before the mesh is touched.
#include <snowglobe/core/delaunay.hpp>

#include <snowglobe/predicates/orient.hpp>

#include <algorithm>
#include <array>
#include <string>

namespace snowglobe::core {

namespace {
using Triple = std::array<VertexId, 3>;
namespace sp = snowglobe::predicates;

// (x, y, z) is (a, b, c) up to an even permutation: the same oriented triangle.
bool same_orientation(const Triple& xyz, const Triple& abc) {
  for (int r = 0; r < 3; ++r)
    if (xyz[0] == abc[r] && xyz[1] == abc[(r + 1) % 3] && xyz[2] == abc[(r + 2) % 3]) return true;
  return false;
}
}  // namespace

bool Delaunay::link_is_planar(const std::vector<VertexId>& link) const {
  // A link always holds three non-collinear vertices (a finite tet of the star has one
  // facet on the link); the link is planar when every vertex lies on their plane.
  const double* a = point(link[0]);
  const double* b = point(link[1]);  // link vertices are distinct points
  std::size_t k = 2;
  while (k < link.size() && sp::collinear(a, b, point(link[k]))) ++k;
  if (k >= link.size()) return true;
  for (VertexId w : link)
    if (sp::orient3d(a, b, point(link[k]), point(w)) != sp::Sign::Zero) return false;
  return true;
}

// A hull vertex whose link is planar: the hole has no volume, so the star's finite
// link facets become hull facets, each covered by a new ghost tet on v's side.
void Delaunay::remove_with_planar_link(VertexId v, const std::vector<TetId>& ball,
                                       const std::vector<LinkFacet>& link_facets) {
  auto error = [&](const std::string& why) {
    return RemovalError("cannot remove vertex " + std::to_string(v) + ": " + why);
  };
  std::vector<const LinkFacet*> finite;
  for (const LinkFacet& lf : link_facets) {
    if (std::find(lf.abc.begin(), lf.abc.end(), kGhost) != lf.abc.end()) continue;
    if (is_ghost(tet_of(lf.outer)))
      throw error("the remaining points would all be coplanar (a 3D triangulation needs four affinely independent points)");
    finite.push_back(&lf);
  }
  // Plan the adjacency around the new ghost tets before touching the mesh: every edge
  // of the planar link is met by exactly two half-facets through the ghost.
  struct EdgeUse {
    std::uint64_t key;
    std::uint32_t who;  // new ghost (index into finite) * 4 + facet, or kNone for outer
    HalfFacet outer;
  };
  auto key_of = [](VertexId x, VertexId y) {
    return x < y ? (std::uint64_t{x} << 32) | y : (std::uint64_t{y} << 32) | x;
  };
  std::vector<EdgeUse> uses;
  for (std::uint32_t i = 0; i < finite.size(); ++i) {
    const Triple& abc = finite[i]->abc;  // the new ghost tet is (a, b, c, ghost)
    for (int g = 0; g < 3; ++g) uses.push_back({key_of(abc[(g + 1) % 3], abc[(g + 2) % 3]), 4 * i + g, kNone});
  }
  for (const LinkFacet& lf : link_facets) {
    const auto it = std::find(lf.abc.begin(), lf.abc.end(), kGhost);
    if (it == lf.abc.end()) continue;
    const auto g = it - lf.abc.begin();
    uses.push_back({key_of(lf.abc[(g + 1) % 3], lf.abc[(g + 2) % 3]), kNone, lf.outer});
  }
  std::sort(uses.begin(), uses.end(), [](const EdgeUse& a, const EdgeUse& b) { return a.key < b.key; });
  for (std::size_t i = 0; i < uses.size(); i += 2)
    if (i + 1 >= uses.size() || uses[i].key != uses[i + 1].key || (i + 2 < uses.size() && uses[i + 2].key == uses[i].key))
      throw error("the planar link is not a closed disk (internal inconsistency; the triangulation is unchanged)");

  std::vector<TetId> slot(finite.size());
  std::size_t reuse = 0;
  for (auto& t : slot) t = reuse < ball.size() ? ball[reuse++] : new_tet();
  std::size_t removed_ghosts = 0;
  for (TetId t : ball) removed_ghosts += is_ghost(t);
  for (std::size_t i = reuse; i < ball.size(); ++i) free_tet(ball[i]);
  if (mark_.size() < tet_capacity()) mark_.resize(tet_capacity(), kUnmarked);
  for (std::size_t i = 0; i < finite.size(); ++i) {
    VertexId* tv = vertices_mut(slot[i]);
    for (int k = 0; k < 3; ++k) tv[k] = finite[i]->abc[k];
    tv[3] = kGhost;
    link(half_facet(slot[i], 3), finite[i]->outer);
    for (int k = 0; k < 3; ++k) vertex_tet_[tv[k]] = slot[i];
  }
  auto half_of = [&](const EdgeUse& u) { return u.who == kNone ? u.outer : half_facet(slot[u.who / 4], static_cast<int>(u.who % 4)); };
  for (std::size_t i = 0; i < uses.size(); i += 2) link(half_of(uses[i]), half_of(uses[i + 1]));
  vertex_tet_[v] = kNone;
  num_ghost_ = num_ghost_ + finite.size() - removed_ghosts;
  --num_vertices_;
  ++stats_.removals;
  last_tet_ = tet_of(finite.front()->outer);
}

void Delaunay::remove(VertexId v) {
  touch_topology();
  if (dimension_ < 3 || !in_mesh(v))
    throw RemovalError("cannot remove vertex " + std::to_string(v) + ": it is not in the triangulation");

  // The star of v and its link (each link facet oriented as seen from v's side).
  std::vector<TetId> ball;
  incident_tets(v, ball);
  std::vector<LinkFacet> link_facets;
  std::vector<VertexId> link_vertices;
  for (TetId t : ball) {
    const VertexId* tv = vertices(t);
    int i = 0;
    while (tv[i] != v) ++i;
    const Triple abc{tv[kFacetVertex[i][0]], tv[kFacetVertex[i][1]], tv[kFacetVertex[i][2]]};
    link_facets.push_back({abc, neighbors(t)[i]});
    for (VertexId w : abc)
      if (w != kGhost) link_vertices.push_back(w);
  }
  std::sort(link_vertices.begin(), link_vertices.end());
  link_vertices.erase(std::unique(link_vertices.begin(), link_vertices.end()), link_vertices.end());

  if (link_is_planar(link_vertices)) {
    remove_with_planar_link(v, ball, link_facets);
    debug_check("remove");
    return;
  }

  // The link's own Delaunay triangulation; local id i is link_vertices[i], increasing.
  std::vector<double> xyz;
  xyz.reserve(3 * link_vertices.size());
  for (VertexId w : link_vertices) xyz.insert(xyz.end(), point(w), point(w) + 3);
  Delaunay side;
  try {
    side.insert_range(xyz);
  } catch (const DegenerateInputError& e) {
    throw RemovalError("cannot remove vertex " + std::to_string(v) + ": " + e.what());
  }
  auto to_local = [&](VertexId w) -> VertexId {
    if (w == kGhost) return kGhost;
    return static_cast<VertexId>(std::lower_bound(link_vertices.begin(), link_vertices.end(), w) -
                                 link_vertices.begin());
  };
  auto to_global = [&](VertexId w) { return w == kGhost ? kGhost : link_vertices[w]; };

  // Each link facet is a facet of the side triangulation; the side tet that sees it with
  // the same orientation lies on v's side, inside the hole. Search the tets around the
  // facet's first vertex.
  std::vector<HalfFacet> outer_of(4 * side.tet_capacity(), kNone);
  std::vector<TetId> hole, around;
  std::vector<std::uint8_t> in_hole(side.tet_capacity(), 0);
  auto fail = [&](const std::string& why) {
    return RemovalError("cannot remove vertex " + std::to_string(v) + ": " + why +
                        " (internal inconsistency; the triangulation is unchanged)");
  };
  for (const LinkFacet& lf : link_facets) {
    const Triple local{to_local(lf.abc[0]), to_local(lf.abc[1]), to_local(lf.abc[2])};
    // A finite vertex to search around (a link facet has at most one ghost).
    const VertexId pivot = local[0] != kGhost ? local[0] : local[1];
    side.incident_tets(pivot, around);
    HalfFacet found = kNone;
    for (TetId t : around) {
      const VertexId* tv = side.vertices(t);
      for (int f = 0; f < 4 && found == kNone; ++f)
        if (same_orientation({tv[kFacetVertex[f][0]], tv[kFacetVertex[f][1]], tv[kFacetVertex[f][2]]}, local))
          found = half_facet(t, f);
      if (found != kNone) break;
    }
    if (found == kNone || outer_of[found] != kNone) throw fail("a link facet is missing from the link triangulation");
    outer_of[found] = lf.outer;
    if (!in_hole[tet_of(found)]) {
      in_hole[tet_of(found)] = 1;
      hole.push_back(tet_of(found));
    }
  }
  // Flood the hole without crossing the link.
  for (std::size_t i = 0; i < hole.size(); ++i) {
    for (int f = 0; f < 4; ++f) {
      if (outer_of[half_facet(hole[i], f)] != kNone) continue;
      const TetId u = tet_of(side.neighbors(hole[i])[f]);
      if (!in_hole[u]) {
        in_hole[u] = 1;
        hole.push_back(u);
      }
    }
  }
  // Closed: nothing on the far side of a link facet was flooded.
  for (TetId t : hole)
    for (int f = 0; f < 4; ++f)
      if (outer_of[half_facet(t, f)] != kNone && in_hole[tet_of(side.neighbors(t)[f])])
        throw fail("the link does not close the hole");

  // Commit: copy the hole's tets into the star's slots.
  std::vector<TetId> slot(side.tet_capacity(), kNone);
  std::size_t reuse = 0;
  std::size_t removed_ghosts = 0, added_ghosts = 0;
  for (TetId t : ball) removed_ghosts += is_ghost(t);
  for (TetId t : hole) slot[t] = reuse < ball.size() ? ball[reuse++] : new_tet();
  for (std::size_t i = reuse; i < ball.size(); ++i) free_tet(ball[i]);
  if (mark_.size() < tet_capacity()) mark_.resize(tet_capacity(), kUnmarked);
  for (TetId t : hole) {
    const TetId m = slot[t];
    const VertexId* sv = side.vertices(t);
    VertexId* mv = vertices_mut(m);
    for (int i = 0; i < 4; ++i) mv[i] = to_global(sv[i]);
    added_ghosts += mv[3] == kGhost;
    for (int f = 0; f < 4; ++f) {
      const HalfFacet outer = outer_of[half_facet(t, f)];
      if (outer != kNone) {
        link(half_facet(m, f), outer);
      } else {
        const HalfFacet h = side.neighbors(t)[f];
        neighbors_mut(m)[f] = half_facet(slot[tet_of(h)], facet_of(h));
      }
    }
    for (int i = 0; i < 4; ++i)
      if (mv[i] != kGhost) vertex_tet_[mv[i]] = m;
  }
  vertex_tet_[v] = kNone;
  num_ghost_ = num_ghost_ + added_ghosts - removed_ghosts;
  --num_vertices_;
  ++stats_.removals;
  last_tet_ = slot[hole.front()];
  debug_check("remove");
}

}  // namespace snowglobe::core
