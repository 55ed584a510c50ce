#pragma once
// 3D Delaunay triangulation by Bowyer–Watson insertion (Bowyer 1981, Watson 1981) with
// exact adaptive predicates and symbolic perturbation (predicates/perturbation.hpp),
// so every input, however degenerate, yields a valid triangulation: cospherical
// points are resolved consistently by vertex id, and no tet is ever flat.
//
// Insertion: a remembering stochastic visibility walk (Devillers–Pion–Teillaud) from a
// hint locates the point; the cavity of tets whose circumsphere contains it grows by
// breadth-first search with the perturbed insphere; the cavity is stellated from the
// new vertex and its slots recycled. Bulk construction orders points by BRIO rounds
// (Amenta–Choi–Rote) sorted along a Hilbert curve. Removal fills the hole with the
// Delaunay triangulation of the link, computed with the same perturbation
// (Devillers–Teillaud), touching nothing outside the star.
//
// Ghost tets close the hull (tet_mesh.hpp). A point outside the hull conflicts with
// the ghost tet of a hull facet it lies strictly beyond; a point on the plane of a hull
// facet conflicts with it exactly when it conflicts with the finite tet behind it.
// Vertex ids are assigned in input order and never reused, so the result does not
// depend on the insertion order (for a fixed id assignment).
//
// Limits: sequential; const queries use internal scratch space, so one thread at a
// time per object. Coordinates must be admissible (predicates/range.hpp).

#include <array>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <snowglobe/core/tet_mesh.hpp>

namespace snowglobe::core {

// Thrown when the points seen so far do not span 3D (fewer than four affinely
// independent points); the message says which degeneracy (coincident, collinear,
// coplanar) and how many points there were.
class DegenerateInputError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// Thrown by remove() when the vertex cannot be removed (not in the triangulation, or
// the remaining points would not span 3D). The triangulation is unchanged.
class RemovalError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct InsertResult {
  VertexId vertex;  // the new vertex, or the existing one at the same position
  bool inserted;    // false: duplicate point, nothing inserted
};

struct Location {
  TetId tet = kNone;       // a tet whose closure contains p, or a ghost tet p lies beyond
  bool outside = false;    // p is outside the convex hull (tet is a ghost tet)
  VertexId vertex = kNone; // the vertex at exactly p's position, if any
};

struct KernelStats {
  std::uint64_t insertions = 0, duplicates = 0, removals = 0;
  std::uint64_t walk_steps = 0, cavity_tets = 0, new_tets = 0;
};

class Delaunay : public TetMesh {
 public:
  Delaunay() = default;

  // Inserts xyz (3 doubles per point) in BRIO-Hilbert order. Point i gets vertex id
  // first + i, where first is the number of vertex ids used before the call. Returns
  // for each point its vertex (for a duplicate, the vertex it coincides with).
  // Throws CoordinateOutOfRange (naming the point) before changing anything, and
  // DegenerateInputError if the points seen so far do not span 3D.
  // Expected O(n log n).
  std::vector<VertexId> insert_range(std::span<const double> xyz);

  // Inserts one point; hint (a vertex near p) speeds up location. Until four affinely
  // independent points have been seen the point is only buffered (dimension() < 3) and
  // duplicates among buffered points are resolved when the triangulation becomes 3D.
  // Expected O(1) for a good hint, O(n^(1/3)) walk otherwise.
  InsertResult insert(const double* p, VertexId hint = kNone);

  // Removes vertex v and re-triangulates its star with the Delaunay triangulation of
  // its link. Throws RemovalError (mesh unchanged) if v is not in the triangulation or
  // the rest would not span 3D. O(degree of v) expected.
  void remove(VertexId v);

  // 3 once the triangulation has tets; -1 while points are only buffered.
  int dimension() const noexcept { return dimension_; }
  std::size_t num_vertices() const noexcept { return num_vertices_; }
  std::size_t num_finite_tets() const noexcept;
  std::size_t num_ghost_tets() const noexcept { return num_ghost_; }

  // Queries (dimension() == 3). hint: a vertex near p, or kNone.
  Location locate(const double* p, VertexId hint = kNone) const;
  // The tets (ghost tets included) whose perturbed circumsphere contains p, as an
  // insertion of p would remove them; p must not coincide with a vertex.
  // Perturbation rank of p: larger than every vertex id (as if inserted next). An
  // insert of p right after (no change to the mesh and no other cavity search between)
  // reuses this search instead of walking and searching again, and so does asking again
  // for the same p (the same tets; their order may differ from a search from another hint).
  void conflict_region(const double* p, std::vector<TetId>& out, VertexId hint = kNone) const;
  // A facet between p's conflict region and a tet outside it: the tet (v, p) is one an
  // insertion of p would create.
  struct CavityFacet {
    std::array<VertexId, 3> v;  // in the order the cavity tet lists them (kFacetVertex)
    TetId inside;               // that cavity tet (a ghost tet's facets hold kGhost, but one)
  };
  // Every such facet once. The same search as conflict_region, and the same reuse:
  // asking for p's boundary and then its region (or inserting p) searches once. O(cavity).
  void conflict_boundary(const double* p, std::vector<CavityFacet>& out, VertexId hint = kNone) const;
  // A vertex nearest to p (distance comparisons in double: among near-ties, any).
  VertexId nearest_vertex(const double* p, VertexId hint = kNone) const;
  // All tets incident to v, ghost tets included.
  void incident_tets(VertexId v, std::vector<TetId>& out) const;
  // The finite vertices adjacent to v.
  void incident_vertices(VertexId v, std::vector<VertexId>& out) const;

  template <class F>
  void for_each_finite_tet(F&& f) const {
    for (TetId t = 0; t < tet_capacity(); ++t)
      if (is_finite(t)) f(t);
  }
  // Each facet of a finite tet once, as (tet, facet index); hull facets from their
  // finite side.
  template <class F>
  void for_each_finite_facet(F&& f) const {
    for (TetId t = 0; t < tet_capacity(); ++t) {
      if (!is_finite(t)) continue;
      for (int i = 0; i < 4; ++i) {
        const TetId u = tet_of(neighbors(t)[i]);
        if (is_ghost(u) || t < u) f(t, i);
      }
    }
  }
  // Each finite edge once, as (a, b) with a < b. O(sum of degrees).
  template <class F>
  void for_each_finite_edge(F&& f) const {
    std::vector<VertexId> adj;
    for (VertexId v = 0; v < vertex_capacity(); ++v) {
      if (!in_mesh(v)) continue;
      incident_vertices(v, adj);
      for (VertexId w : adj)
        if (v < w) f(v, w);
    }
  }

  const KernelStats& stats() const noexcept { return stats_; }

  // The tets (ghost tets included) created by the last insert() that inserted a vertex
  // into a 3D triangulation — the star of the new vertex, which refine/ re-examines.
  // Unspecified after any other operation.
  const std::vector<TetId>& last_new_tets() const noexcept { return new_tets_; }

  // Debug mode: after every insertion and removal, run the full exact validity checker
  // (validity.hpp) and throw std::logic_error with its report on the first failure.
  // O(n) per operation: for tests and for hunting a bug, not for production runs.
  void set_debug_checks(bool on) noexcept { debug_checks_ = on; }
  // Every duplicate seen so far, as (rejected vertex id, vertex at the same position).
  // Later insertions add theirs (refinement's Steiner points that round onto a vertex,
  // with ids past the input's): copy it after inserting the input to report the input's.
  const std::vector<std::pair<VertexId, VertexId>>& duplicates() const noexcept { return duplicates_; }

 private:
  struct BoundaryFacet {
    VertexId a, b, c;  // oriented so that the cavity side is positive
    HalfFacet outer;   // the half-facet of the tet outside the cavity
  };

  struct LinkFacet {
    std::array<VertexId, 3> abc;  // a facet of the star opposite v, oriented from v's side
    HalfFacet outer;              // the half-facet of the tet beyond it
  };

  VertexId insert_vertex(VertexId v, TetId start);  // returns v or the duplicate
  bool link_is_planar(const std::vector<VertexId>& link) const;
  void remove_with_planar_link(VertexId v, const std::vector<TetId>& ball,
                               const std::vector<LinkFacet>& link_facets);
  void try_initialize();
  TetId start_tet(VertexId hint) const;
  TetId walk(const double* p, TetId start, std::uint64_t& steps) const;
  bool in_conflict(TetId t, const double* p, VertexId pid) const;
  void find_cavity(TetId seed, const double* p, VertexId pid) const;
  // Whether cavity_ and boundary_ hold the conflict region of p as vertex pid (CavityCache).
  bool cavity_cached(const double* p, VertexId pid) const;
  // p's conflict region into cavity_ and boundary_ (as the next vertex id), searched
  // unless cached; false when p is a vertex or cannot be located.
  bool search_conflict(const double* p, VertexId hint) const;
  void stellate(VertexId apex);
  void pair_apex_facets(std::span<const TetId> tets, VertexId apex);
  struct EdgeTable {
    std::size_t mask;
    int shift;
  };
  EdgeTable begin_edge_pairing(std::size_t tets);
  void pair_edge(const EdgeTable& table, VertexId u, VertexId w, HalfFacet h);
  void end_edge_pairing();
  void clear_marks() const;

  void debug_check(const char* operation) const;

  bool debug_checks_ = false;
  int dimension_ = -1;
  std::size_t num_vertices_ = 0;
  std::size_t num_ghost_ = 0;
  TetId last_tet_ = kNone;
  std::vector<VertexId> pending_;
  VertexId init_[4] = {kNone, kNone, kNone, kNone};  // affinely independent so far
  int init_count_ = 0;
  std::vector<std::pair<VertexId, VertexId>> duplicates_;
  KernelStats stats_;

  // Scratch, reused across operations (mutable: used by const queries too).
  enum Mark : std::uint8_t { kUnmarked = 0, kInCavity = 1, kOutside = 2 };
  mutable std::vector<std::uint8_t> mark_;
  mutable std::vector<TetId> cavity_, outside_, stack_;
  mutable std::vector<BoundaryFacet> boundary_;
  // The cavity conflict_region last found (in cavity_ and boundary_), for inserting that
  // point next: refinement asks for a point's conflict region (encroachment) and then
  // inserts it, and the second search was a fiftieth of a refinement. Valid while the
  // topology version is unchanged, no other cavity search ran, and the point gets the
  // vertex id the search's perturbation assumed.
  struct CavityCache {
    bool valid = false;
    std::array<double, 3> point{};
    VertexId pid = kNone;
    std::uint64_t version = 0;
  };
  mutable CavityCache cavity_cache_;
  std::vector<TetId> new_tets_;
  // A slot is in use when its stamp is the current pairing's: no clearing between
  // insertions.
  struct EdgeSlot {
    std::uint64_t key;
    HalfFacet h;
    std::uint32_t stamp;
  };
  std::vector<EdgeSlot> edge_table_;
  std::uint32_t edge_stamp_ = 0;
};

}  // namespace snowglobe::core
