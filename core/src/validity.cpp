#include <snowglobe/core/validity.hpp>

#include <algorithm>
#include <array>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include <snowglobe/predicates/orient.hpp>
#include <snowglobe/predicates/perturbation.hpp>

namespace snowglobe::core {

namespace {
namespace sp = snowglobe::predicates;
using sp::Sign;

std::array<VertexId, 3> facet(const VertexId* v, int f) {
  return {v[kFacetVertex[f][0]], v[kFacetVertex[f][1]], v[kFacetVertex[f][2]]};
}
bool same_orientation(const std::array<VertexId, 3>& x, const std::array<VertexId, 3>& y) {
  for (int r = 0; r < 3; ++r)
    if (x[0] == y[r] && x[1] == y[(r + 1) % 3] && x[2] == y[(r + 2) % 3]) return true;
  return false;
}
}  // namespace

std::string ValidityReport::summary() const {
  std::ostringstream s;
  if (valid()) {
    s << "valid: " << vertices << " vertices, " << finite_tets << " tets, " << finite_facets
      << " facets, " << finite_edges << " edges, " << ghost_tets << " hull facets, Euler " << euler;
  } else {
    s << errors.size() << " problem(s):";
    for (const std::string& e : errors) s << "\n  " << e;
  }
  return s.str();
}

ValidityReport check_validity(const Delaunay& dt, bool geometric, std::size_t max_errors) {
  ValidityReport r;
  auto error = [&](const std::string& what) {
    if (r.errors.size() < max_errors) r.errors.push_back(what);
  };
  auto tet_str = [&](TetId t) {
    const VertexId* v = dt.vertices(t);
    char buf[120];
    auto id = [](VertexId x) { return x == kGhost ? -1L : static_cast<long>(x); };
    std::snprintf(buf, sizeof buf, "tet %u (%ld %ld %ld %ld)", t, id(v[0]), id(v[1]), id(v[2]), id(v[3]));
    return std::string(buf);
  };
  if (dt.dimension() < 3) {
    error("the triangulation is not 3D");
    return r;
  }

  for (TetId t = 0; t < dt.tet_capacity(); ++t) {
    if (dt.is_dead(t)) continue;
    const VertexId* v = dt.vertices(t);
    dt.is_ghost(t) ? ++r.ghost_tets : ++r.finite_tets;
    bool ok = true;
    for (int i = 0; i < 4; ++i) {
      if (v[i] == kGhost && i != 3) ok = false, error(tet_str(t) + ": ghost vertex outside slot 3");
      if (v[i] != kGhost && !dt.in_mesh(v[i])) ok = false, error(tet_str(t) + ": vertex not in the mesh");
      for (int j = 0; j < i; ++j)
        if (v[i] == v[j]) ok = false, error(tet_str(t) + ": repeated vertex");
    }
    if (!ok) continue;
    for (int f = 0; f < 4; ++f) {
      const HalfFacet h = dt.neighbors(t)[f];
      if (h == kNone || tet_of(h) >= dt.tet_capacity() || dt.is_dead(tet_of(h))) {
        error(tet_str(t) + ": facet " + std::to_string(f) + " has no live neighbour");
        continue;
      }
      const TetId u = tet_of(h);
      if (dt.neighbors(u)[facet_of(h)] != half_facet(t, f))
        error(tet_str(t) + ": neighbour across facet " + std::to_string(f) + " is not mutual");
      auto a = facet(v, f), b = facet(dt.vertices(u), facet_of(h));
      auto sa = a, sb = b;
      std::sort(sa.begin(), sa.end());
      std::sort(sb.begin(), sb.end());
      if (sa != sb) error(tet_str(t) + " and " + tet_str(u) + " do not share their common facet");
      else if (same_orientation(a, b)) error(tet_str(t) + " and " + tet_str(u) + " see their facet with the same orientation");
    }
  }
  for (VertexId v = 0; v < dt.vertex_capacity(); ++v) {
    if (!dt.in_mesh(v)) continue;
    ++r.vertices;
    const TetId t = dt.vertex_tet(v);
    const VertexId* tv = t < dt.tet_capacity() && !dt.is_dead(t) ? dt.vertices(t) : nullptr;
    if (!tv || std::find(tv, tv + 4, v) == tv + 4) error("vertex " + std::to_string(v) + ": hint is not an incident tet");
  }
  if (r.vertices != dt.num_vertices()) error("vertex count mismatch");
  if (r.ghost_tets != dt.num_ghost_tets()) error("ghost tet count mismatch");
  if (!r.valid()) return r;  // the counts below would walk a broken structure

  dt.for_each_finite_facet([&](TetId, int) { ++r.finite_facets; });
  dt.for_each_finite_edge([&](VertexId, VertexId) { ++r.finite_edges; });
  r.euler = static_cast<long>(r.vertices) - static_cast<long>(r.finite_edges) +
            static_cast<long>(r.finite_facets) - static_cast<long>(r.finite_tets);
  if (r.euler != 1) error("Euler characteristic of the finite part is " + std::to_string(r.euler) + ", not 1");
  if (!geometric) return r;

  auto P = [&](VertexId v) { return dt.point(v); };
  for (TetId t = 0; t < dt.tet_capacity(); ++t) {
    if (!dt.is_finite(t)) continue;
    const VertexId* v = dt.vertices(t);
    if (sp::orient3d(P(v[0]), P(v[1]), P(v[2]), P(v[3])) != Sign::Positive)
      error(tet_str(t) + ": not positively oriented");
    for (int f = 0; f < 4; ++f) {
      const HalfFacet h = dt.neighbors(t)[f];
      const TetId u = tet_of(h);
      if (dt.is_ghost(u) || u < t) continue;
      const VertexId o = dt.vertices(u)[facet_of(h)];
      if (sp::insphere_sos(P(v[0]), P(v[1]), P(v[2]), P(v[3]), P(o), v[0], v[1], v[2], v[3], o) !=
          Sign::Negative)
        error(tet_str(t) + ": facet " + std::to_string(f) + " is not locally Delaunay (vertex " +
              std::to_string(o) + " is inside the circumsphere)");
    }
  }
  for (TetId g = 0; g < dt.tet_capacity(); ++g) {
    if (dt.is_dead(g) || !dt.is_ghost(g)) continue;
    const VertexId* v = dt.vertices(g);
    for (int f = 0; f < 3; ++f) {
      const HalfFacet h = dt.neighbors(g)[f];
      const VertexId x = dt.vertices(tet_of(h))[facet_of(h)];  // the other hull facet's apex
      const Sign s = sp::orient3d(P(v[0]), P(v[1]), P(v[2]), P(x));
      if (s == Sign::Positive) {
        error(tet_str(g) + ": hull is not convex at facet " + std::to_string(f));
      } else if (s == Sign::Zero) {
        const VertexId* w = dt.vertices(tet_of(dt.neighbors(g)[3]));
        if (sp::insphere_sos(P(w[0]), P(w[1]), P(w[2]), P(w[3]), P(x), w[0], w[1], w[2], w[3], x) ==
            Sign::Positive)
          error(tet_str(g) + ": coplanar hull facets are not locally Delaunay");
      }
    }
  }
  return r;
}

void Delaunay::debug_check(const char* operation) const {
  if (!debug_checks_ || dimension_ < 3) return;
  const ValidityReport r = check_validity(*this);
  if (!r.valid()) throw std::logic_error(std::string("snowglobe debug check after ") + operation + ": " + r.summary());
}

}  // namespace snowglobe::core
