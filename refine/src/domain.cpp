#include "domain.hpp"

#include <algorithm>
#include <numeric>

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

void Domain::init(const core::Delaunay& mesh) {
  using predicates::Sign;
  std::vector<TetId> ghosts;
  std::unordered_map<TetId, int> index;
  for (TetId t = 0; t < mesh.tet_capacity(); ++t)
    if (!mesh.is_dead(t) && mesh.is_ghost(t)) {
      index[t] = static_cast<int>(ghosts.size());
      ghosts.push_back(t);
    }
  // Hull triangles sharing an edge and exactly coplanar belong to one facet.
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
  std::vector<int> facet_of(ghosts.size(), -1), root_facet(ghosts.size(), -1);
  for (std::size_t i = 0; i < ghosts.size(); ++i) {
    const int r = find(parent, static_cast<int>(i));
    if (root_facet[static_cast<std::size_t>(r)] < 0) {
      root_facet[static_cast<std::size_t>(r)] = static_cast<int>(facet_plane_.size());
      const VertexId* v = mesh.vertices(ghosts[i]);
      std::array<std::array<double, 3>, 3> plane;
      for (int k = 0; k < 3; ++k) {
        const double* p = mesh.point(v[k]);
        plane[static_cast<std::size_t>(k)] = {p[0], p[1], p[2]};
      }
      facet_plane_.push_back(plane);
    }
    facet_of[i] = root_facet[static_cast<std::size_t>(r)];
  }
  features_.assign(mesh.vertex_capacity(), Feature{});
  input_facets_.assign(mesh.vertex_capacity(), {});
  for (std::size_t i = 0; i < ghosts.size(); ++i) {
    const VertexId* v = mesh.vertices(ghosts[i]);
    for (int k = 0; k < 3; ++k) {
      features_[v[k]] = {Feature::Input, 0};
      auto& fs = input_facets_[v[k]];
      if (std::find(fs.begin(), fs.end(), facet_of[i]) == fs.end()) fs.push_back(facet_of[i]);
    }
  }
  // Hull edges between two facets are the input segments.
  for (std::size_t i = 0; i < ghosts.size(); ++i) {
    const TetId g = ghosts[i];
    const VertexId* v = mesh.vertices(g);
    for (int k = 0; k < 3; ++k) {
      VertexId d = core::kNone;
      const TetId h = apex_across(g, k, d);
      const auto j = static_cast<std::size_t>(index[h]);
      if (facet_of[j] == facet_of[i] || h < g) continue;
      const VertexId a = v[(k + 1) % 3], b = v[(k + 2) % 3];
      subsegments_[key(a, b)] = static_cast<std::uint32_t>(segment_facets_.size());
      segment_facets_.push_back({facet_of[i], facet_of[j]});
    }
  }
}

void Domain::add_vertex(VertexId v, Feature f) {
  if (features_.size() <= v) features_.resize(std::size_t{v} + 1);
  features_[v] = f;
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

bool Domain::strictly_inside(const double* x) const {
  for (const auto& p : facet_plane_)
    if (predicates::orient3d(p[0].data(), p[1].data(), p[2].data(), x) != predicates::Sign::Negative) return false;
  return true;
}

bool Domain::inside_or_on(const double* x, int skip) const {
  for (std::size_t f = 0; f < facet_plane_.size(); ++f) {
    if (static_cast<int>(f) == skip) continue;
    const auto& p = facet_plane_[f];
    if (predicates::orient3d(p[0].data(), p[1].data(), p[2].data(), x) == predicates::Sign::Positive) return false;
  }
  return true;
}

void Domain::split_subsegment(VertexId a, VertexId b, VertexId m, int s) {
  subsegments_.erase(key(a, b));
  subsegments_[key(a, m)] = static_cast<std::uint32_t>(s);
  subsegments_[key(m, b)] = static_cast<std::uint32_t>(s);
}

}  // namespace snowglobe::refine::detail
