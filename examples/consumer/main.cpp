// Links the installed package and triangulates a few points: the smallest program a
// user would write.
#include <cstdio>
#include <vector>

#include <snowglobe/core/delaunay.hpp>
#include <snowglobe/core/validity.hpp>
#include <snowglobe/predicates/orient.hpp>

int main() {
  const std::vector<double> xyz = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1, 0.3, 0.3, 0.3};
  snowglobe::core::Delaunay dt;
  dt.insert_range(xyz);
  const auto report = snowglobe::core::check_validity(dt);
  std::printf("consumer: %zu vertices, %zu tets, %s\n", dt.num_vertices(), dt.num_finite_tets(),
              report.valid() ? "valid" : report.summary().c_str());
  return report.valid() && dt.num_finite_tets() > 0 ? 0 : 1;
}
