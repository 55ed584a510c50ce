// Links the installed package: triangulates a few points and solves a tiny placement
// problem, the smallest programs a user would write (the README shows both).
#include <cstdio>
#include <vector>

#include <snowglobe/core/delaunay.hpp>
#include <snowglobe/core/validity.hpp>
#include <snowglobe/solver/kkt_enumerator.hpp>

int main() {
  const std::vector<double> xyz = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1, 0.3, 0.3, 0.3};
  snowglobe::core::Delaunay dt;
  dt.insert_range(xyz);
  const auto report = snowglobe::core::check_validity(dt);
  std::printf("consumer: %zu vertices, %zu tets, %s\n", dt.num_vertices(), dt.num_finite_tets(),
              report.valid() ? "valid" : report.summary().c_str());

  snowglobe::solver::Problem p;
  p.add_site({0.3, 0, 0});
  p.set_feasible_region(p.inside(p.add_ball({0, 0, 0}, 1.0)));
  const auto r = snowglobe::solver::solve_branch_and_bound(p);
  const bool solved = r.status == snowglobe::solver::SolverResult::Status::Optimal && r.point[0] == -1.0 &&
                      r.value_lo <= 1.3 && 1.3 <= r.value_hi && !r.tie;
  std::printf("consumer: optimum (%g, %g, %g), value in [%.17g, %.17g]\n", r.point[0], r.point[1], r.point[2],
              r.value_lo, r.value_hi);
  return report.valid() && dt.num_finite_tets() > 0 && solved ? 0 : 1;
}
