#pragma once
// The tetrahedral mesh storage shared by the Delaunay kernel and the refinement engine:
// flat arrays, 32-bit indices, no per-tet heap objects.
//
//                v3                  Tet t stores 4 vertex ids  vertices(t)[0..3]
//               /|\ .                and 4 neighbour half-facets neighbors(t)[0..3].
//              / | \ .               Facet f is the triangle opposite vertex f;
//             /  |  \ .              neighbors(t)[f] = 4 * t' + f' where t' is the tet
//            /   |   \ .             across facet f and f' is the same facet's index
//           /    v2   \ .            in t' (one load gives both).
//          /   /    \  \ .
//         /  /        \ \ .          Orientation: every finite tet is positively
//        v0 ------------ v1          oriented, orient3d(v0, v1, v2, v3) > 0.
//
// kFacetVertex[f] lists facet f's vertices so that the triangle turns counterclockwise
// seen from vertex f: orient3d(v[kFacetVertex[f][0]], v[..[1]], v[..[2]], v[f]) > 0.
// The ghost vertex kGhost closes the convex hull: every hull triangle (a, b, c) has a
// ghost tet (a, b, c, kGhost), ghost always in slot 3, oriented as if kGhost were a
// point far beyond the hull facet, so points p beyond it have orient3d(a, b, c, p) > 0.
// Then every facet has exactly two tets. A dead tet (on the free list) has
// vertices(t)[0] == kNone. Vertex ids are dense and never reused; a vertex not in the
// mesh (a duplicate, removed, or not yet inserted) has vertex_tet(v) == kNone.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace snowglobe::core {

using VertexId = std::uint32_t;
using TetId = std::uint32_t;
using HalfFacet = std::uint32_t;  // 4 * tet + facet

inline constexpr std::uint32_t kNone = 0xFFFFFFFFu;
inline constexpr VertexId kGhost = 0xFFFFFFFEu;

inline constexpr int kFacetVertex[4][3] = {{1, 3, 2}, {0, 2, 3}, {0, 3, 1}, {0, 1, 2}};

constexpr TetId tet_of(HalfFacet h) noexcept { return h >> 2; }
constexpr int facet_of(HalfFacet h) noexcept { return static_cast<int>(h & 3u); }
constexpr HalfFacet half_facet(TetId t, int f) noexcept { return 4u * t + static_cast<std::uint32_t>(f); }

class TetMesh {
 public:
  // Vertices -------------------------------------------------------------------------
  std::size_t vertex_capacity() const noexcept { return vertex_tet_.size(); }
  const double* point(VertexId v) const noexcept { return &coords_[3 * std::size_t{v}]; }
  TetId vertex_tet(VertexId v) const noexcept { return vertex_tet_[v]; }
  bool in_mesh(VertexId v) const noexcept { return v < vertex_tet_.size() && vertex_tet_[v] != kNone; }
  // Optional user payload (refine/ tags input, boundary and Steiner vertices); 0 unless set.
  std::uint32_t payload(VertexId v) const noexcept { return v < payload_.size() ? payload_[v] : 0; }
  void set_payload(VertexId v, std::uint32_t value);

  // Tets -----------------------------------------------------------------------------
  // Number of tet slots in use (live or on the free list); ids are below it.
  std::size_t tet_capacity() const noexcept { return num_slots_; }
  const VertexId* vertices(TetId t) const noexcept { return tets_[t].v; }
  const HalfFacet* neighbors(TetId t) const noexcept { return tets_[t].n; }
  bool is_dead(TetId t) const noexcept { return tets_[t].v[0] == kNone; }
  bool is_ghost(TetId t) const noexcept { return tets_[t].v[3] == kGhost; }
  bool is_finite(TetId t) const noexcept { return !is_dead(t) && !is_ghost(t); }
  std::size_t num_live_tets() const noexcept { return tet_capacity() - free_.size(); }

  // Heap bytes held (capacity, not size): for the memory benchmark.
  std::size_t memory_bytes() const noexcept;

 protected:
  VertexId add_vertex(const double* p);
  TetId new_tet();
  void free_tet(TetId t);
  VertexId* vertices_mut(TetId t) noexcept { return tets_[t].v; }
  HalfFacet* neighbors_mut(TetId t) noexcept { return tets_[t].n; }
  void link(HalfFacet a, HalfFacet b) noexcept {
    tets_[tet_of(a)].n[facet_of(a)] = b;
    tets_[tet_of(b)].n[facet_of(b)] = a;
  }
  // Changes whenever the tets do (bumped by new_tet and free_tet, and by each operation
  // that changes the tets: an increment per link slowed insertion), so that a query's
  // result can be kept until then.
  std::uint64_t topology_version() const noexcept { return topology_version_; }
  void touch_topology() noexcept { ++topology_version_; }
  void reserve(std::size_t vertices, std::size_t tets);

  std::vector<double> coords_;
  std::vector<TetId> vertex_tet_;
  std::vector<std::uint32_t> payload_;
  // A tet's vertices and neighbours side by side: 32 bytes, one cache line holds two
  // tets, and a walk or cavity step touches one line instead of two.
  struct TetRecord {
    VertexId v[4];
    HalfFacet n[4];
  };
  std::vector<TetRecord> tets_;
  std::vector<TetId> free_;
  std::uint32_t num_slots_ = 0;
  std::uint64_t topology_version_ = 0;
};

}  // namespace snowglobe::core
