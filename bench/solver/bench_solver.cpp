// Solves per second of the certified optimizer on snow-globe-like instances (sites
// around the origin with their Delaunay tets as hints, snow globe and picking region,
// forbidden regions as lenses cut by slabs), pruned and brute force, with the share of
// combinations decided in double and the escalation rate. Targets (issue 4): pruned
// >= 20,000 typical solves/s (30-60 sites, 5-20 forbidden regions), >= 50x brute
// force, < 1% escalated. SNOWGLOBE_BENCH_SMOKE=1 uses tiny instances.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <random>

#include <snowglobe/core/delaunay.hpp>
#include <snowglobe/refine/refiner.hpp>
#include <snowglobe/refine/strategy.hpp>
#include <snowglobe/solver/kkt_enumerator.hpp>

namespace ss = snowglobe::solver;

namespace {

ss::Problem make_instance(int sites, int forbidden, unsigned seed) {
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  ss::Problem p;
  std::vector<double> xyz;
  while (static_cast<int>(p.sites().size()) < sites) {
    const ss::Vec3 s{u(g), u(g), u(g)};
    if (s[0] * s[0] + s[1] * s[1] + s[2] * s[2] > 1 || s[0] * s[0] + s[1] * s[1] + s[2] * s[2] < 0.09) continue;
    p.add_site(s);
    xyz.insert(xyz.end(), s.begin(), s.end());
  }
  snowglobe::core::Delaunay dt;
  dt.insert_range(xyz);
  dt.for_each_finite_tet([&](snowglobe::core::TetId t) {
    const auto* v = dt.vertices(t);
    p.add_delaunay_simplex({int(v[0]), int(v[1]), int(v[2]), int(v[3])});
  });
  // The picking ball strictly inside the globe: until 2026-12-15 they were internally
  // tangent (0.45 = 0.4 + 0.05), a degenerate pair whose tangent point every site's
  // combination with both spheres escalated to exact arithmetic (tangency is covered
  // by the tests; refinement's own instances escalate 0.3% of combinations).
  const int globe = p.add_ball({0.05, 0, 0}, 0.46), pick = p.add_ball({0, 0, 0}, 0.4);
  std::vector<int> all{p.inside(globe), p.inside(pick)};
  for (int f = 0; f < forbidden; ++f) {
    ss::Vec3 n{u(g), u(g), u(g)};
    const double len = std::hypot(n[0], n[1], n[2]);
    for (double& c : n) c /= len;
    const ss::Vec3 q{0.4 * u(g), 0.4 * u(g), 0.4 * u(g)};
    const double h = 0.1 + 0.1 * std::fabs(u(g)), r = 0.3 + 0.1 * std::fabs(u(g));
    all.push_back(p.negation(p.forbidden_region({q[0] + h * n[0], q[1] + h * n[1], q[2] + h * n[2]}, r,
                                                {q[0] - h * n[0], q[1] - h * n[1], q[2] - h * n[2]}, r, n,
                                                n[0] * q[0] + n[1] * q[1] + n[2] * q[2], 0.03)));
  }
  p.set_feasible_region(p.all_of(all));
  return p;
}

bool smoke() { return std::getenv("SNOWGLOBE_BENCH_SMOKE") != nullptr; }

template <ss::SolverResult (*Solve)(const ss::Problem&, const ss::SolverOptions&)>
void run(benchmark::State& state) {
  const int sites = smoke() ? 6 : static_cast<int>(state.range(0));
  const int forbidden = smoke() ? 1 : static_cast<int>(state.range(1));
  std::vector<ss::Problem> problems;
  for (unsigned s = 0; s < 8; ++s) problems.push_back(make_instance(sites, forbidden, 1000 + s));
  std::uint64_t combos = 0, in_double = 0, escalated = 0, solves = 0, boxes = 0;
  std::size_t i = 0;
  for (auto _ : state) {
    const ss::SolverResult r = Solve(problems[i++ % problems.size()], {});
    benchmark::DoNotOptimize(r.value_hi);
    combos += r.stats.combinations;
    in_double += r.stats.decided_in_double;
    escalated += r.stats.escalated;
    boxes += r.stats.boxes;
    ++solves;
  }
  state.counters["solves_per_s"] = benchmark::Counter(static_cast<double>(solves), benchmark::Counter::kIsRate);
  state.counters["combinations"] = static_cast<double>(combos) / static_cast<double>(solves);
  state.counters["boxes"] = static_cast<double>(boxes) / static_cast<double>(solves);
  state.counters["in_double_pct"] = 100.0 * static_cast<double>(in_double) / static_cast<double>(std::max<std::uint64_t>(1, combos));
  state.counters["escalated_pct"] = 100.0 * static_cast<double>(escalated) / static_cast<double>(std::max<std::uint64_t>(1, combos));
}

// The placement problems refinement itself poses: a recording strategy around the
// snow-globe one collects each poor tet's first placement problem (with forbidden
// regions; spindle-torus ones included) while the unit cube with random interior points
// is refined at rho_bar 1.4, sigma_bar 0.02. These are the "typical snow-globe
// instances" of issue 4, as the engine builds them.
class Recorder final : public snowglobe::refine::SteinerStrategy {
 public:
  explicit Recorder(std::vector<ss::Problem>& out)
      : inner_(snowglobe::refine::make_strategy(snowglobe::refine::StrategyKind::SnowGlobeDistance)), out_(out) {}
  const char* name() const noexcept override { return "recorder"; }
  bool removes_slivers() const noexcept override { return true; }
  snowglobe::refine::Placement place(const snowglobe::refine::StrategyContext& ctx,
                                     const snowglobe::refine::PoorTet& t) override {
    if (auto pp = snowglobe::refine::placement_problem(ctx.mesh, ctx.params, t, snowglobe::refine::PlacementObjective::Distance,
                                                       ctx.params.sigma_bar, true))
      out_.push_back(std::move(pp->problem));
    return inner_->place(ctx, t);
  }

 private:
  std::unique_ptr<snowglobe::refine::SteinerStrategy> inner_;
  std::vector<ss::Problem>& out_;
};

const std::vector<ss::Problem>& refinement_problems() {
  static const std::vector<ss::Problem> problems = [] {
    std::vector<ss::Problem> out;
    std::mt19937_64 g(2026);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<double> xyz;
    for (int c = 0; c < 8; ++c) xyz.insert(xyz.end(), {double(c & 1), double((c >> 1) & 1), double((c >> 2) & 1)});
    for (int i = 0; i < (smoke() ? 40 : 300); ++i) xyz.insert(xyz.end(), {u(g), u(g), u(g)});
    snowglobe::core::Delaunay dt;
    dt.insert_range(xyz);
    snowglobe::refine::RefineParams params;
    params.strategy = snowglobe::refine::StrategyKind::SnowGlobeDistance;
    Recorder recorder(out);
    snowglobe::refine::refine(dt, params, recorder);
    return out;
  }();
  return problems;
}

// range(0): 0 the problems without a torus, 1 the spindle-torus ones (solved with the
// refinement's own options, refine::placement_solver_options), 2 the same
// with the default options (answers exact unless a torus active set stays undecided).
void refinement_instances(benchmark::State& state) {
  const bool torus = state.range(0) >= 1;
  std::vector<const ss::Problem*> problems;
  for (const ss::Problem& p : refinement_problems())
    if (p.has_torus() == torus) problems.push_back(&p);
  if (problems.empty()) {
    state.SkipWithError("no such instances");
    return;
  }
  const ss::SolverOptions options = state.range(0) == 1 ? snowglobe::refine::placement_solver_options() : ss::SolverOptions{};
  std::uint64_t combos = 0, escalated = 0, solves = 0, boxes = 0, approximate = 0;
  double sites = 0, primitives = 0;
  std::size_t i = 0;
  for (auto _ : state) {
    const ss::Problem& p = *problems[i++ % problems.size()];
    const ss::SolverResult r = ss::solve_branch_and_bound(p, options);
    benchmark::DoNotOptimize(r.value_hi);
    combos += r.stats.combinations;
    escalated += r.stats.escalated;
    boxes += r.stats.boxes;
    approximate += r.approximate;
    sites += static_cast<double>(p.sites().size());
    primitives += static_cast<double>(p.primitives().size());
    ++solves;
  }
  const double n = static_cast<double>(solves);
  state.counters["solves_per_s"] = benchmark::Counter(n, benchmark::Counter::kIsRate);
  state.counters["instances"] = static_cast<double>(problems.size());
  state.counters["sites"] = sites / n;
  state.counters["primitives"] = primitives / n;
  state.counters["boxes"] = static_cast<double>(boxes) / n;
  state.counters["combinations"] = static_cast<double>(combos) / n;
  state.counters["escalated_pct"] = 100.0 * static_cast<double>(escalated) / static_cast<double>(std::max<std::uint64_t>(1, combos));
  state.counters["approximate_pct"] = 100.0 * static_cast<double>(approximate) / n;
}

}  // namespace

// Arguments: sites, forbidden regions.
BENCHMARK(run<ss::solve_pruned>)->Name("pruned")->Args({10, 2})->Args({30, 5})->Args({60, 20})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(run<ss::solve_branch_and_bound>)->Name("branch_and_bound")->Args({10, 2})->Args({30, 5})->Args({60, 20})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(run<ss::solve_brute_force>)->Name("brute_force")->Args({10, 2})->Args({30, 5})
    ->Unit(benchmark::kMillisecond)->Iterations(1);
// Last: building the recorded problems runs a refinement, and the synthetic rows measured
// after it varied by up to 30% between builds with equal instruction counts (heap layout).
BENCHMARK(refinement_instances)->ArgName("torus")->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
