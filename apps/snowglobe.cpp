// The snowglobe command-line tool: parse, call the library, report. Every failure is a
// message naming the offending file, line or vertex, and a non-zero exit status.
#include <charconv>
#include <limits>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include <unistd.h>

#include <snowglobe/core/delaunay.hpp>
#include <snowglobe/core/point_io.hpp>
#include <snowglobe/core/validity.hpp>
#include <snowglobe/predicates/range.hpp>
#include <snowglobe/refine/refiner.hpp>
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
    "      PREFIX.ele (TetGen format, 1-based) and PREFIX.face (the hull's triangles,\n"
    "      marker 1); --check runs the exact validity checker.\n"
    "  solve PROBLEM [--pruned | --brute-force] [--exact] [--tight]\n"
    "      Certified Steiner-point optimisation: maximise the minimum distance to the\n"
    "      sites (or weighted planes) over the region of a problem file (format:\n"
    "      solver/include/snowglobe/solver/problem_io.hpp) by branch and bound (or the\n"
    "      pruned or brute-force enumeration). Prints the optimum, an\n"
    "      enclosure of its value, the active set and the statistics; exit status 4\n"
    "      when the region is empty or unbounded. --exact skips the double-interval\n"
    "      filter; --tight rebuilds the optimum exactly (point rounded to nearest, value\n"
    "      enclosure a few ulps wide) instead of answering from the intervals.\n"
    "  mesh POINTS [--strategy NAME] [--rho R] [--sigma S] [--min-dihedral A] [--dihedral-retries K]\n"
    "       [--gamma G] [--delta D] [--max-volume V] [--max-steiner N] [--no-torus]\n"
    "       [--no-boundary-constraints] [--seed N] [--coplanar-tolerance T] [--log FILE]\n"
    "       [--check] [-o PREFIX]\n"
    "      Quality refinement of the convex hull of a point set. NAME: circumcenter,\n"
    "      offcenter, liteng, snowglobe (default), snowglobe-angle. R: radius-edge bound\n"
    "      (default 1.4); S: sliver bound on volume / shortest edge^3 for liteng and the\n"
    "      snow-globe strategies (default 0.02; a regular tet has 0.118); A: for the same\n"
    "      strategies, tets with a dihedral angle below A degrees are slivers too (default\n"
    "      0: off; TetGen's -q R/A). K (snowglobe with A, default 0, at most 16): when\n"
    "      a placement would make a tet good but for an angle below A, solve again up to\n"
    "      K times with its facets' forbidden regions widened (fewer vertices, slower).\n"
    "      Picking region: radius min(R - G l, D R) (defaults G = 1, D = 0.2; G = 0\n"
    "      leaves D R, D = 1 leaves R - G l). Its points must be at least l from every\n"
    "      vertex, for termination: G = 1 or D <= 1 - 1/R.\n"
    "      T: hull triangles within T times the bounding-box diagonal of one plane form\n"
    "      one facet (default 1e-8, as TetGen's -T; 0: exactly coplanar ones only, where\n"
    "      rounded input such as a rotated box may refine without end), and input points\n"
    "      that close to a facet or a segment are put on it. A positive T is raised to\n"
    "      16 ulps of the largest coordinate when that is more (the input's precision).\n"
    "      --no-boundary-constraints lets the snow-globe strategies propose points that\n"
    "      encroach the boundary (the engine rejects them and splits). Prints the\n"
    "      domain (with a note on nearly coplanar facets) before refining, a progress\n"
    "      line on stderr every 5 s when it is a terminal, then the statistics and the\n"
    "      final quality; -o writes PREFIX.node/.ele/.face (.face: the\n"
    "      boundary triangles, marked with their hull facet's number from 1); --log\n"
    "      writes one CSV line per insertion; --check runs the exact validity checker.\n"
    "      Exit status 5 when the insertion budget ran out.\n"
    "\n"
    "snowglobe --help (or COMMAND --help) prints this; snowglobe --version the version.\n";

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Input points equal to an earlier one are merged into it, and the output files leave
// them out (the vertices after one are renumbered): say so, with their source lines, so
// that a user matching input points to output vertices is not misled.
// dups: the triangulation's duplicates right after the input went in (refinement adds
// its own: Steiner points that round onto a vertex, which have no source line).
void print_duplicates(const std::string& input, const core::PointSet& points,
                      const std::vector<std::pair<core::VertexId, core::VertexId>>& dups) {
  if (dups.empty()) return;
  std::printf("duplicates  %zu input point%s equal to an earlier one, merged and left out of the output (renumbered after it):",
              dups.size(), dups.size() == 1 ? "" : "s");
  const std::size_t shown = std::min<std::size_t>(dups.size(), 3);
  for (std::size_t i = 0; i < shown; ++i)
    std::printf("%s %s:%zu repeats line %zu", i ? "," : "", input.c_str(), points.line[dups[i].first],
                points.line[dups[i].second]);
  std::printf("%s\n", dups.size() > shown ? ", ..." : "");
}

// Refinement can take minutes: a mistyped output directory fails before it, not after
// (the files themselves are still written to a temporary name and renamed at the end).
void check_output_directory(const std::string& path, const char* option) {
  if (path.empty()) return;
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  std::error_code ec;
  if (!dir.empty() && !std::filesystem::is_directory(dir, ec))
    throw core::IoError(std::string(option) + " " + path + ": directory '" + dir.string() + "' does not exist");
}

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
  check_output_directory(output, "-o");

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
  print_duplicates(input, points, dt.duplicates());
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
    std::printf("wrote       %s.node, %s.ele, %s.face\n", output.c_str(), output.c_str(), output.c_str());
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
    else if (a == "--tight") options.tight_answer = true;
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
    std::printf("stats       %llu combinations (%llu decided in double, %llu escalated: %llu signs decided in MPFR up to %u bits, "
                "%llu exact), %llu degenerate, "
                "%llu candidates, %llu feasible, %llu exact comparisons, %llu surfaces and %llu sites culled, %llu boxes, %llu torus active sets bounded by %llu unresolved boxes, %.6f s\n",
                static_cast<unsigned long long>(st.combinations), static_cast<unsigned long long>(st.decided_in_double),
                static_cast<unsigned long long>(st.escalated), static_cast<unsigned long long>(st.decided_in_mpfr),
                st.max_precision_bits, static_cast<unsigned long long>(st.exact_signs),
                static_cast<unsigned long long>(st.degenerate),
                static_cast<unsigned long long>(st.candidates), static_cast<unsigned long long>(st.feasible),
                static_cast<unsigned long long>(st.exact_comparisons), static_cast<unsigned long long>(st.pruned_surfaces),
                static_cast<unsigned long long>(st.pruned_sites), static_cast<unsigned long long>(st.boxes),
                static_cast<unsigned long long>(st.unsupported), static_cast<unsigned long long>(st.unresolved_boxes), st.seconds);
  };
  if (r.status != sv::SolverResult::Status::Optimal) {
    std::printf("status      %s\n", r.status == sv::SolverResult::Status::Infeasible  ? "empty: no point satisfies the region"
                                     : r.status == sv::SolverResult::Status::Unbounded ? "unbounded: the region is not confined to a ball"
                                                                                       : "undecided: no feasible point found, "
                                                                                         "and the torus surface leaves boxes unresolved");
    report_stats();
    return 4;
  }
  std::printf("status      optimal%s%s\n", r.tie ? " (tie: another point reaches the same value)" : "",
              r.approximate ? " (approximate: the optimum may lie on the torus surface; the value is enclosed by boxes)" : "");
  std::printf("point       %.17g %.17g %.17g\n", r.point[0], r.point[1], r.point[2]);
  std::printf("value       [%.17g, %.17g]%s\n", r.value_lo, r.value_hi,
              r.exact_answer ? " (from the exact optimum)" : " (double-interval enclosure)");
  std::printf("active      %s", problem.sites().empty() ? "planes" : "sites");
  for (int i : r.active_sites) std::printf(" %d", i);
  std::printf("; primitives");
  for (int j : r.active_primitives) std::printf(" %d", j);
  std::printf("\n");
  report_stats();
  return 0;
}

double parse_number(const std::string& option, const std::string& text) {
  std::size_t used = 0;
  double x = 0;
  try {
    x = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !std::isfinite(x)) throw UsageError(option + " needs a number, not '" + text + "'");
  return x;
}

// A count or a seed: a whole number >= 0, written as an integer or as a number that is
// one (1e6). A negative or huge double converted to an integer type is undefined
// behaviour, so those never reach the cast. A count past what size_t holds is no limit
// at all; a seed past 2^64 - 1 is refused.
std::uint64_t parse_whole(const std::string& option, const std::string& text, bool clamp) {
  const auto refuse = [&] {
    return UsageError(option + " needs a whole number >= 0" + (clamp ? "" : " below 2^64") + ", not '" + text + "'");
  };
  std::uint64_t n = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), n);
  if (ec == std::errc() && ptr == text.data() + text.size()) return n;
  const double x = parse_number(option, text);
  if (!(x >= 0) || x != std::floor(x)) throw refuse();
  if (x < 0x1p64) return static_cast<std::uint64_t>(x);
  if (!clamp) throw refuse();
  return std::numeric_limits<std::uint64_t>::max();
}

int run_mesh(const std::vector<std::string>& args) {
  namespace rf = snowglobe::refine;
  std::string input, output, log_path;
  bool check = false;
  rf::RefineParams params;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> const std::string& {
      if (i + 1 >= args.size()) throw UsageError(a + " needs a value");
      return args[++i];
    };
    if (a == "-o") output = value();
    else if (a == "--strategy") {
      try {
        params.strategy = rf::parse_strategy(value());
      } catch (const std::invalid_argument& e) {
        throw UsageError(e.what());
      }
    } else if (a == "--rho") params.rho_bar = parse_number(a, value());
    else if (a == "--sigma") params.sigma_bar = parse_number(a, value());
    else if (a == "--min-dihedral") params.min_dihedral_deg = parse_number(a, value());
    else if (a == "--dihedral-retries")
      params.dihedral_retries = static_cast<int>(std::min<std::uint64_t>(parse_whole(a, value(), true), 1000));
    else if (a == "--no-boundary-constraints") params.boundary_constraints = false;
    else if (a == "--gamma") params.gamma = parse_number(a, value());
    else if (a == "--delta") params.delta = parse_number(a, value());
    else if (a == "--max-volume") params.max_volume = parse_number(a, value());
    else if (a == "--coplanar-tolerance") params.coplanar_tolerance = parse_number(a, value());
    else if (a == "--max-steiner")
      params.max_steiner = static_cast<std::size_t>(std::min<std::uint64_t>(parse_whole(a, value(), true), SIZE_MAX));
    else if (a == "--seed") params.seed = parse_whole(a, value(), false);
    else if (a == "--no-torus") params.torus_fallback = false;
    else if (a == "--log") log_path = value();
    else if (a == "--check") check = true;
    else if (!a.empty() && a[0] == '-') throw UsageError("unknown option '" + a + "'");
    else if (input.empty()) input = a;
    else throw UsageError("unexpected argument '" + a + "'");
  }
  if (input.empty()) throw UsageError("mesh needs a point file");
  check_output_directory(output, "-o");
  check_output_directory(log_path, "--log");
  const core::PointSet points = core::read_points(input);
  core::Delaunay dt;
  try {
    dt.insert_range(points.xyz);
  } catch (const core::DegenerateInputError& e) {
    throw std::runtime_error(input + ": " + e.what());
  }
  const auto input_duplicates = dt.duplicates();
  // The domain's summary (and the fold note, which names the tolerance that mends a
  // runaway refinement) comes before the refinement, so that a long run shows it at
  // once; then, when stderr is a terminal, a progress line there every 5 s or so.
  auto print_domain = [&](const rf::RefineStats& st) {
    std::printf("input       %s: %zu points, convex hull domain: %llu facets, %llu segments", input.c_str(), points.size(),
                static_cast<unsigned long long>(st.facets), static_cast<unsigned long long>(st.segments));
    const bool raised = st.coplanar_tolerance > params.coplanar_tolerance;
    if (st.facet_pieces != st.facets) {
      std::printf(" (grown from %llu exactly planar pieces within the coplanarity tolerance %g",
                  static_cast<unsigned long long>(st.facet_pieces), st.coplanar_tolerance);
      if (raised) std::printf(", raised from %g to 16 ulps of the largest coordinate", params.coplanar_tolerance);
      std::printf(")");
    }
    std::printf("\n");
    if (st.flat_folds > 0) {
      // Facets this close to coplanar are rounded input more often than geometry, and their
      // fold is a segment that small angles and flat tets gather at: say what merges them.
      // The power of ten above the distance that merges the pairs found, tried: merged
      // facets are larger, and their vertices can stray further from the new pairs'
      // planes (a unit grid jittered by 1e-6 kept 3 pairs at 1e-6 and refined into the
      // budget; 1e-5 merges all). Up to the hull's thickness, where merging flattens it.
      auto power_above = [](double d) { return std::pow(10.0, std::ceil(std::log10(d * 1.001))); };
      double suggest = power_above(st.fold_distance);
      bool merges = false;
      for (int tries = 0; tries < 8 && suggest < st.fold_width && !merges; ++tries) {
        rf::RefineParams trial = params;
        trial.coplanar_tolerance = suggest;
        const rf::RefineStats d = rf::describe_domain(dt, trial);
        merges = d.flat_folds == 0;
        if (!merges) suggest = std::max(10 * suggest, power_above(d.fold_distance));
      }
      const double flattest = std::asin(std::min(1.0, st.fold_sine)) * 180 / std::numbers::pi;
      if (st.flat_folds == 1)
        std::printf("note        two facets meet at %.2g degrees from flat", flattest);
      else
        std::printf("note        %llu pairs of facets meet within 0.0057 degrees of flat (the flattest at %.2g)",
                    static_cast<unsigned long long>(st.flat_folds), flattest);
      if (merges)
        std::printf("; if that is rounding, --coplanar-tolerance %g merges them\n", suggest);
      else  // a tolerance that merges them flattens the hull
        std::printf("; the hull is only %.2g of its diagonal thick across them: a thin domain's, not rounding\n",
                    st.fold_width);
    }
    if (st.points_put_on_facets)
      std::printf("on facets   %llu input points within the coplanarity tolerance of a facet put on it\n",
                  static_cast<unsigned long long>(st.points_put_on_facets));
    print_duplicates(input, points, input_duplicates);
    std::printf("strategy    %s, rho_bar %g, sigma_bar %g, min dihedral %g deg, gamma %g, delta %g\n",
                rf::strategy_name(params.strategy), params.rho_bar, params.sigma_bar, params.min_dihedral_deg, params.gamma,
                params.delta);
    std::fflush(stdout);
  };
  const bool tty = ::isatty(STDERR_FILENO) != 0;
  bool domain_printed = false;
  double reported = 0;
  params.progress_interval = 10'000;
  params.progress = [&](const rf::RefineStats& st) {
    if (!domain_printed) {
      print_domain(st);
      domain_printed = true;
    } else if (tty && st.seconds >= reported + 5) {
      reported = st.seconds;
      std::fprintf(stderr, "progress    %llu Steiner points in %.0f s (%llu segment splits, %llu facet splits)\n",
                   static_cast<unsigned long long>(st.steiner), st.seconds,
                   static_cast<unsigned long long>(st.by_branch[static_cast<int>(rf::Branch::SegmentSplit)]),
                   static_cast<unsigned long long>(st.by_branch[static_cast<int>(rf::Branch::FacetSplit)]));
    }
    return true;
  };
  rf::EventLog log;
  rf::RefineResult r;
  try {
    r = rf::refine(dt, params, log_path.empty() ? nullptr : &log);
  } catch (const core::DegenerateInputError& e) {
    // The input's fault, not the options': name the file, without the usage.
    throw std::runtime_error(input + ": " + e.what());
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  const rf::RefineStats& st = r.stats;
  const rf::FinalQuality& q = r.quality;
  std::printf("steiner     %llu in %.3f s (%.0f vertices/s)\n", static_cast<unsigned long long>(st.steiner), st.seconds,
              st.seconds > 0 ? static_cast<double>(st.steiner) / st.seconds : 0.0);
  // A count per branch, the branches with none left out.
  auto by_branch = [](const char* label, const std::uint64_t (&count)[rf::kBranchCount]) {
    std::printf("%s", label);
    for (int b = 0; b < rf::kBranchCount; ++b)
      if (count[b]) std::printf(" %s %llu", rf::branch_name(static_cast<rf::Branch>(b)), static_cast<unsigned long long>(count[b]));
    std::printf("\n");
  };
  by_branch("branches   ", st.by_branch);
  // (Which branch proposed the points the engine rejected.)
  if (st.rejected_outside + st.rejected_encroaching) by_branch("rejected   ", st.rejected_by_branch);
  std::printf("engine      %llu tets processed, %llu stale, rejected %llu outside / %llu encroaching, "
              "%llu boundary splits refused, %llu boundary points off their facet, %llu tets given up\n",
              static_cast<unsigned long long>(st.tets_processed), static_cast<unsigned long long>(st.stale_entries),
              static_cast<unsigned long long>(st.rejected_outside), static_cast<unsigned long long>(st.rejected_encroaching),
              static_cast<unsigned long long>(st.boundary_splits_refused),
              static_cast<unsigned long long>(st.boundary_points_rounded), static_cast<unsigned long long>(st.unfixable));
  if (st.below_size_floor || st.boundary_below_size_floor)
    std::printf("size floor  %llu poor tets met with a shortest edge below %.3g (2^-40 of the bounding-box diagonal or "
                "2^-10 of the shortest input edge, at least 256 ulps of the coordinates) left as they are, and %llu "
                "boundary splits refused that would make an edge that short: bounds no placement meets, or boundary "
                "elements a rounding error apart, drive refinement down a cascade of ever shorter edges\n",
                static_cast<unsigned long long>(st.below_size_floor), st.size_floor,
                static_cast<unsigned long long>(st.boundary_below_size_floor));
  if (st.protected_vertices || st.protected_segments)
    std::printf("small angles %llu acute input vertices and %llu sharp segments (facets under 60 degrees) protected, %llu "
                "Steiner points and splits refused inside their balls (quality is not refined next to them)\n",
                static_cast<unsigned long long>(st.protected_vertices), static_cast<unsigned long long>(st.protected_segments),
                static_cast<unsigned long long>(st.protected_refusals));
  if (st.solves)
    std::printf("snow globe  %llu built, %llu absent, %llu torus fallbacks, %llu empty picking regions, %llu sigma relaxations, %llu optimizer failures (%llu problems empty without solving); "
                "%llu solves (%.1f sites, %.1f forbidden regions on average), %llu combinations, %llu escalated (then %llu signs decided in MPFR, %llu exactly), %llu approximate, %.3f s\n",
                static_cast<unsigned long long>(st.snow_globes_built), static_cast<unsigned long long>(st.snow_globes_absent),
                static_cast<unsigned long long>(st.torus_fallbacks), static_cast<unsigned long long>(st.picking_empty),
                static_cast<unsigned long long>(st.sigma_relaxations), static_cast<unsigned long long>(st.optimizer_failed),
                static_cast<unsigned long long>(st.placements_found_empty),
                static_cast<unsigned long long>(st.solves), static_cast<double>(st.solver_sites) / static_cast<double>(st.solves),
                static_cast<double>(st.solver_forbidden) / static_cast<double>(st.solves),
                static_cast<unsigned long long>(st.solver_combinations), static_cast<unsigned long long>(st.solver_escalated),
                static_cast<unsigned long long>(st.solver_mpfr_signs), static_cast<unsigned long long>(st.solver_exact_signs),
                static_cast<unsigned long long>(st.solver_approximate), st.solver_seconds);
  if (params.min_dihedral_deg > 0 && st.tets_processed > 0 && params.strategy != rf::StrategyKind::Circumcenter &&
      params.strategy != rf::StrategyKind::OffCenter) {  // (the strategies that remove slivers)
    std::printf("dihedral    %llu of the tets processed were poor only by the %g-degree bound",
                static_cast<unsigned long long>(st.dihedral_slivers_processed), params.min_dihedral_deg);
    if (params.dihedral_retries > 0 && params.strategy == rf::StrategyKind::SnowGlobeDistance)
      std::printf("; %llu placements would have made one, %llu of them moved clear by %llu more solves (--dihedral-retries %d)",
                  static_cast<unsigned long long>(st.dihedral_offending), static_cast<unsigned long long>(st.dihedral_cleared),
                  static_cast<unsigned long long>(st.dihedral_resolves), params.dihedral_retries);
    else if (params.strategy == rf::StrategyKind::SnowGlobeDistance && st.dihedral_slivers_processed > 0)
      std::printf(" (--dihedral-retries 3 keeps most placements from making them: fewer vertices, slower)");
    std::printf("\n");
  }
  std::printf("mesh        %zu vertices, %zu tets (%zu flat boundary tets left out)\n", q.vertices, q.tets,
              r.flat_boundary_tets.size());
  // (RefineStats::boundary_area_excess: the flat tets left out move it by far less.)
  if (st.boundary_unpaired_edges > 0 || std::fabs(st.boundary_area_excess) > std::max(1e-6, 10 * st.coplanar_tolerance))
    std::printf("cracks      the mesh's boundary is not the hull's surface: %llu of its edges without exactly one "
                "opposite partner, its area %.4g times the hull's (flat boundary tets between domain tets, where "
                "facets meet flat within the rounding or the coplanarity tolerance)\n",
                static_cast<unsigned long long>(st.boundary_unpaired_edges), 1 + st.boundary_area_excess);
  std::printf("quality     dihedral [%.2f, %.2f] deg, max rho %.4f, min sigma %.5f (normalised %.4f)\n",
              q.min_dihedral_deg, q.max_dihedral_deg, q.max_rho, q.min_sigma, q.min_sigma_normalized);
  // Circumcentre-like strategies do not remove slivers: their bounds are rho_bar's.
  const bool removes_slivers = params.strategy != rf::StrategyKind::Circumcenter && params.strategy != rf::StrategyKind::OffCenter;
  const bool met = q.poor_rho == 0 && q.too_large == 0 && (!removes_slivers || (q.slivers == 0 && q.small_dihedral == 0));
  std::printf("bounds      %s: %zu tets with rho >= %g", r.budget_exhausted ? "budget exhausted" : (met ? "met" : "NOT met"),
              q.poor_rho, params.rho_bar);
  // (A circumcentre strategy's "met" says nothing of slivers: say so beside their count.)
  if (!removes_slivers) std::printf(" (%s does not remove slivers:", rf::strategy_name(params.strategy));
  std::printf(removes_slivers ? ", %zu with sigma < %g" : " %zu with sigma < %g", q.slivers, params.sigma_bar);
  if (params.min_dihedral_deg > 0)
    std::printf(", %zu with a dihedral angle < %g deg", q.small_dihedral, params.min_dihedral_deg);
  std::printf(removes_slivers ? "" : ")");
  if (params.max_volume > 0) std::printf(", %zu with volume > %g", q.too_large, params.max_volume);
  std::printf("\n");
  std::printf("dihedrals  ");
  for (std::size_t b = 0; b < q.dihedral_deg.counts.size(); ++b)
    if (q.dihedral_deg.counts[b]) std::printf(" [%zu,%zu):%llu", 5 * b, 5 * b + 5, static_cast<unsigned long long>(q.dihedral_deg.counts[b]));
  std::printf("\n");
  auto histogram = [](const char* name, const rf::Histogram& h, int digits) {
    std::printf("%-11s", name);
    for (std::size_t b = 0; b < h.counts.size(); ++b)
      if (h.counts[b])
        std::printf(" [%.*f,%.*f):%llu", digits, h.lo + h.width * static_cast<double>(b), digits,
                    h.lo + h.width * static_cast<double>(b + 1), static_cast<unsigned long long>(h.counts[b]));
    std::printf("\n");
  };
  histogram("rho", q.rho, 1);
  histogram("sigma/reg", q.sigma_normalized, 2);
  if (check) {
    const core::ValidityReport report = core::check_validity(dt);
    std::printf("check       %s\n", report.summary().c_str());
    if (!report.valid()) return 3;
  }
  if (!log_path.empty()) {
    std::string text = "vertex,branch,key,x,y,z,nearest,min_pushed_key\n";
    char line[512];
    for (const rf::InsertionEvent& e : log) {
      std::snprintf(line, sizeof line, "%u,%s,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", e.vertex, rf::branch_name(e.branch),
                    e.key, e.point[0], e.point[1], e.point[2], e.nearest, e.min_pushed_key);
      text += line;
    }
    core::write_file_atomically(log_path, text);
    std::printf("wrote       %s (%zu events)\n", log_path.c_str(), log.size());
  }
  if (!output.empty()) {
    core::write_tetgen(dt, output, r.flat_boundary_tets, r.boundary_faces);
    std::printf("wrote       %s.node, %s.ele, %s.face\n", output.c_str(), output.c_str(), output.c_str());
  }
  return r.budget_exhausted ? 5 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  try {
    if (args.empty() || args[0] == "-h" || args[0] == "--help" || args[0] == "help") {
      std::fputs(kUsage, args.empty() ? stderr : stdout);
      return args.empty() ? 2 : 0;
    }
    if (args[0] == "--version") {
      std::puts("snowglobe " SNOWGLOBE_VERSION);
      return 0;
    }
    const std::string command = args[0];
    args.erase(args.begin());
    // `snowglobe mesh --help` is how a TetGen or CGAL user asks; it is not a bad option.
    for (const std::string& a : args)
      if (a == "-h" || a == "--help") {
        std::fputs(kUsage, stdout);
        return 0;
      }
    if (command == "delaunay") return run_delaunay(args);
    if (command == "solve") return run_solve(args);
    if (command == "mesh") return run_mesh(args);
    throw UsageError("unknown command '" + command + "'");
  } catch (const UsageError& e) {
    std::fprintf(stderr, "snowglobe: %s\n\n%s", e.what(), kUsage);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "snowglobe: error: %s\n", e.what());
    return 1;
  }
}
