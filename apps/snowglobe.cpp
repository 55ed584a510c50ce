// The snowglobe command-line tool: parse, call the library, report. Every failure is a
// message naming the offending file, line or vertex, and a non-zero exit status.
#include <chrono>
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include <snowglobe/core/delaunay.hpp>
#include <snowglobe/core/point_io.hpp>
#include <snowglobe/core/validity.hpp>
#include <snowglobe/predicates/range.hpp>
#include <snowglobe/solver/kkt_enumerator.hpp>
#include <snowglobe/solver/problem_io.hpp>

namespace {

namespace core = snowglobe::core;

constexpr const char* kUsage =
    "usage: snowglobe <command> [options]\n"
    "\n"
    "commands:\n"
    "  delaunay POINTS [-o PREFIX] [--check]\n"
    "      Delaunay triangulation of a point set (.xyz: 'x y z' lines; TetGen .node; the\n"
    "      vertices of an .off surface).\n"
    "      Prints vertex and tet counts and the time spent; -o writes PREFIX.node and\n"
    "      PREFIX.ele (TetGen format, 1-based); --check runs the exact validity checker.\n"
    "  solve PROBLEM [--pruned | --brute-force] [--exact]\n"
    "      Certified Steiner-point optimisation: maximise the minimum distance to the\n"
    "      sites (or weighted planes) over the region of a problem file (format:\n"
    "      solver/include/snowglobe/solver/problem_io.hpp) by branch and bound (or the\n"
    "      pruned or brute-force enumeration). Prints the optimum, an\n"
    "      enclosure of its value, the active set and the statistics; exit status 4\n"
    "      when the region is empty or unbounded.\n";

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

int run_delaunay(const std::vector<std::string>& args) {
  std::string input, output;
  bool check = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "-o") {
      if (i + 1 >= args.size()) throw UsageError("-o needs an output prefix");
      output = args[++i];
    } else if (args[i] == "--check") {
      check = true;
    } else if (!args[i].empty() && args[i][0] == '-') {
      throw UsageError("unknown option '" + args[i] + "'");
    } else if (input.empty()) {
      input = args[i];
    } else {
      throw UsageError("unexpected argument '" + args[i] + "'");
    }
  }
  if (input.empty()) throw UsageError("delaunay needs a point file");

  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  const core::PointSet points = core::read_points(input);
  const auto t1 = clock::now();
  core::Delaunay dt;
  try {
    dt.insert_range(points.xyz);
  } catch (const core::DegenerateInputError& e) {
    throw std::runtime_error(input + ": " + e.what());
  }
  const auto t2 = clock::now();
  const double read_s = std::chrono::duration<double>(t1 - t0).count();
  const double tri_s = std::chrono::duration<double>(t2 - t1).count();
  std::printf("input       %s: %zu points\n", input.c_str(), points.size());
  std::printf("vertices    %zu (%zu duplicates skipped)\n", dt.num_vertices(), dt.duplicates().size());
  std::printf("tets        %zu (%zu hull facets)\n", dt.num_finite_tets(), dt.num_ghost_tets());
  std::printf("time        read %.3f s, triangulate %.3f s (%.0f points/s)\n", read_s, tri_s,
              tri_s > 0 ? static_cast<double>(points.size()) / tri_s : 0.0);
  const auto& ks = dt.stats();
  const double ins = static_cast<double>(std::max<std::uint64_t>(1, ks.insertions));
  std::printf("kernel      %.2f walk steps, %.2f cavity tets, %.2f new tets per insertion\n",
              static_cast<double>(ks.walk_steps) / ins, static_cast<double>(ks.cavity_tets) / ins,
              static_cast<double>(ks.new_tets) / ins);
  std::printf("memory      %.1f bytes per vertex\n",
              static_cast<double>(dt.memory_bytes()) / static_cast<double>(std::max<std::size_t>(1, dt.num_vertices())));
  if (check) {
    const core::ValidityReport report = core::check_validity(dt);
    std::printf("check       %s\n", report.summary().c_str());
    if (!report.valid()) return 3;
  }
  if (!output.empty()) {
    core::write_tetgen(dt, output);
    std::printf("wrote       %s.node, %s.ele\n", output.c_str(), output.c_str());
  }
  return 0;
}

int run_solve(const std::vector<std::string>& args) {
  namespace sv = snowglobe::solver;
  std::string input;
  bool brute = false, pruned = false;
  sv::SolverOptions options;
  for (const std::string& a : args) {
    if (a == "--brute-force") brute = true;
    else if (a == "--pruned") pruned = true;
    else if (a == "--exact") options.exact_only = true;
    else if (!a.empty() && a[0] == '-') throw UsageError("unknown option '" + a + "'");
    else if (input.empty()) input = a;
    else throw UsageError("unexpected argument '" + a + "'");
  }
  if (input.empty()) throw UsageError("solve needs a problem file");
  const sv::Problem problem = sv::read_problem(input);
  const sv::SolverResult r = brute    ? sv::solve_brute_force(problem, options)
                             : pruned ? sv::solve_pruned(problem, options)
                                      : sv::solve_branch_and_bound(problem, options);
  std::printf("problem     %s: %zu sites, %zu weighted planes, %zu primitives\n", input.c_str(),
              problem.sites().size(), problem.weighted_planes().size(), problem.primitives().size());
  const auto& st = r.stats;
  auto report_stats = [&] {
    std::printf("stats       %llu combinations (%llu decided in double, %llu escalated to exact), %llu degenerate, "
                "%llu candidates, %llu feasible, %llu exact comparisons, %llu surfaces and %llu sites culled, %llu boxes, %.6f s\n",
                static_cast<unsigned long long>(st.combinations), static_cast<unsigned long long>(st.decided_in_double),
                static_cast<unsigned long long>(st.escalated), static_cast<unsigned long long>(st.degenerate),
                static_cast<unsigned long long>(st.candidates), static_cast<unsigned long long>(st.feasible),
                static_cast<unsigned long long>(st.exact_comparisons), static_cast<unsigned long long>(st.pruned_surfaces),
                static_cast<unsigned long long>(st.pruned_sites), static_cast<unsigned long long>(st.boxes), st.seconds);
  };
  if (r.status != sv::SolverResult::Status::Optimal) {
    std::printf("status      %s\n", r.status == sv::SolverResult::Status::Infeasible
                                         ? "empty: no point satisfies the region"
                                         : "unbounded: the region is not confined to a ball");
    report_stats();
    return 4;
  }
  std::printf("status      optimal%s\n", r.tie ? " (tie: another point reaches the same value)" : "");
  std::printf("point       %.17g %.17g %.17g\n", r.point[0], r.point[1], r.point[2]);
  std::printf("value       [%.17g, %.17g]\n", r.value_lo, r.value_hi);
  std::printf("active      %s", problem.sites().empty() ? "planes" : "sites");
  for (int i : r.active_sites) std::printf(" %d", i);
  std::printf("; primitives");
  for (int j : r.active_primitives) std::printf(" %d", j);
  std::printf("\n");
  report_stats();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  try {
    if (args.empty() || args[0] == "-h" || args[0] == "--help" || args[0] == "help") {
      std::fputs(kUsage, args.empty() ? stderr : stdout);
      return args.empty() ? 2 : 0;
    }
    const std::string command = args[0];
    args.erase(args.begin());
    if (command == "delaunay") return run_delaunay(args);
    if (command == "solve") return run_solve(args);
    throw UsageError("unknown command '" + command + "'");
  } catch (const UsageError& e) {
    std::fprintf(stderr, "snowglobe: %s\n\n%s", e.what(), kUsage);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "snowglobe: error: %s\n", e.what());
    return 1;
  }
}
