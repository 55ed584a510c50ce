#include <snowglobe/core/tet_mesh.hpp>

#include <algorithm>

namespace snowglobe::core {

void TetMesh::set_payload(VertexId v, std::uint32_t value) {
  if (payload_.size() < vertex_tet_.size()) payload_.resize(vertex_tet_.size(), 0);
  payload_[v] = value;
}

VertexId TetMesh::add_vertex(const double* p) {
  const auto v = static_cast<VertexId>(vertex_tet_.size());
  coords_.insert(coords_.end(), p, p + 3);
  vertex_tet_.push_back(kNone);
  if (!payload_.empty()) payload_.push_back(0);
  return v;
}

TetId TetMesh::new_tet() {
  ++topology_version_;
  if (!free_.empty()) {
    const TetId t = free_.back();
    free_.pop_back();
    return t;
  }
  const auto t = static_cast<TetId>(num_slots_);
  if (std::size_t{num_slots_} + 1 > tets_.size()) {
    // Grow in chunks (within any reserved capacity first): per-tet resizes cost more
    // than the tet.
    const std::size_t slots = std::max<std::size_t>(
        {std::size_t{num_slots_} + 1024, std::size_t{num_slots_} * 3 / 2, tets_.capacity()});
    tets_.resize(slots, TetRecord{{kNone, kNone, kNone, kNone}, {kNone, kNone, kNone, kNone}});
  }
  ++num_slots_;
  return t;
}

void TetMesh::free_tet(TetId t) {
  ++topology_version_;
  tets_[t].v[0] = kNone;
  free_.push_back(t);
}

void TetMesh::reserve(std::size_t vertices, std::size_t tets) {
  coords_.reserve(3 * vertices);
  vertex_tet_.reserve(vertices);
  tets_.reserve(tets);
}

std::size_t TetMesh::memory_bytes() const noexcept {
  return coords_.capacity() * sizeof(double) + vertex_tet_.capacity() * sizeof(TetId) +
         payload_.capacity() * sizeof(std::uint32_t) + tets_.capacity() * sizeof(TetRecord) +
         free_.capacity() * sizeof(TetId);
}

}  // namespace snowglobe::core
