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

namespace {

namespace core = snowglobe::core;

constexpr const char* kUsage =
    "usage: snowglobe <command> [options]\n"
    "\n"
    "commands:\n"
    "  delaunay POINTS [-o PREFIX] [--check]\n"
    "      Delaunay triangulation of a point set (.xyz: 'x y z' lines; or TetGen .node).\n"
    "      Prints vertex and tet counts and the time spent; -o writes PREFIX.node and\n"
    "      PREFIX.ele (TetGen format, 1-based); --check runs the exact validity checker.\n";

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
  dt.insert_range(points.xyz);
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
    throw UsageError("unknown command '" + command + "'");
  } catch (const UsageError& e) {
    std::fprintf(stderr, "snowglobe: %s\n\n%s", e.what(), kUsage);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "snowglobe: error: %s\n", e.what());
    return 1;
  }
}
