#pragma once
// The domain of refiner.cpp: the convex hull of the input points as a small PLC read off
// the initial mesh with exact predicates — facets (maximal coplanar groups of hull
// triangles), segments (hull edges between two facets) — and, for every vertex, the
// boundary feature it lies on.
//
// Why the features, and not just the current hull: a Steiner point meant for a facet
// lies on it exactly only when its plane passes through a double near the wanted
// point (axis-parallel facets always do, others rarely). A point a rounding error off
// the plane changes the hull by flat tets whose four vertices all belong to one facet.
// Those tets are not part of the domain ("flat boundary tets": never queued, never
// written); the faces between them and the domain's tets are subfacets like hull
// triangles. Subsegments are kept explicitly for the same reason.

#include <array>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include <snowglobe/core/delaunay.hpp>

namespace snowglobe::refine::detail {

using core::TetId;
using core::VertexId;

struct Feature {
  enum Kind : std::uint8_t { Interior, Input, Segment, Facet };
  Kind kind = Interior;
  std::uint32_t id = 0;  // segment or facet id (Input: unused)
};

class Domain {
 public:
  // Reads facets and segments from the hull of mesh (dimension 3). O(n).
  void init(const core::Delaunay& mesh);

  void add_vertex(VertexId v, Feature f);
  Feature feature(VertexId v) const { return v < features_.size() ? features_[v] : Feature{}; }
  bool on_boundary(VertexId v) const { return feature(v).kind != Feature::Interior; }
  // An input vertex or a segment split: what a subsegment can end at.
  bool on_segment_end(VertexId v) const {
    const Feature::Kind k = feature(v).kind;
    return k == Feature::Input || k == Feature::Segment;
  }
  bool on_facet(VertexId v, int facet) const;
  // A facet holding all n vertices, or -1.
  int common_facet(const VertexId* v, int n) const;

  // A finite tet all of whose vertices lie on one facet (flat: not in the domain).
  bool flat(const core::Delaunay& mesh, TetId t) const {
    // Inline up to the first vertex off the boundary (most tets have one).
    if (!mesh.is_finite(t)) return false;
    const VertexId* v = mesh.vertices(t);
    return on_boundary(v[0]) && on_boundary(v[1]) && on_boundary(v[2]) && on_boundary(v[3]) && common_facet(v, 4) >= 0;
  }
  bool domain_tet(const core::Delaunay& mesh, TetId t) const { return mesh.is_finite(t) && !flat(mesh, t); }
  // Whether facet f of domain tet t is a subfacet: the tet across is a ghost or flat.
  bool boundary_face(const core::Delaunay& mesh, TetId t, int f) const {
    const TetId u = core::tet_of(mesh.neighbors(t)[f]);
    return mesh.is_ghost(u) || flat(mesh, u);
  }

  // Exact: x strictly inside the input hull / not beyond any facet plane except `skip`.
  // O(facets) for a few facets; with many (the hull of a surface sample has thousands),
  // a walk in a copy of the input's triangulation and the facets at the tet found.
  bool strictly_inside(const double* x) const;
  bool inside_or_on(const double* x, int skip = -1) const;

  std::size_t num_facets() const { return facet_plane_.size(); }
  // Three input points spanning facet f's plane, oriented so the domain is negative.
  const std::array<std::array<double, 3>, 3>& facet_plane(int f) const { return facet_plane_[static_cast<std::size_t>(f)]; }

  // Subsegments: registered vertex pairs on a segment.
  static std::uint64_t key(VertexId a, VertexId b) {
    if (a > b) std::swap(a, b);
    return (std::uint64_t{a} << 32) | b;
  }
  // The segment id of subsegment ab, or -1 if ab is not one.
  int subsegment(VertexId a, VertexId b) const {
    // Subsegments end at hull vertices and segment splits, never at interior points or
    // facet splits: most queries are answered without the hash table.
    if (!on_segment_end(a) || !on_segment_end(b)) return -1;
    const auto it = subsegments_.find(key(a, b));
    return it == subsegments_.end() ? -1 : static_cast<int>(it->second);
  }
  // ab (a subsegment of segment s) was split at m.
  void split_subsegment(VertexId a, VertexId b, VertexId m, int s);

  // Small input angles. Midpoint splitting of two segments that meet at an input vertex
  // at less than 90 degrees never ends: each split point encroaches the other
  // segment's piece next to the vertex, and the pieces shrink towards it. Such an
  // "acute" input vertex v gets a protecting ball of radius r_v, the largest power of
  // two at most 0.4 times its distance to the nearest other input vertex (so that the
  // balls are disjoint). Segments out of v are split on the concentric shells
  // |x - v| = 2^i (split_point), where two pieces out of v of the same length never
  // encroach each other whatever their angle; the piece inside the ball is never split,
  // and no other Steiner point goes strictly inside a ball. Tets that only points inside
  // a ball could improve are left as they are: Delaunay refinement cannot meet a
  // radius-edge bound next to small input angles in general (TetGen leaves such tets
  // too: bench_refine's sphere rows).
  // The protecting radius of v, or 0 (not an acute input vertex).
  double protect_radius(VertexId v) const { return v < protect_radius_.size() ? protect_radius_[v] : 0.0; }
  std::size_t num_protected() const { return protected_.size(); }
  // Whether x lies strictly inside a protecting ball (by a relative 1e-9 of its radius,
  // so that shell points, a rounding error from the sphere, do not). O(log n) expected.
  bool in_protected_ball(const double* x) const;
  // The point splitting subsegment ab: its midpoint, or for a piece out of a protected
  // vertex the shell point nearest to the midpoint (never inside the ball); false when
  // ab is the piece inside a ball (not to be split).
  bool split_point(VertexId a, VertexId b, const double* pa, const double* pb, std::array<double, 3>& out) const;
  std::size_t num_segments() const { return segment_facets_.size(); }
  std::size_t num_subsegments() const { return subsegments_.size(); }

 private:
  std::vector<Feature> features_;
  std::vector<std::vector<int>> input_facets_;  // per input vertex (empty: interior)
  std::vector<std::array<int, 2>> segment_facets_;
  std::vector<std::array<std::array<double, 3>, 3>> facet_plane_;
  std::unordered_map<std::uint64_t, std::uint32_t> subsegments_;
  // The input's triangulation, kept when the hull has many facets (kWalkFacets): its
  // hull is the domain, exactly, whatever the refinement's rounded boundary points do
  // to the mesh's own hull.
  static constexpr std::size_t kWalkFacets = 32;
  core::Delaunay input_;
  bool walk_ = false;
  mutable VertexId walk_hint_ = core::kNone;
  bool all_below(const double* x, int skip) const;  // the O(facets) test
  std::vector<double> protect_radius_;  // per vertex (input vertices only), 0: none
  // The protected vertices' centres and radii as a k-d tree (implicit, median splits):
  // the balls are disjoint, so only the nearest centre can hold a point.
  struct Protected {
    std::array<double, 3> c;
    double r;
  };
  std::vector<Protected> protected_;
  double max_protect_radius_ = 0;
  void protect_acute_vertices(const core::Delaunay& mesh);
};

}  // namespace snowglobe::refine::detail
