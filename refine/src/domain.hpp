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
//
// Nearly coplanar facets. Rounded input (a box rotated about two axes, say) leaves a
// planar face's corners a rounding error off one plane: its hull triangles fold by
// 1e-16 or so, and taken literally each triangle is a facet of its own, the fold a
// segment, and a 1 x 0.02 face has a 1.1-degree input angle at each corner, which
// boundary refinement resolves only by splitting without end. So, as TetGen does (its
// -T), hull triangles within a coplanarity tolerance of each other form one facet:
// exactly coplanar groups ("pieces") are grown, across hull edges, into the facet of
// the largest piece not yet taken while every vertex of the next piece is within
// tolerance * the input's bounding-box diagonal of that piece's plane. The pieces'
// planes still define the domain exactly (the hull tests below); a point placed on a
// facet goes onto the piece under it (surface_plane), so onto the hull's surface, and
// the tets between facet points on different pieces are flat as above, of a thickness
// at most the tolerance. (A facet's own plane, its seed piece's, decides the fold
// notes, which input points are on it and the placement problems' half-spaces.) Likewise
// input points within the tolerance of a facet (grid points meant for a rotated box's
// faces, which rounding leaves a hair inside the hull) are on it, and those within it
// of a segment split the segment there.

#include <array>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <utility>
#include <vector>

#include <snowglobe/core/delaunay.hpp>

namespace snowglobe::refine::detail {

using core::TetId;
using core::VertexId;

// The unit normal n of the plane through p[0..2] (the direction of (p1 - p0) x (p2 - p0):
// outwards for a facet_plane), and the distance of x from the plane, rounded (relative
// to o = p[0], so that far from the origin the error stays that of the differences;
// the tolerances using it are far above it).
struct UnitPlane {
  double n[3], o[3];
  explicit UnitPlane(const std::array<std::array<double, 3>, 3>& p) {
    const double u[3] = {p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]};
    const double w[3] = {p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]};
    n[0] = u[1] * w[2] - u[2] * w[1], n[1] = u[2] * w[0] - u[0] * w[2], n[2] = u[0] * w[1] - u[1] * w[0];
    const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (int k = 0; k < 3; ++k) n[k] /= len, o[k] = p[0][static_cast<std::size_t>(k)];
  }
  double offset() const { return n[0] * o[0] + n[1] * o[1] + n[2] * o[2]; }  // n.x = offset on the plane
  double height(const double* x) const { return n[0] * (x[0] - o[0]) + n[1] * (x[1] - o[1]) + n[2] * (x[2] - o[2]); }  // signed
  double distance(const double* x) const { return std::fabs(height(x)); }
};

struct Feature {
  enum Kind : std::uint8_t { Interior, Input, Segment, Facet };
  Kind kind = Interior;
  std::uint32_t id = 0;  // segment or facet id (Input: unused)
};

// Subsegment ids by packed vertex pair: open addressing with linear probing, at most
// half full, so that a lookup -- asked for every edge of a cavity near the boundary,
// usually to learn that the edge is none -- touches one cache line (std::unordered_map's
// bucket and node were two misses, 2-4% of refining a surface sample's hull).
class PairTable {
 public:
  static constexpr std::uint64_t kEmpty = ~std::uint64_t{0};  // no pair of vertex ids packs to it
  // The value of k, or -1.
  int find(std::uint64_t k) const {
    if (slots_.empty()) return -1;
    for (std::size_t i = slot(k);; i = (i + 1) & mask_) {
      if (slots_[i].key == k) return static_cast<int>(slots_[i].value);
      if (slots_[i].key == kEmpty) return -1;
    }
  }
  void set(std::uint64_t k, std::uint32_t value) {
    if (2 * (size_ + 1) > slots_.size()) grow();
    std::size_t i = slot(k);
    while (slots_[i].key != kEmpty && slots_[i].key != k) i = (i + 1) & mask_;
    if (slots_[i].key == kEmpty) ++size_;
    slots_[i] = {k, value};
  }
  // Removes k if present, shifting later members of its probe run back (no tombstones).
  void erase(std::uint64_t k) {
    if (slots_.empty()) return;
    std::size_t i = slot(k);
    while (slots_[i].key != k) {
      if (slots_[i].key == kEmpty) return;
      i = (i + 1) & mask_;
    }
    for (std::size_t j = (i + 1) & mask_; slots_[j].key != kEmpty; j = (j + 1) & mask_) {
      // A member at j may move to the hole at i when its home lies cyclically outside (i, j].
      const std::size_t home = slot(slots_[j].key);
      if (((j - home) & mask_) >= ((j - i) & mask_)) {
        slots_[i] = slots_[j];
        i = j;
      }
    }
    slots_[i].key = kEmpty;
    --size_;
  }
  std::size_t size() const noexcept { return size_; }
  // f(key, value) for every member, in slot order.
  template <class F>
  void for_each(F f) const {
    for (const Slot& e : slots_)
      if (e.key != kEmpty) f(e.key, e.value);
  }

 private:
  struct Slot {
    std::uint64_t key;
    std::uint32_t value;
  };
  std::size_t slot(std::uint64_t k) const { return static_cast<std::size_t>((k * 0x9E3779B97F4A7C15ull) >> 32) & mask_; }
  void grow() {
    std::vector<Slot> old = std::move(slots_);
    slots_.assign(old.empty() ? 64 : 2 * old.size(), Slot{kEmpty, 0});
    mask_ = slots_.size() - 1;
    size_ = 0;
    for (const Slot& e : old)
      if (e.key != kEmpty) set(e.key, e.value);
  }

  std::vector<Slot> slots_;
  std::size_t size_ = 0, mask_ = 0;
};

class Domain {
 public:
  // The coplanarity tolerance's floor: 2^-kPrecisionBits of the largest coordinate
  // magnitude, 16 ulps (init).
  static constexpr int kPrecisionBits = 48;
  // Reads facets and segments from the hull of mesh (dimension 3). coplanar_tolerance
  // (>= 0; 0: exactly coplanar only): relative to the bounding-box diagonal, how far off
  // a facet's plane its hull triangles may be; when positive, at least the floor above.
  // O(n log n) for n input vertices (with a tolerance, a few more rounds over their
  // neighbours).
  void init(const core::Delaunay& mesh, double coplanar_tolerance = 0);

  // near: a vertex next to v (where its insertion was hinted), whose whereabouts in the
  // input's triangulation start the walks for points near v.
  void add_vertex(VertexId v, Feature f, VertexId near = core::kNone);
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
  // (The domain's tets are the finite ones that are not flat; a face of one is a subfacet
  // when the tet across is a ghost or flat. The engine keeps each tet's flatness from its
  // creation and asks those two questions of that record.)

  // Exact: x strictly inside the input hull / not beyond any facet plane except `skip`.
  // O(facets) for a few facets; with many (the hull of a surface sample has thousands),
  // a walk in a copy of the input's triangulation and the facets at the tet found,
  // starting next to the mesh vertex `near` when given (a vertex near x).
  bool strictly_inside(const double* x, VertexId near = core::kNone) const;
  bool inside_or_on(const double* x, int skip = -1, VertexId near = core::kNone) const;

  std::size_t num_facets() const { return facet_plane_.size(); }
  // Three input points spanning facet f's plane, oriented so the domain is negative.
  const std::array<std::array<double, 3>, 3>& facet_plane(int f) const { return facet_plane_[static_cast<std::size_t>(f)]; }
  // The plane of the hull's surface over x, for x near facet f: of f's pieces whose
  // planes pass within twice the tolerance of the seed's at x (all do over f; beyond its
  // edges tilted ones rise away), the one x lies highest above or least below -- the
  // convex hull's supporting piece there (decided in doubles: when two pieces tie to
  // rounding, either is the surface to that rounding). Where a Steiner point for f
  // goes, rather than onto f's seed plane, which
  // lies up to the tolerance below the rest of a merged facet: points on it there dent
  // the boundary, and next to a facet meeting f nearly flat (not merged) a dent turns a
  // tet across the two facets outside the hull -- a domain tet, not flat (its vertices
  // on two facets), and a crack. facet_plane(f) itself when f is one piece. O(pieces of f).
  const std::array<std::array<double, 3>, 3>& surface_plane(int f, const double* x) const;
  // The exactly coplanar groups of hull triangles: their planes bound the domain (the
  // tests above), and each belongs to one facet (several when nearly coplanar).
  std::size_t num_pieces() const { return piece_plane_.size(); }
  const std::array<std::array<double, 3>, 3>& piece_plane(int p) const { return piece_plane_[static_cast<std::size_t>(p)]; }
  int piece_facet(int p) const { return piece_facet_[static_cast<std::size_t>(p)]; }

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
    return subsegments_.find(key(a, b));
  }
  // f(a, b) for every subsegment ab.
  template <class F>
  void for_each_subsegment(F f) const {
    subsegments_.for_each([&](std::uint64_t k, std::uint32_t) { f(static_cast<VertexId>(k >> 32), static_cast<VertexId>(k & 0xFFFFFFFFu)); });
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
  //
  // Small angles between facets. Two facets that meet along a segment at a small
  // interior dihedral angle split each other without end in the same way: a subfacet's
  // split point on one encroaches a subfacet of the other, and the pieces shrink towards
  // the segment. Measured on tet domains with one dihedral angle theta refined to a
  // volume bound of 1e-4: theta = 50 degrees or less went past 100,000 insertions
  // (TetGen: 936 vertices at 45), 55 degrees and more ended (550-660 vertices). Below 60
  // degrees (no guarantee: 90 is the classic bound, and covering every segment under 90
  // degrees left most of a tet domain unrefined) the segment is "sharp": it
  // is covered by a chain of protecting balls centred on it, each of radius the
  // largest power of two at most 0.1 times the distance from its centre to the nearest
  // input vertex off the segment (among the Delaunay neighbours of the segment's
  // vertices), consecutive centres a radius apart. The segment's pieces are split, when
  // encroached, at the centre nearest their midpoint (split_point), as segments out of
  // acute vertices are on shells; a piece between consecutive centres lies in the balls
  // and is never split. As at acute vertices no other Steiner point goes strictly inside
  // a ball, and the tets there are left as they are. Never splitting the segment left it
  // one long edge and the tets along it poor: a corner tet (three 54.7-degree edges)
  // refined to a volume bound of 1e-4 kept 208 poor tets.
  // A tenth of the distance, not 0.4 as at vertices: on tet domains refined to a volume
  // bound, 0.4 and 0.2 left 2-8 times as many poor or too large tets.
  // The protecting radius of v, or 0 (not an acute input vertex).
  double protect_radius(VertexId v) const { return v < protect_radius_.size() ? protect_radius_[v] : 0.0; }
  std::size_t num_protected() const { return num_acute_; }
  // Whether segment s is sharp, and how many are.
  bool sharp_segment(int s) const { return s >= 0 && static_cast<std::size_t>(s) < sharp_.size() && sharp_[static_cast<std::size_t>(s)]; }
  std::size_t num_sharp_segments() const { return num_sharp_; }

  // Whether x lies strictly inside a protecting ball, an acute vertex's or a sharp
  // segment's (by a relative 1e-9 of its radius, so that shell points, a rounding error
  // from the sphere, do not). O(log n + balls within the largest radius) expected.
  bool in_protected_ball(const double* x) const;
  // The point splitting subsegment ab of segment s: its midpoint; for a piece out of a
  // protected vertex the shell point nearest to the midpoint (never inside the ball);
  // for a piece of a sharp segment the ball centre strictly inside it nearest to the
  // midpoint. False when there is none: ab is the piece inside a vertex's ball, or
  // between two consecutive centres of a sharp segment (not to be split).
  bool split_point(int s, VertexId a, VertexId b, const double* pa, const double* pb, std::array<double, 3>& out) const;
  std::size_t num_segments() const { return segment_facets_.size(); }
  std::size_t num_subsegments() const { return subsegments_.size(); }
  // Input vertices that attach_near_vertices put on a further facet (interior ones onto
  // the boundary).
  std::size_t num_near_vertices() const { return near_vertices_; }
  // Of the pairs of facets that share a hull edge: the sine of the angle between the
  // flattest pair's vector areas (infinity without a pair; 1 for areas turned apart, a
  // knife edge), how many pairs meet flatter than kFlatFoldSine, and the distance,
  // relative to the bounding-box diagonal, that a coplanarity tolerance must exceed to
  // merge each of those (within which the vertices of the later-grown facet of each pair
  // all lie of the other's plane; 0 without such pairs). A diagnostic: rounded input
  // shows as a tiny angle. fold_width: the hull's width across the plane of one of those
  // pairs' earlier facets, the least of the first kFoldWidths such facets' (relative;
  // infinity without flat pairs). A tolerance that reaches it would flatten the hull:
  // the folds are a thin domain's, not rounding. O(1).
  static constexpr double kFlatFoldSine = 1e-4;
  static constexpr std::size_t kFoldWidths = 32;
  double fold_sine() const { return fold_sine_; }
  std::size_t flat_folds() const { return flat_folds_; }
  double fold_distance() const { return diagonal_ > 0 ? fold_distance_ / diagonal_ : 0.0; }
  double fold_width() const { return diagonal_ > 0 ? fold_width_ / diagonal_ : INFINITY; }
  double diagonal() const { return diagonal_; }  // of the input's bounding box
  // The coplanarity tolerance init applied, relative to the diagonal (its argument, or
  // the floor when that is larger).
  double tolerance() const { return tolerance_; }

 private:
  using Plane = std::array<std::array<double, 3>, 3>;
  std::vector<Feature> features_;
  std::vector<std::vector<int>> input_facets_;  // per input vertex (empty: interior)
  std::vector<std::vector<int>> input_pieces_;  // per input vertex, the pieces through it
  std::vector<std::array<int, 2>> segment_facets_;
  std::vector<Plane> facet_plane_;
  std::vector<Plane> piece_plane_;
  std::vector<int> piece_facet_;
  // Per facet of several pieces, the pieces and their unit planes (empty for one piece).
  std::vector<std::vector<int>> facet_pieces_;
  std::vector<std::vector<UnitPlane>> facet_units_;
  PairTable subsegments_;
  std::size_t near_vertices_ = 0;
  double fold_sine_ = INFINITY, fold_distance_ = 0, fold_width_ = INFINITY, diagonal_ = 0, tolerance_ = 0;
  std::size_t flat_folds_ = 0;
  // The input's triangulation, kept when the hull has many facets (kWalkFacets): its
  // hull is the domain, exactly, whatever the refinement's rounded boundary points do
  // to the mesh's own hull. (Counted in pieces, the planes the plain test runs over.)
  static constexpr std::size_t kWalkFacets = 32;
  core::Delaunay input_;
  bool walk_ = false;
  mutable VertexId walk_hint_ = core::kNone;
  // Per mesh vertex, an input vertex near it (itself for an input vertex), so that a walk
  // for a point near a vertex starts near the point: from the last point walked to, it
  // crossed the input's triangulation (refinement jumps about in shortest-edge order).
  std::vector<VertexId> input_near_;
  VertexId walk_start(VertexId near) const {
    return near < input_near_.size() && input_near_[near] != core::kNone ? input_near_[near] : walk_hint_;
  }
  bool all_below(const double* x, int skip) const;  // the O(pieces) test
  // The facet of the hull triangle with input vertices v[0..2] (of its piece), or -1.
  int piece_facet_of(const VertexId* v) const;
  static double bounding_diagonal(const core::Delaunay& mesh);
  // Input vertices within limit of the plane of a facet at a neighbouring hull vertex
  // join that facet (interior ones become boundary vertices): rounding leaves points
  // meant for a face or an edge (a grid on a rotated box's faces) a hair inside the
  // hull or off its hull triangles' planes.
  void attach_near_vertices(const core::Delaunay& mesh, double limit);
  // The fold diagnostic (fold_sine), from the facets (facet_of: each hull triangle's, in
  // ghosts' order) and segment_facets_.
  void note_folds(const core::Delaunay& mesh, const std::vector<TetId>& ghosts, const std::vector<int>& facet_of);
  // The vertices on facets f and g within limit of the line of hull edge ab and strictly
  // between a and b, in order from a: the subsegments of ab run through them.
  void vertices_along(const core::Delaunay& mesh, VertexId a, VertexId b, int f, int g, double limit,
                      std::vector<VertexId>& out) const;
  // Facets from pieces (piece_facet_, facet_plane_); ghosts: the hull triangles, index:
  // their positions, piece_of: each one's piece.
  void group_pieces(const core::Delaunay& mesh, const std::vector<TetId>& ghosts, const std::unordered_map<TetId, int>& index,
                    const std::vector<int>& piece_of, double limit);
  std::vector<double> protect_radius_;  // per vertex (input vertices only), 0: none
  // Every protecting ball's centre and radius as a k-d tree (implicit, median splits).
  // The acute vertices' balls are disjoint, a sharp segment's overlap.
  struct Protected {
    std::array<double, 3> c;
    double r;
  };
  std::vector<Protected> protected_;
  double max_protect_radius_ = 0;
  std::size_t num_acute_ = 0, num_sharp_ = 0;
  std::vector<std::array<VertexId, 2>> segment_ends_;  // per segment, its input vertices
  std::vector<std::uint8_t> sharp_;                    // per segment
  // A sharp segment's ends and inner ball centres, each with its fraction of the way
  // from a (no centres when input vertices lie on it: then it is never split).
  struct SharpChain {
    std::array<double, 3> a, b;
    std::vector<std::pair<double, std::array<double, 3>>> centres;
  };
  std::vector<SharpChain> chain_;  // per segment
  void protect_acute_vertices(const core::Delaunay& mesh);
  void protect_sharp_segments(const core::Delaunay& mesh);
};

}  // namespace snowglobe::refine::detail
