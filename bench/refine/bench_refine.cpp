// Refinement benchmark (issue 5): every strategy on the same inputs, with TetGen's -q at
// the same radius-edge bound on the identical points in the same run, and one table.
//
//   bench_refine [--rho R] [--sigma S] [--min-dihedral A] [--dihedral-retries K] [--gamma G] [--delta D] [--only NAME] [--input TEXT] [--no-tetgen] [--repeat N]
//   bench_refine --vertex-ratio R1,R2,... [--sigma S] [--gamma G] [--delta D] [--input TEXT]
//   bench_refine --targets R1,R2,... [--sigma S] [--min-dihedral A] [--dihedral-retries K] [--gamma G] [--delta D] [--input TEXT] [--no-tetgen] [--repeat N]
//
// The second form is the vertex-count target of issue 5 (snow globe with distance
// maximisation at most 0.85x the vertices of circumcentre insertion at the same rho_bar)
// as a sweep over rho_bar: both strategies on each input at each bound, the ratio of
// their vertices, and of their interior and boundary Steiner points apart; the floor every
// strategy starts from (vertex_floor) and the interior points' spacing (interior_spacing).
// The third checks the three targets together (fewer vertices, angles, rate) for
// the snow globe as it is, under the dihedral bound, and with retries: a verdict a cell.
//
// Inputs: a unit cube with 1,000 random interior points; the cube's corners refined to a
// volume bound (TetGen's -a), and again to a circumradius bound (CGAL's cell size; TetGen
// has no such bound and sits that input out); a box with a dense cluster (graded); 400
// points on a sphere, whose hull has small angles at nearly every vertex (its rows report
// the poor tets left there).
// SNOWGLOBE_BENCH_SMOKE=1 shrinks them (CI). TetGen (the Debian package, bench-only) runs as a separate process: its
// Delaunay tetrahedralisation of the points (tetgen -Q), then refinement of that mesh
// (tetgen -rq<R>), timed together from the outside, once with its default mesh
// optimisation and once with -O0 (no post-processing, like ours). Its output is read
// back and measured with the same quality code as ours. The sliver-removing strategies
// run again with the dihedral bound A (default 10 degrees), beside tetgen -q<R>/<A>, and
// the snow globe once more with K dihedral retries (RefineParams::dihedral_retries;
// default 3, 0 leaves that row out).
// Each row runs N times (--repeat; default 3, 1 in smoke mode), ours and TetGen's alike,
// and reports the median time with the spread: the machine is shared, and one run of a
// fifth of a second can land in a slow phase.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <snowglobe/core/delaunay.hpp>
#include <snowglobe/refine/quality.hpp>
#include <snowglobe/refine/refiner.hpp>

namespace sc = snowglobe::core;
namespace sr = snowglobe::refine;

namespace {

struct Input {
  std::string name;
  std::vector<double> xyz;
  double max_volume = 0;
  // Small input angles (refiner.hpp): tets at the acute vertices' protecting balls are
  // left as they are, so missed bounds there are expected, not failures.
  bool small_angles = false;
  double max_radius = 0;  // > 0: a constant size field (RefineParams::size_field), the largest circumradius
};

std::vector<double> cube_corners(double s = 1) {
  std::vector<double> xyz;
  for (int i = 0; i < 8; ++i) xyz.insert(xyz.end(), {(i & 1) ? s : 0.0, (i & 2) ? s : 0.0, (i & 4) ? s : 0.0});
  return xyz;
}

std::vector<Input> inputs(bool smoke) {
  std::mt19937_64 rng(20261214);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Input> out;
  Input cube{smoke ? "cube + 100 random" : "cube + 1000 random", cube_corners()};
  for (int i = 0; i < (smoke ? 100 : 1000); ++i) cube.xyz.insert(cube.xyz.end(), {u(rng), u(rng), u(rng)});
  out.push_back(cube);
  Input box{"box, volume bound", cube_corners(), smoke ? 2e-3 : 2e-4};
  out.push_back(box);
  // The "box refined to a size bound" read as CGAL reads a size: the volume
  // bound above is TetGen's. About as many vertices as the volume bound gives.
  Input box_radius{"box, circumradius bound", cube_corners()};
  box_radius.max_radius = smoke ? 0.2 : 0.08;
  out.push_back(box_radius);
  Input graded{smoke ? "graded cluster (50)" : "graded cluster (800)", cube_corners()};
  for (int i = 0; i < (smoke ? 20 : 200); ++i) graded.xyz.insert(graded.xyz.end(), {u(rng), u(rng), u(rng)});
  std::normal_distribution<double> g(0, 0.03);
  for (int i = 0; i < (smoke ? 50 : 800); ++i) {
    double p[3];
    for (double& x : p) x = std::clamp(0.3 + g(rng), 0.0, 1.0);
    graded.xyz.insert(graded.xyz.end(), {p[0], p[1], p[2]});
  }
  out.push_back(graded);
  // Points on a sphere: nearly every hull vertex has hull edges at less than 90 degrees,
  // like the hull of any smooth surface sample.
  Input sphere{smoke ? "sphere hull (60, small angles)" : "sphere hull (400, small angles)", {}, 0, true};
  while (sphere.xyz.size() < 3 * static_cast<std::size_t>(smoke ? 60 : 400)) {
    const double p[3] = {2 * u(rng) - 1, 2 * u(rng) - 1, 2 * u(rng) - 1};
    const double len = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    if (len > 1 || len < 0.1) continue;
    for (double c : p) sphere.xyz.push_back(c / len);
  }
  out.push_back(sphere);
  return out;
}

struct Row {
  std::string input, method;
  double seconds = 0;
  std::size_t vertices = 0, tets = 0;
  double min_dih = 0, max_dih = 0, max_rho = 0, min_sigma = 0;
  std::string note;
};

void print(const Row& r) {
  std::printf("| %s | %s | %.3f | %zu | %zu | %.2f | %.2f | %.3f | %.4f | %s |\n", r.input.c_str(), r.method.c_str(), r.seconds,
              r.vertices, r.tets, r.min_dih, r.max_dih, r.max_rho, r.min_sigma, r.note.c_str());
  std::fflush(stdout);
}

// The median of t, which it sorts (so that front and back are the spread).
double median(std::vector<double>& t) {
  std::sort(t.begin(), t.end());
  const std::size_t n = t.size();
  return n % 2 ? t[n / 2] : 0.5 * (t[n / 2 - 1] + t[n / 2]);
}

Row quality_row(const std::vector<double>& pts, const std::vector<std::array<std::size_t, 4>>& tets) {
  Row r;
  r.vertices = pts.size() / 3;
  r.tets = tets.size();
  r.min_dih = 180, r.min_sigma = INFINITY;
  for (const auto& t : tets) {
    const sr::TetQuality q = sr::tet_quality(&pts[3 * t[0]], &pts[3 * t[1]], &pts[3 * t[2]], &pts[3 * t[3]]);
    r.min_dih = std::min(r.min_dih, q.min_dihedral * 180 / M_PI);
    r.max_dih = std::max(r.max_dih, q.max_dihedral * 180 / M_PI);
    r.max_rho = std::max(r.max_rho, q.rho);
    r.min_sigma = std::min(r.min_sigma, q.sigma);
  }
  return r;
}

// Runs tetgen on the points; false when it is not installed or fails.
bool run_tetgen(const Input& in, double rho, double angle, bool optimise, Row& row) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("snowglobe_bench_tetgen_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path node = dir / "in.node";
  {
    std::ofstream f(node);
    f.precision(17);
    f << in.xyz.size() / 3 << " 3 0 0\n";
    for (std::size_t i = 0; i < in.xyz.size() / 3; ++i)
      f << i + 1 << " " << in.xyz[3 * i] << " " << in.xyz[3 * i + 1] << " " << in.xyz[3 * i + 2] << "\n";
  }
  char q[64];
  if (angle > 0) std::snprintf(q, sizeof q, "-rq%g/%g", rho, angle);
  else std::snprintf(q, sizeof q, "-rq%g", rho);
  std::string refine = std::string("tetgen -Q ") + q + (in.max_volume > 0 ? "a" + std::to_string(in.max_volume) : "") +
                       (optimise ? "" : "O0") + " " + (dir / "in.1").string();
  const std::string cmd = "tetgen -Q " + node.string() + " > /dev/null 2>&1 && " + refine + " > /dev/null 2>&1";
  const auto t0 = std::chrono::steady_clock::now();
  const int rc = std::system(cmd.c_str());
  row.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (rc != 0) {
    fs::remove_all(dir);
    return false;
  }
  std::ifstream fn(dir / "in.2.node"), fe(dir / "in.2.ele");
  std::size_t n = 0, dim, attrs, marks;
  fn >> n >> dim >> attrs >> marks;
  std::vector<double> pts(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    std::size_t id;
    fn >> id >> pts[3 * i] >> pts[3 * i + 1] >> pts[3 * i + 2];
    for (std::size_t a = 0; a < attrs + marks; ++a) {
      double skip;
      fn >> skip;
    }
  }
  std::size_t m = 0, per, tattrs;
  fe >> m >> per >> tattrs;
  std::vector<std::array<std::size_t, 4>> tets(m);
  for (auto& t : tets) {
    std::size_t id;
    fe >> id >> t[0] >> t[1] >> t[2] >> t[3];
    for (auto& v : t) --v;  // 1-based
    for (std::size_t a = 0; a < tattrs + per - 4; ++a) {
      double skip;
      fe >> skip;
    }
  }
  fs::remove_all(dir);
  if (!fn && !fe) return false;
  const double s = row.seconds;
  row = quality_row(pts, tets);
  row.seconds = s;
  return true;
}

// The parameters of one row: the command line's, the input's volume bound.
sr::RefineParams row_params(const Input& in, sr::StrategyKind kind, double rho, double sigma, double min_dihedral,
                            int dihedral_retries, double gamma, double delta) {
  sr::RefineParams p;
  p.dihedral_retries = dihedral_retries;
  p.strategy = kind;
  p.rho_bar = rho;
  p.sigma_bar = sigma;
  p.min_dihedral_deg = min_dihedral;
  p.max_volume = in.max_volume;
  if (in.max_radius > 0) p.size_field = [h = in.max_radius](const double*) { return h; };
  p.gamma = gamma;
  p.delta = delta;
  return p;
}

// Interior Steiner points and boundary splits. Every strategy splits the boundary by
// the same encroachment rules, but how many splits it forces depends on where it puts
// its interior points.
std::pair<std::uint64_t, std::uint64_t> steiner_split(const sr::RefineStats& st) {
  const std::uint64_t boundary =
      st.by_branch[static_cast<int>(sr::Branch::SegmentSplit)] + st.by_branch[static_cast<int>(sr::Branch::FacetSplit)];
  return {st.steiner - boundary, boundary};
}

// The vertices every strategy ends with before it places a single point: the input and
// the boundary splits its vertices force. With no quality, sliver or volume bound no tet
// is poor and no strategy is ever asked for a point, so the floor is the same for all of
// them. Every refinement of the input starts with exactly these splits (the engine splits
// encroached boundary elements before it looks at a tet), so a strategy's choices act
// only on the vertices above the floor.
std::size_t vertex_floor(const Input& in) {
  sc::Delaunay dt;
  dt.insert_range(in.xyz);
  sr::RefineParams p;
  p.strategy = sr::StrategyKind::Circumcenter;
  p.rho_bar = std::numeric_limits<double>::infinity();
  p.sigma_bar = 0;
  return sr::refine(dt, p).quality.vertices;
}

// The mean, over the points placed for poor tets (not the boundary splits), of the
// distance to the nearest vertex before insertion over the processed tet's shortest
// edge: how far apart the strategy sets its interior points at the same rho_bar. (The
// circumcentre of a tet poor by its radius-edge ratio is R >= rho_bar l from every
// vertex: no vertex lies inside a Delaunay tet's circumsphere.)
double interior_spacing(const sr::EventLog& log) {
  double sum = 0;
  std::size_t n = 0;
  for (const sr::InsertionEvent& e : log)
    if (e.key > 0) sum += e.nearest / e.key, ++n;
  return n ? sum / static_cast<double>(n) : 0.0;
}

// The --vertex-ratio table; the number of rows that miss a bound (or exhaust the budget).
int vertex_ratio(const std::vector<double>& rhos, double sigma, double gamma, double delta, bool smoke,
                 const std::string& input_filter) {
  std::printf("Vertex counts, snow globe (distance) against circumcentre insertion; target: ratio <= 0.85\n");
  std::printf("floor: the input and the boundary splits its own vertices force, the same for every strategy;\n"
              "above floor: (snowglobe - floor) / (circumcenter - floor), and what the target asks of it;\n"
              "spacing: mean distance of an interior point to its nearest vertex over the processed tet's shortest edge\n\n");
  std::printf("| input | rho_bar | circumcenter vertices | snowglobe vertices | ratio | floor | above floor (target) | "
              "interior Steiner (sg / cc) | boundary splits (sg / cc) | spacing (sg / cc) | snowglobe seconds (event log on) | 0.85x |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  int failures = 0;
  for (const Input& in : inputs(smoke)) {
    if (in.name.find(input_filter) == std::string::npos) continue;
    const double floor = static_cast<double>(vertex_floor(in));
    for (double rho : rhos) {
      sr::RefineResult r[2];
      sr::EventLog log[2];
      double seconds = 0;
      for (int k = 0; k < 2; ++k) {
        sc::Delaunay dt;
        dt.insert_range(in.xyz);
        const auto kind = k == 0 ? sr::StrategyKind::Circumcenter : sr::StrategyKind::SnowGlobeDistance;
        r[k] = sr::refine(dt, row_params(in, kind, rho, sigma, 0, 0, gamma, delta), &log[k]);
        if (k == 1) seconds = r[k].stats.seconds;
        if ((r[k].quality.poor_rho && !in.small_angles) || r[k].budget_exhausted) ++failures;
      }
      const auto [ci, cb] = steiner_split(r[0].stats);
      const auto [si, sb] = steiner_split(r[1].stats);
      auto ratio = [](double a, double b) { return b > 0 ? a / b : 0.0; };
      const double cc = static_cast<double>(r[0].quality.vertices), sg = static_cast<double>(r[1].quality.vertices);
      const double v = ratio(sg, cc);
      std::printf("| %s | %g | %zu | %zu | %.3f | %.0f | %.3f (%.3f) | %llu / %llu = %.2f | %llu / %llu = %.2f | %.2f / %.2f | %.3f | %s |\n",
                  in.name.c_str(), rho, r[0].quality.vertices, r[1].quality.vertices, v, floor, ratio(sg - floor, cc - floor),
                  ratio(0.85 * cc - floor, cc - floor), static_cast<unsigned long long>(si),
                  static_cast<unsigned long long>(ci), ratio(static_cast<double>(si), static_cast<double>(ci)),
                  static_cast<unsigned long long>(sb), static_cast<unsigned long long>(cb),
                  ratio(static_cast<double>(sb), static_cast<double>(cb)), interior_spacing(log[1]), interior_spacing(log[0]),
                  seconds, v <= 0.85 ? "met" : "not met");
      std::fflush(stdout);
    }
  }
  return failures;
}

// The --targets table: issue 5's three targets for the snow globe (distance), checked
// together on each input at each rho_bar -- at most 0.85x circumcentre insertion's
// vertices at the same rho_bar; no dihedral angle below 10 degrees and none below
// TetGen's minimum on the same input (tetgen -q R, its default mesh optimisation),
// with no post-processing; at least 20,000 Steiner points per second (the median of
// `repeat` runs, refinement time) -- for the snow globe as it is, with the dihedral
// bound A, and with the bound and K retries. A target is a measurement here, not a
// failure: the exit status counts only missed quality bounds and exhausted budgets.
int targets(const std::vector<double>& rhos, double sigma, double angle, int retries, double gamma, double delta, int repeat,
            bool tetgen, bool smoke, const std::string& input_filter) {
  constexpr double kRatio = 0.85, kAngle = 10, kRate = 20000;
  std::printf("Issue 5's targets for the snow globe (distance), together: vertices <= %.2fx circumcentre insertion's at the "
              "same rho_bar; min dihedral >= %g deg and above tetgen -q R's (default optimisation) on the same input; "
              ">= %.0f Steiner points/s (median of %d run%s)%s\n\n",
              kRatio, kAngle, kRate, repeat, repeat > 1 ? "s" : "", smoke ? " (smoke inputs)" : "");
  std::printf("| input | rho_bar | snow globe | vertices (circumcentre) | ratio | min dihedral (tetgen's) | Steiner/s | "
              "<= 0.85x | dihedral | rate | all three |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  struct Variant {
    double min_dihedral;
    int dihedral_retries;
  };
  std::vector<Variant> variants{{0, 0}};
  if (angle > 0) {
    variants.push_back({angle, 0});
    if (retries > 0) variants.push_back({angle, retries});
  }
  int failures = 0;
  std::string summary;  // where some variant meets all three
  for (const Input& in : inputs(smoke)) {
    if (in.name.find(input_filter) == std::string::npos) continue;
    std::string met_at;
    for (double rho : rhos) {
      sc::Delaunay cdt;
      cdt.insert_range(in.xyz);
      const sr::RefineResult cc = sr::refine(cdt, row_params(in, sr::StrategyKind::Circumcenter, rho, sigma, 0, 0, gamma, delta));
      if ((cc.quality.poor_rho && !in.small_angles) || cc.budget_exhausted) ++failures;
      // TetGen has no circumradius bound; without it (or its run) only the 10 degrees count.
      Row tg;
      const bool have_tetgen = tetgen && in.max_radius == 0 && run_tetgen(in, rho, 0, true, tg);
      char tetgen_min[32] = "no tetgen";
      if (have_tetgen) std::snprintf(tetgen_min, sizeof tetgen_min, "%.2f", tg.min_dih);
      for (const Variant& v : variants) {
        sr::RefineResult r;
        std::vector<double> rates;
        for (int k = 0; k < repeat; ++k) {
          sc::Delaunay dt;
          dt.insert_range(in.xyz);
          r = sr::refine(dt, row_params(in, sr::StrategyKind::SnowGlobeDistance, rho, sigma, v.min_dihedral, v.dihedral_retries,
                                        gamma, delta));
          rates.push_back(static_cast<double>(r.stats.steiner) / std::max(1e-9, r.stats.seconds));
        }
        if (((r.quality.poor_rho || r.quality.small_dihedral) && !in.small_angles) || r.budget_exhausted) ++failures;
        const double rate = median(rates);
        const double ratio = static_cast<double>(r.quality.vertices) / static_cast<double>(cc.quality.vertices);
        const bool fewer = ratio <= kRatio;
        const bool angles = r.quality.min_dihedral_deg >= kAngle && (!have_tetgen || r.quality.min_dihedral_deg > tg.min_dih);
        const bool fast = rate >= kRate;
        char name[64] = "as it is";
        if (v.min_dihedral > 0)
          std::snprintf(name, sizeof name, "dihedral >= %g%s", v.min_dihedral,
                        v.dihedral_retries > 0 ? (", " + std::to_string(v.dihedral_retries) + " retries").c_str() : "");
        auto verdict = [](bool met) { return met ? "met" : "not met"; };
        std::printf("| %s | %g | %s | %zu (%zu) | %.3f | %.2f (%s) | %.0f | %s | %s | %s | %s |\n", in.name.c_str(), rho, name,
                    r.quality.vertices, cc.quality.vertices, ratio, r.quality.min_dihedral_deg, tetgen_min, rate, verdict(fewer),
                    verdict(angles), verdict(fast), verdict(fewer && angles && fast));
        std::fflush(stdout);
        if (fewer && angles && fast) {
          char at[64];
          std::snprintf(at, sizeof at, "%s%g (%s)", met_at.empty() ? "" : ", ", rho, name);
          met_at += at;
        }
      }
    }
    summary += "\n  " + in.name + ": " + (met_at.empty() ? std::string("at none of these rho_bar") : "at rho_bar " + met_at);
  }
  std::printf("\nAll three targets met together:%s\n", summary.c_str());
  return failures;
}

int run(int argc, char** argv) {
  const bool smoke = std::getenv("SNOWGLOBE_BENCH_SMOKE") != nullptr;
  const sr::RefineParams defaults;
  double rho = 1.4, sigma = 0.02, angle = 10, gamma = defaults.gamma, delta = defaults.delta;
  std::string only, input_filter;  // --input: the inputs whose name contains it
  bool tetgen = true;
  int repeat = smoke ? 1 : 3;
  int retries = 3;  // --dihedral-retries
  std::vector<double> ratio_rhos, target_rhos;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--rho" && i + 1 < argc) rho = std::atof(argv[++i]);
    else if (a == "--sigma" && i + 1 < argc) sigma = std::atof(argv[++i]);
    else if (a == "--min-dihedral" && i + 1 < argc) angle = std::atof(argv[++i]);
    else if (a == "--only" && i + 1 < argc) only = argv[++i];
    else if (a == "--input" && i + 1 < argc) input_filter = argv[++i];
    else if (a == "--gamma" && i + 1 < argc) gamma = std::atof(argv[++i]);
    else if (a == "--delta" && i + 1 < argc) delta = std::atof(argv[++i]);
    else if (a == "--no-tetgen") tetgen = false;
    else if (a == "--repeat" && i + 1 < argc) repeat = std::atoi(argv[++i]);
    else if (a == "--dihedral-retries" && i + 1 < argc) retries = std::atoi(argv[++i]);
    else if ((a == "--vertex-ratio" || a == "--targets") && i + 1 < argc) {
      std::stringstream list(argv[++i]);
      for (std::string item; std::getline(list, item, ',');)
        (a == "--targets" ? target_rhos : ratio_rhos).push_back(std::atof(item.c_str()));
    }
    else if (a.rfind("--benchmark", 0) == 0) continue;  // accepted for the common smoke command line
    else {
      std::fprintf(stderr, "usage: bench_refine [--rho R] [--sigma S] [--min-dihedral A] [--dihedral-retries K] [--gamma G] [--delta D] [--only STRATEGY] [--input TEXT] [--no-tetgen] [--repeat N]\n"
                           "       bench_refine --vertex-ratio R1,R2,... [--sigma S] [--gamma G] [--delta D] [--input TEXT]\n"
                           "       bench_refine --targets R1,R2,... [--sigma S] [--min-dihedral A] [--dihedral-retries K] [--gamma G] [--delta D] [--input TEXT] [--no-tetgen] [--repeat N]\n");
      return 2;
    }
  }
  if (retries < 0 || retries > 16) {  // RefineParams::dihedral_retries' range
    std::fprintf(stderr, "bench_refine: --dihedral-retries: %d is not in [0, 16]\n", retries);
    return 2;
  }
  for (const auto* list : {&ratio_rhos, &target_rhos})
    for (double r : *list)
      if (!(r > 0.62)) {  // sqrt(6)/4 ~ 0.612: no tet meets a smaller bound
        std::fprintf(stderr, "bench_refine: %s: bad rho_bar %g\n", list == &ratio_rhos ? "--vertex-ratio" : "--targets", r);
        return 2;
      }
  if (!ratio_rhos.empty() && !target_rhos.empty()) {
    std::fprintf(stderr, "bench_refine: --vertex-ratio and --targets are two tables: ask for one\n");
    return 2;
  }
  if (repeat < 1) {
    std::fprintf(stderr, "bench_refine: --repeat: need at least 1 run, got %d\n", repeat);
    return 2;
  }
  std::optional<sr::StrategyKind> only_kind;
  if (!only.empty()) {
    try {
      only_kind = sr::parse_strategy(only);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bench_refine: --only: %s\n", e.what());
      return 2;
    }
  }
  {
    // A filter that matches nothing would print an empty table and pass.
    bool any = false;
    std::string names;
    for (const Input& in : inputs(smoke)) {
      any = any || in.name.find(input_filter) != std::string::npos;
      names += (names.empty() ? "'" : ", '") + in.name + "'";
    }
    if (!any) {
      std::fprintf(stderr, "bench_refine: --input: no input's name contains '%s' (inputs: %s)\n", input_filter.c_str(), names.c_str());
      return 2;
    }
  }
  if (!ratio_rhos.empty()) return vertex_ratio(ratio_rhos, sigma, gamma, delta, smoke, input_filter) ? 1 : 0;
  if (!target_rhos.empty())
    return targets(target_rhos, sigma, angle, retries, gamma, delta, repeat, tetgen, smoke, input_filter) ? 1 : 0;
  std::printf("rho_bar %g, sigma_bar %g, dihedral bound %g deg (second rows), picking region min(R - %g l, %g R)%s; "
              "times: median of %d run%s\n\n",
              rho, sigma, angle, gamma, delta, smoke ? " (smoke inputs)" : "", repeat, repeat > 1 ? "s" : "");
  std::printf("| input | method | seconds | vertices | tets | min dihedral | max dihedral | max rho | min sigma | notes |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  struct Variant {
    sr::StrategyKind kind;
    double min_dihedral;
    int dihedral_retries = 0;
  };
  std::vector<Variant> variants;
  for (sr::StrategyKind k : {sr::StrategyKind::Circumcenter, sr::StrategyKind::OffCenter, sr::StrategyKind::LiTeng,
                             sr::StrategyKind::SnowGlobeDistance, sr::StrategyKind::SnowGlobeAngle})
    variants.push_back({k, 0});
  if (angle > 0)
    for (sr::StrategyKind k : {sr::StrategyKind::LiTeng, sr::StrategyKind::SnowGlobeDistance, sr::StrategyKind::SnowGlobeAngle})
      variants.push_back({k, angle});
  // The snow globe steering clear of small dihedral angles (RefineParams::dihedral_retries).
  if (angle > 0 && retries > 0) variants.push_back({sr::StrategyKind::SnowGlobeDistance, angle, retries});
  int failures = 0;
  for (const Input& in : inputs(smoke)) {
    if (in.name.find(input_filter) == std::string::npos) continue;
    for (const Variant& v : variants) {
      if (only_kind && v.kind != *only_kind) continue;
      // Every run is deterministic: the same mesh each time, only the clock differs.
      sr::RefineResult r;
      std::vector<double> wall, rates;
      for (int k = 0; k < repeat; ++k) {
        sc::Delaunay dt;
        const auto t0 = std::chrono::steady_clock::now();
        dt.insert_range(in.xyz);
        r = sr::refine(dt, row_params(in, v.kind, rho, sigma, v.min_dihedral, v.dihedral_retries, gamma, delta));
        wall.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        rates.push_back(static_cast<double>(r.stats.steiner) / std::max(1e-9, r.stats.seconds));
      }
      const double s = median(wall);
      const double rate = median(rates);
      char method[64];
      std::snprintf(method, sizeof method, v.min_dihedral > 0 ? "%s, dihedral >= %g" : "%s", sr::strategy_name(v.kind),
                    v.min_dihedral);
      if (v.dihedral_retries > 0)
        std::snprintf(method + std::strlen(method), sizeof method - std::strlen(method), ", %d %s", v.dihedral_retries,
                      v.dihedral_retries == 1 ? "retry" : "retries");
      Row row{in.name, method, s, r.quality.vertices, r.quality.tets, r.quality.min_dihedral_deg,
              r.quality.max_dihedral_deg, r.quality.max_rho, r.quality.min_sigma, ""};
      char note[300], spread[64] = "";
      if (repeat > 1) std::snprintf(spread, sizeof spread, " (median of %d: %.0f-%.0f)", repeat, rates.front(), rates.back());
      const bool missed = (r.quality.poor_rho || r.quality.small_dihedral) && !in.small_angles;
      // Where the Steiner points went: interior points and boundary splits.
      const auto [interior, on_boundary] = steiner_split(r.stats);
      std::snprintf(note, sizeof note, "%.0f Steiner/s%s, %llu interior + %llu boundary%s%s", rate, spread,
                    static_cast<unsigned long long>(interior), static_cast<unsigned long long>(on_boundary),
                    missed ? ", bound NOT met" : "", r.budget_exhausted ? ", budget exhausted" : "");
      if (in.small_angles) {
        const std::size_t len = std::strlen(note);
        std::snprintf(note + len, sizeof note - len, ", %zu tets with rho >= %g left at %llu acute vertices", r.quality.poor_rho, rho,
                      static_cast<unsigned long long>(r.stats.protected_vertices));
      }
      row.note = note;
      if (missed || r.budget_exhausted) ++failures;
      print(row);
    }
    if (tetgen && in.max_radius > 0) {
      std::printf("| %s | tetgen | not run: no circumradius bound (-a bounds volume) | | | | | | | |\n", in.name.c_str());
    } else if (tetgen) {
      for (double a : {0.0, angle}) {
        if (a == 0 && angle == 0) continue;
        for (bool optimise : {true, false}) {
          Row row;
          std::vector<double> wall;
          bool ran = true;
          for (int k = 0; k < repeat && ran; ++k)
            if ((ran = run_tetgen(in, rho, a, optimise, row))) wall.push_back(row.seconds);
          if (ran) {
            row.seconds = median(wall);
            char method[64];
            std::snprintf(method, sizeof method, "tetgen -q%g%s%s", rho, a > 0 ? ("/" + std::to_string(static_cast<int>(a))).c_str() : "",
                          optimise ? " (default optimisation)" : " -O0");
            row.input = in.name;
            row.method = method;
            row.note = "process time incl. I/O";
            if (repeat > 1) row.note += " (median of " + std::to_string(repeat) + ")";
            print(row);
          } else {
            std::printf("| %s | tetgen | not run (not installed?) | | | | | | | |\n", in.name.c_str());
          }
        }
      }
    }
  }
  return failures ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  // Parameters refine() refuses (a picking region that lets points come closer than the
  // shortest edge, say) are the command line's fault: say which, no abort.
  try {
    return run(argc, argv);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "bench_refine: %s\n", e.what());
    return 2;
  }
}
