// ns per call of orient3d and insphere: the naive double determinant, this library's
// filtered predicate and the GMP oracle, on random and on near-degenerate inputs.
// Targets (issue 2): filtered within 1.3x of naive on random inputs; on near-degenerate
// inputs at least 20x faster than the GMP oracle.
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <random>
#include <vector>

#include <snowglobe/predicates/insphere.hpp>
#include <snowglobe/predicates/naive.hpp>
#include <snowglobe/predicates/orient.hpp>
#include <snowglobe/predicates/stats.hpp>

#include "support/exact_oracle.hpp"

namespace sp = snowglobe::predicates;
namespace st = snowglobe::testing;

namespace {

using P = std::array<double, 3>;
constexpr std::size_t kSets = 4096;  // 5 points each

P nudge(P p, std::mt19937_64& g) {
  std::uniform_int_distribution<int> k(-3, 3);
  for (double& x : p)
    for (int i = k(g); i != 0; i += (i > 0 ? -1 : 1)) x = std::nextafter(x, i > 0 ? INFINITY : -INFINITY);
  return p;
}

// Random: uniform in the unit cube. Degenerate: four points a few ulps off a plane and
// five a few ulps off a sphere, so that the filter fails and the adaptive stages run.
std::vector<P> make_points(bool degenerate, bool sphere) {
  std::mt19937_64 g(degenerate ? 77 : 42);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<P> pts;
  pts.reserve(5 * kSets);
  for (std::size_t s = 0; s < kSets; ++s) {
    if (!degenerate) {
      for (int i = 0; i < 5; ++i) pts.push_back({u(g), u(g), u(g)});
    } else if (!sphere) {
      const P a{u(g), u(g), u(g)}, b{u(g), u(g), u(g)}, c{u(g), u(g), u(g)};
      pts.push_back(a);
      pts.push_back(b);
      pts.push_back(c);
      for (int i = 0; i < 2; ++i) {
        const double s1 = u(g), t1 = u(g);
        P d;
        for (int k = 0; k < 3; ++k) d[k] = a[k] + s1 * (b[k] - a[k]) + t1 * (c[k] - a[k]);
        pts.push_back(nudge(d, g));
      }
    } else {
      for (int i = 0; i < 5; ++i) {
        const double a = u(g) * 2, b = u(g) * 2, den = a * a + b * b + 1;
        pts.push_back(nudge({2 * a / den, 2 * b / den, (a * a + b * b - 1) / den}, g));
      }
    }
  }
  return pts;
}

const std::vector<P>& points(int kind) {
  static const std::vector<P> sets[3] = {make_points(false, false), make_points(true, false),
                                          make_points(true, true)};
  return sets[kind];
}

// Shares of calls that left the filter and that reached the exact stage D.
void report(benchmark::State& state) {
  const auto& st = sp::predicate_stats();
  const double n = static_cast<double>(state.iterations());
  state.SetItemsProcessed(state.iterations());
  state.counters["adaptive"] = static_cast<double>(st.orient3d_adaptive + st.insphere_adaptive) / n;
  state.counters["exact"] = static_cast<double>(st.exact_stage) / n;
  sp::reset_predicate_stats();
}

// Calls f on the first N points of q (N = 4: orient3d, 5: insphere).
template <std::size_t N, class F>
sp::Sign call(F f, const P* q) {
  if constexpr (N == 4) return f(q[0].data(), q[1].data(), q[2].data(), q[3].data());
  else return f(q[0].data(), q[1].data(), q[2].data(), q[3].data(), q[4].data());
}

// Independent calls over a point family (range(0): 0 random, 1 near-degenerate).
template <std::size_t N, class F>
void run(benchmark::State& state, F f) {
  const bool degenerate = state.range(0) != 0;
  const auto& p = points(degenerate ? (N == 4 ? 1 : 2) : 0);
  sp::reset_predicate_stats();
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(call<N>(f, &p[5 * i]));
    i = (i + 1) % kSets;
  }
  report(state);
}

// A dependent chain, as in a point-location walk: which input comes next depends on
// the previous sign, so calls cannot overlap and latency, not throughput, is measured.
template <std::size_t N, class F>
void run_chain(benchmark::State& state, F f) {
  const auto& p = points(0);
  sp::reset_predicate_stats();
  std::size_t i = 0;
  for (auto _ : state) {
    const sp::Sign s = call<N>(f, &p[5 * i]);
    i = (i * 5 + 1 + (s == sp::Sign::Positive)) % kSets;
    benchmark::DoNotOptimize(i);
  }
  report(state);
}

void orient3d_naive(benchmark::State& s) { run<4>(s, sp::naive::orient3d); }
void orient3d_naive_chain(benchmark::State& s) { run_chain<4>(s, sp::naive::orient3d); }
void orient3d_filtered_chain(benchmark::State& s) { run_chain<4>(s, sp::orient3d); }
void insphere_naive_chain(benchmark::State& s) { run_chain<5>(s, sp::naive::insphere); }
void insphere_filtered_chain(benchmark::State& s) { run_chain<5>(s, sp::insphere); }
void orient3d_filtered(benchmark::State& s) { run<4>(s, sp::orient3d); }
void orient3d_gmp(benchmark::State& s) { run<4>(s, st::oracle_orient3d); }
void insphere_naive(benchmark::State& s) { run<5>(s, sp::naive::insphere); }
void insphere_filtered(benchmark::State& s) { run<5>(s, sp::insphere); }
void insphere_gmp(benchmark::State& s) { run<5>(s, st::oracle_insphere); }

}  // namespace

// Argument 0: random inputs; 1: near-degenerate inputs.
BENCHMARK(orient3d_naive)->Arg(0)->Arg(1);
BENCHMARK(orient3d_filtered)->Arg(0)->Arg(1);
BENCHMARK(orient3d_gmp)->Arg(0)->Arg(1);
BENCHMARK(insphere_naive)->Arg(0)->Arg(1);
BENCHMARK(insphere_filtered)->Arg(0)->Arg(1);
BENCHMARK(insphere_gmp)->Arg(0)->Arg(1);
// Random inputs in a dependent chain (walk-like).
BENCHMARK(orient3d_naive_chain);
BENCHMARK(orient3d_filtered_chain);
BENCHMARK(insphere_naive_chain);
BENCHMARK(insphere_filtered_chain);
BENCHMARK_MAIN();
