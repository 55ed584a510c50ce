// Delaunay construction and removal: points per second and peak heap bytes per point,
// this kernel and CGAL's Delaunay_triangulation_3 (Exact_predicates_inexact_
// constructions_kernel, range insertion) side by side on identical points when CGAL is
// available. Targets (issue 3): at least CGAL's rate on 10^6 uniform points, at most
// 200 bytes per point. SNOWGLOBE_BENCH_SMOKE=1 shrinks every input 100x.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <malloc.h>
#include <new>
#include <random>
#include <vector>

#include <snowglobe/core/delaunay.hpp>

#ifdef SNOWGLOBE_HAVE_CGAL
#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#endif

// Heap accounting: every allocation of the process goes through here, so the peak
// bytes of a construction can be read off for both kernels alike.
namespace {
std::atomic<std::size_t> g_current{0}, g_peak{0};
void note_alloc(void* p) {
  if (!p) return;
  const std::size_t now = g_current += malloc_usable_size(p);
  std::size_t peak = g_peak.load();
  while (now > peak && !g_peak.compare_exchange_weak(peak, now)) {
  }
}
}  // namespace
void* operator new(std::size_t n) {
  void* p = std::malloc(n ? n : 1);
  if (!p) throw std::bad_alloc();
  note_alloc(p);
  return p;
}
void operator delete(void* p) noexcept {
  if (p) g_current -= malloc_usable_size(p);
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept { operator delete(p); }

namespace {

namespace sc = snowglobe::core;

enum Input { kUniform, kGrid, kSphere };

std::size_t scaled(std::size_t n) { return std::getenv("SNOWGLOBE_BENCH_SMOKE") ? std::max<std::size_t>(n / 100, 1000) : n; }

std::vector<double> make_input(Input kind, std::size_t n) {
  std::mt19937_64 g(12345 + n);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> xyz;
  xyz.reserve(3 * n);
  if (kind == kUniform) {
    for (std::size_t i = 0; i < 3 * n; ++i) xyz.push_back(u(g));
  } else if (kind == kGrid) {
    const int side = static_cast<int>(std::lround(std::cbrt(static_cast<double>(n))));
    for (int i = 0; i < side; ++i)
      for (int j = 0; j < side; ++j)
        for (int k = 0; k < side; ++k) xyz.insert(xyz.end(), {double(i), double(j), double(k)});
    // Shuffled, so the input order carries no locality.
    std::vector<std::size_t> perm(xyz.size() / 3);
    for (std::size_t i = 0; i < perm.size(); ++i) perm[i] = i;
    std::shuffle(perm.begin(), perm.end(), g);
    std::vector<double> shuffled;
    shuffled.reserve(xyz.size());
    for (std::size_t i : perm) shuffled.insert(shuffled.end(), &xyz[3 * i], &xyz[3 * i] + 3);
    xyz.swap(shuffled);
  } else {
    std::normal_distribution<double> nd;
    for (std::size_t i = 0; i < n; ++i) {
      const double x = nd(g), y = nd(g), z = nd(g), r = std::sqrt(x * x + y * y + z * z);
      xyz.insert(xyz.end(), {x / r, y / r, z / r});
    }
  }
  return xyz;
}

void counters(benchmark::State& state, std::size_t points, std::size_t peak_bytes, std::size_t tets) {
  state.counters["points_per_s"] = benchmark::Counter(static_cast<double>(points) * state.iterations(),
                                                      benchmark::Counter::kIsRate);
  state.counters["peak_B_per_pt"] = static_cast<double>(peak_bytes) / static_cast<double>(points);
  state.counters["tets_per_pt"] = static_cast<double>(tets) / static_cast<double>(points);
}

void snowglobe_construct(benchmark::State& state) {
  const auto kind = static_cast<Input>(state.range(0));
  const std::vector<double> xyz = make_input(kind, scaled(static_cast<std::size_t>(state.range(1))));
  const std::size_t n = xyz.size() / 3;
  std::size_t peak = 0, tets = 0;
  for (auto _ : state) {
    const std::size_t base = g_current.load();
    g_peak = base;
    {
      sc::Delaunay dt;
      dt.insert_range(xyz);
      tets = dt.num_finite_tets();
      benchmark::DoNotOptimize(tets);
    }
    peak = g_peak.load() - base;
  }
  counters(state, n, peak, tets);
}

void snowglobe_remove(benchmark::State& state) {
  const std::vector<double> xyz = make_input(kUniform, scaled(static_cast<std::size_t>(state.range(0))));
  const std::size_t n = xyz.size() / 3;
  std::vector<sc::VertexId> victims(n);
  for (std::size_t i = 0; i < n; ++i) victims[i] = static_cast<sc::VertexId>(i);
  std::shuffle(victims.begin(), victims.end(), std::mt19937_64(99));
  victims.resize(n / 10);
  for (auto _ : state) {
    state.PauseTiming();
    sc::Delaunay dt;
    dt.insert_range(xyz);
    state.ResumeTiming();
    for (sc::VertexId v : victims) dt.remove(v);
  }
  state.counters["removals_per_s"] =
      benchmark::Counter(static_cast<double>(victims.size()) * state.iterations(), benchmark::Counter::kIsRate);
}

#ifdef SNOWGLOBE_HAVE_CGAL
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using CgalDt = CGAL::Delaunay_triangulation_3<K>;

std::vector<K::Point_3> to_cgal(const std::vector<double>& xyz) {
  std::vector<K::Point_3> pts;
  pts.reserve(xyz.size() / 3);
  for (std::size_t i = 0; i < xyz.size(); i += 3) pts.emplace_back(xyz[i], xyz[i + 1], xyz[i + 2]);
  return pts;
}

void cgal_construct(benchmark::State& state) {
  const auto kind = static_cast<Input>(state.range(0));
  const auto pts = to_cgal(make_input(kind, scaled(static_cast<std::size_t>(state.range(1)))));
  std::size_t peak = 0, tets = 0;
  for (auto _ : state) {
    const std::size_t base = g_current.load();
    g_peak = base;
    {
      CgalDt dt(pts.begin(), pts.end());
      tets = dt.number_of_finite_cells();
      benchmark::DoNotOptimize(tets);
    }
    peak = g_peak.load() - base;
  }
  counters(state, pts.size(), peak, tets);
}

void cgal_remove(benchmark::State& state) {
  const auto pts = to_cgal(make_input(kUniform, scaled(static_cast<std::size_t>(state.range(0)))));
  for (auto _ : state) {
    state.PauseTiming();
    CgalDt dt(pts.begin(), pts.end());
    std::vector<CgalDt::Vertex_handle> handles;
    for (auto v : dt.finite_vertex_handles()) handles.push_back(v);
    std::shuffle(handles.begin(), handles.end(), std::mt19937_64(99));
    handles.resize(pts.size() / 10);
    state.ResumeTiming();
    for (auto v : handles) dt.remove(v);
  }
  state.counters["removals_per_s"] =
      benchmark::Counter(static_cast<double>(pts.size() / 10) * state.iterations(), benchmark::Counter::kIsRate);
}

// The shared machines swing by 15% and more between runs, so a ratio of two separate
// benchmarks is noise at the 1.0 target: this one alternates the two kernels on the
// same 10^6 uniform points (5 rounds, 2 in smoke mode) and reports each one's median
// rate and the median and range of the per-round ratios.
void paired_uniform(benchmark::State& state) {
  const std::vector<double> xyz = make_input(kUniform, scaled(1000000));
  const auto pts = to_cgal(xyz);
  const int rounds = std::getenv("SNOWGLOBE_BENCH_SMOKE") ? 2 : 5;
  std::vector<double> ours, theirs, ratio;
  for (auto _ : state) {
    for (int r = 0; r < rounds; ++r) {
      auto t0 = std::chrono::steady_clock::now();
      {
        sc::Delaunay dt;
        dt.insert_range(xyz);
        benchmark::DoNotOptimize(dt.num_finite_tets());
      }
      auto t1 = std::chrono::steady_clock::now();
      {
        CgalDt dt(pts.begin(), pts.end());
        benchmark::DoNotOptimize(dt.number_of_finite_cells());
      }
      auto t2 = std::chrono::steady_clock::now();
      const double n = static_cast<double>(pts.size());
      ours.push_back(n / std::chrono::duration<double>(t1 - t0).count());
      theirs.push_back(n / std::chrono::duration<double>(t2 - t1).count());
      ratio.push_back(ours.back() / theirs.back());
    }
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  state.counters["snowglobe_pts_per_s"] = median(ours);
  state.counters["cgal_pts_per_s"] = median(theirs);
  state.counters["ratio_median"] = median(ratio);
  state.counters["ratio_min"] = *std::min_element(ratio.begin(), ratio.end());
  state.counters["ratio_max"] = *std::max_element(ratio.begin(), ratio.end());
}
#endif

void inputs(benchmark::internal::Benchmark* b) {
  b->Args({kUniform, 100000})->Args({kUniform, 1000000})->Args({kGrid, 1000000})->Args({kSphere, 100000});
  b->ArgNames({"input", "n"})->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(1);
}

}  // namespace

// input: 0 uniform in the unit cube, 1 integer grid (shuffled), 2 on the unit sphere.
BENCHMARK(snowglobe_construct)->Apply(inputs);
#ifdef SNOWGLOBE_HAVE_CGAL
BENCHMARK(cgal_construct)->Apply(inputs);
#endif
BENCHMARK(snowglobe_remove)->Arg(100000)->Unit(benchmark::kMillisecond)->Iterations(1);
#ifdef SNOWGLOBE_HAVE_CGAL
BENCHMARK(paired_uniform)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(cgal_remove)->Arg(100000)->Unit(benchmark::kMillisecond)->Iterations(1);
#endif
BENCHMARK_MAIN();
