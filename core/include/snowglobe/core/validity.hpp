#pragma once
// The validity checker, shipped with the library: tests call it after every operation,
// and the command line offers it as a debug mode.
//
// Combinatorial: live tets reference live, distinct vertices, the ghost only in slot 3;
// neighbours are mutual, share the same three vertices with opposite orientation;
// vertex hints point at incident tets; the finite part has Euler characteristic
// V - E + F - T = 1 (a triangulated ball).
// Geometric (exact): every finite tet has orient3d > 0; every interior facet is locally
// Delaunay under the perturbed insphere; every hull edge is convex, and coplanar hull
// facets are locally Delaunay in their plane. Local Delaunay everywhere implies the
// triangulation is the (perturbed) Delaunay triangulation.

#include <cstddef>
#include <string>
#include <vector>

#include <snowglobe/core/delaunay.hpp>

namespace snowglobe::core {

struct ValidityReport {
  std::vector<std::string> errors;  // the first max_errors problems found
  std::size_t vertices = 0, finite_tets = 0, ghost_tets = 0, finite_facets = 0, finite_edges = 0;
  long euler = 0;                   // V - E + F - T of the finite part
  bool valid() const noexcept { return errors.empty(); }
  std::string summary() const;      // one line, or the errors one per line
};

// O(n) combinatorial, plus O(n) exact predicate calls when geometric.
ValidityReport check_validity(const Delaunay& dt, bool geometric = true, std::size_t max_errors = 20);

}  // namespace snowglobe::core
