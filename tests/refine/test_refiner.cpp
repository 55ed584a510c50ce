// The refinement engine (issue 5): termination, the quality bounds, Delaunay validity
// (after refinement, and after every insertion in a debug run), the picking-region and
// ordering properties read back from the event log, and the snow-globe placement
// against the brute-force optimizer.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <string>
#include <thread>
#include <vector>

#include <snowglobe/core/delaunay.hpp>
#include <snowglobe/core/point_io.hpp>
#include <snowglobe/core/validity.hpp>
#include <snowglobe/predicates/range.hpp>
#include <snowglobe/refine/construction.hpp>
#include <snowglobe/refine/refiner.hpp>
#include <snowglobe/refine/strategy.hpp>
#include <snowglobe/solver/kkt_enumerator.hpp>

#include "support/random.hpp"
#include "support/rotated_inputs.hpp"

namespace sc = snowglobe::core;
namespace sp = snowglobe::predicates;
namespace sr = snowglobe::refine;
namespace ss = snowglobe::solver;
namespace st = snowglobe::testing;

namespace {

// A box [0,sx]x[0,sy]x[0,sz] (its corners) and n random interior points.
std::vector<double> box_points(std::size_t n, std::uint64_t seed, double sx = 1, double sy = 1, double sz = 1) {
  std::vector<double> xyz;
  for (int i = 0; i < 8; ++i) {
    xyz.push_back((i & 1) ? sx : 0);
    xyz.push_back((i & 2) ? sy : 0);
    xyz.push_back((i & 4) ? sz : 0);
  }
  st::Rng rng(seed);
  for (std::size_t i = 0; i < n; ++i) {
    xyz.push_back(rng.uniform(0, sx));
    xyz.push_back(rng.uniform(0, sy));
    xyz.push_back(rng.uniform(0, sz));
  }
  return xyz;
}

// The flat boundary tets' share of the finite tets' volume.
double flat_volume_share(const sc::Delaunay& dt, const sr::RefineResult& r) {
  auto volume = [&](sc::TetId t) {
    const sc::VertexId* v = dt.vertices(t);
    return sr::tet_quality(dt.point(v[0]), dt.point(v[1]), dt.point(v[2]), dt.point(v[3])).volume;
  };
  double flat = 0, total = 0;
  dt.for_each_finite_tet([&](sc::TetId t) { total += volume(t); });
  for (sc::TetId t : r.flat_boundary_tets) flat += volume(t);
  return flat / total;
}

bool is_picking_branch(sr::Branch b) {
  return b == sr::Branch::PickingRandom || b == sr::Branch::PickingBestRandom || b == sr::Branch::SnowGlobe ||
         b == sr::Branch::SnowGlobeRelaxed || b == sr::Branch::SnowGlobeUnforbidden || b == sr::Branch::Torus;
}

// The event-log properties of issue 5.
void check_log(const sr::EventLog& log, const sr::RefineParams& params) {
  // Picking region: a point placed in it is at least gamma * l from every vertex.
  std::size_t picked = 0;
  for (const sr::InsertionEvent& e : log) {
    if (!is_picking_branch(e.branch)) continue;
    ++picked;
    ASSERT_GE(e.nearest, params.gamma * e.key * (1 - 1e-9)) << "vertex " << e.vertex << " (" << sr::branch_name(e.branch)
                                                             << ") is closer than the shortest edge";
  }
  // Ordering: the queue is a min-heap on the shortest edge, so each processed key is at
  // least the smaller of the previous processed key and every key queued since.
  double floor = std::numeric_limits<double>::infinity();  // min(previous key, keys pushed since)
  bool first = true;
  for (const sr::InsertionEvent& e : log) {
    const bool tet_event = e.branch != sr::Branch::SegmentSplit && e.branch != sr::Branch::FacetSplit;
    if (tet_event) {
      if (!first) {
        ASSERT_GE(e.key, floor) << "vertex " << e.vertex << " processed out of queue order";
      }
      first = false;
      floor = e.key;
    }
    floor = std::min(floor, e.min_pushed_key);
  }
  if (params.strategy != sr::StrategyKind::Circumcenter && params.strategy != sr::StrategyKind::OffCenter) {
    EXPECT_GT(picked, 0u);
  }
}

void check_inside_box(const sc::Delaunay& dt, double sx, double sy, double sz) {
  for (sc::VertexId v = 0; v < dt.vertex_capacity(); ++v) {
    if (!dt.in_mesh(v)) continue;
    const double* p = dt.point(v);
    ASSERT_TRUE(p[0] >= 0 && p[0] <= sx && p[1] >= 0 && p[1] <= sy && p[2] >= 0 && p[2] <= sz)
        << "vertex " << v << " left the domain: " << p[0] << " " << p[1] << " " << p[2];
  }
}

// RefineResult::boundary_faces of a refined box [0,sx]x[0,sy]x[0,sz]: a closed surface
// (each directed edge once and its reverse once), every face counterclockwise seen from
// outside, the faces of one marker on one face plane of the box, six markers, and each
// marker's area that face's.
void check_box_boundary(const sc::Delaunay& dt, const sr::RefineResult& r, double sx, double sy, double sz) {
  const double size[3] = {sx, sy, sz}, centre[3] = {sx / 2, sy / 2, sz / 2};
  std::map<std::pair<sc::VertexId, sc::VertexId>, int> edges;
  std::map<int, double> area;
  std::map<int, std::pair<int, double>> plane;  // marker -> (axis, coordinate)
  for (const sc::FaceRecord& f : r.boundary_faces) {
    const double *a = dt.point(f.v[0]), *b = dt.point(f.v[1]), *c = dt.point(f.v[2]);
    double u[3], w[3], g[3];
    for (int k = 0; k < 3; ++k) u[k] = b[k] - a[k], w[k] = c[k] - a[k], g[k] = (a[k] + b[k] + c[k]) / 3 - centre[k];
    const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    ASSERT_GT(n[0] * g[0] + n[1] * g[1] + n[2] * g[2], 0) << "boundary face " << f.v[0] << " " << f.v[1] << " " << f.v[2] << " turns inwards";
    area[f.marker] += 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    // The face's plane: the axis its normal follows.
    int axis = 0;
    for (int k = 1; k < 3; ++k)
      if (std::fabs(n[k]) > std::fabs(n[axis])) axis = k;
    const double value = n[axis] > 0 ? size[axis] : 0.0;
    for (const double* p : {a, b, c})
      ASSERT_NEAR(p[axis], value, 1e-12 * size[axis]) << "boundary face off the box's face " << "xyz"[axis] << " = " << value;
    const auto [it, fresh] = plane.insert({f.marker, {axis, value}});
    ASSERT_TRUE(fresh || it->second == std::make_pair(axis, value)) << "marker " << f.marker << " on two planes";
    for (int i = 0; i < 3; ++i) ++edges[{f.v[static_cast<std::size_t>(i)], f.v[static_cast<std::size_t>((i + 1) % 3)]}];
  }
  for (const auto& [e, n] : edges) {
    ASSERT_EQ(n, 1) << "directed boundary edge " << e.first << "-" << e.second << " " << n << " times";
    ASSERT_EQ(edges.count({e.second, e.first}), 1u) << "boundary edge " << e.first << "-" << e.second << " has one side";
  }
  ASSERT_EQ(area.size(), 6u);
  for (const auto& [marker, a] : area) {
    EXPECT_GE(marker, 1);
    const int axis = plane[marker].first;
    EXPECT_NEAR(a, size[(axis + 1) % 3] * size[(axis + 2) % 3], 1e-9) << "marker " << marker;
  }
}

struct Case {
  sr::StrategyKind strategy;
  double rho;
  std::size_t points;
};

class EveryStrategy : public ::testing::TestWithParam<Case> {};

}  // namespace

TEST_P(EveryStrategy, MeetsTheBoundsAndStaysDelaunay) {
  const Case c = GetParam();
  const std::uint64_t seed = st::test_seed(11);
  sc::Delaunay dt;
  dt.insert_range(box_points(static_cast<std::size_t>(st::scaled(static_cast<long>(c.points))), seed));
  sr::RefineParams params;
  params.strategy = c.strategy;
  params.rho_bar = c.rho;
  params.sigma_bar = 0.02;
  sr::EventLog log;
  const sr::RefineResult r = sr::refine(dt, params, &log);
  ASSERT_FALSE(r.budget_exhausted);
  EXPECT_GT(r.stats.steiner, 0u);
  EXPECT_EQ(r.quality.poor_rho, 0u) << "max rho " << r.quality.max_rho;
  const bool removes_slivers = c.strategy != sr::StrategyKind::Circumcenter && c.strategy != sr::StrategyKind::OffCenter;
  if (removes_slivers) {
    EXPECT_EQ(r.quality.slivers, 0u) << "min sigma " << r.quality.min_sigma;
  }
  EXPECT_EQ(r.stats.boundary_splits_refused, 0u);
  EXPECT_EQ(r.stats.unfixable, 0u);
  EXPECT_EQ(log.size(), r.stats.steiner);
  std::uint64_t rejected = 0;
  for (std::uint64_t n : r.stats.rejected_by_branch) rejected += n;
  EXPECT_EQ(rejected, r.stats.rejected_outside + r.stats.rejected_encroaching) << "every rejection has its branch";
  const sc::ValidityReport report = sc::check_validity(dt);
  ASSERT_TRUE(report.valid()) << report.summary();
  check_inside_box(dt, 1, 1, 1);
  check_box_boundary(dt, r, 1, 1, 1);
  EXPECT_EQ(r.stats.boundary_unpaired_edges, 0u);
  EXPECT_LT(std::fabs(r.stats.boundary_area_excess), 1e-12) << "the unit cube's boundary has area 6";
  check_log(log, params);
}

INSTANTIATE_TEST_SUITE_P(Cube, EveryStrategy,
                         ::testing::Values(Case{sr::StrategyKind::Circumcenter, 1.2, 400},
                                           Case{sr::StrategyKind::OffCenter, 1.2, 400},
                                           Case{sr::StrategyKind::LiTeng, 1.4, 200},
                                           Case{sr::StrategyKind::SnowGlobeDistance, 1.6, 30},
                                           Case{sr::StrategyKind::SnowGlobeAngle, 1.6, 30}),
                         [](const ::testing::TestParamInfo<Case>& param_info) {
                           std::string name = sr::strategy_name(param_info.param.strategy);
                           std::replace(name.begin(), name.end(), '-', '_');
                           return name;
                         });

TEST(Refiner, ValidAfterEveryInsertionInDebugMode) {
  for (sr::StrategyKind k : {sr::StrategyKind::Circumcenter, sr::StrategyKind::SnowGlobeDistance}) {
    sc::Delaunay dt;
    dt.insert_range(box_points(10, st::test_seed(5)));
    sr::RefineParams params;
    params.strategy = k;
    params.rho_bar = 2.0;
    params.debug_checks = true;  // the kernel throws std::logic_error on the first invalid state
    const sr::RefineResult r = sr::refine(dt, params);
    EXPECT_FALSE(r.budget_exhausted);
    EXPECT_EQ(r.quality.poor_rho, 0u);
    EXPECT_GT(r.stats.steiner, 0u);
  }
}

TEST(Refiner, Deterministic) {
  std::vector<std::size_t> sizes;
  for (int run = 0; run < 2; ++run) {
    sc::Delaunay dt;
    dt.insert_range(box_points(100, 3));
    sr::RefineParams params;
    params.strategy = sr::StrategyKind::LiTeng;
    const sr::RefineResult r = sr::refine(dt, params);
    sizes.push_back(r.quality.tets);
    sizes.push_back(r.quality.vertices);
  }
  EXPECT_EQ(sizes[0], sizes[2]);
  EXPECT_EQ(sizes[1], sizes[3]);
}

// The progress report: once before the first insertion, with the domain known, then
// every progress_interval insertions with the statistics so far; false stops the run
// there, the mesh valid and the summary complete. It changes nothing else: the mesh is
// the one refined without it.
TEST(Refiner, ProgressReportsAndStops) {
  const std::vector<double> pts = box_points(100, 3);
  sc::Delaunay plain;
  plain.insert_range(pts);
  const sr::RefineResult whole = sr::refine(plain, sr::RefineParams{});
  ASSERT_GT(whole.stats.steiner, 1000u);

  sc::Delaunay dt;
  dt.insert_range(pts);
  sr::RefineParams params;
  params.progress_interval = 250;
  std::vector<std::uint64_t> seen;
  params.progress = [&](const sr::RefineStats& st) {
    if (seen.empty()) {
      EXPECT_EQ(st.steiner, 0u);
      EXPECT_EQ(st.facets, 6u) << "the domain is known at the first call";
      EXPECT_EQ(st.segments, 12u);
    } else {
      EXPECT_GE(st.steiner, seen.back() + params.progress_interval);
      EXPECT_LT(st.steiner, seen.back() + params.progress_interval + 2) << "(a boundary split may come with its insertion)";
      EXPECT_GE(st.seconds, 0.0);
    }
    seen.push_back(st.steiner);
    return true;
  };
  const sr::RefineResult r = sr::refine(dt, params);
  EXPECT_FALSE(r.stopped);
  EXPECT_EQ(r.stats.steiner, whole.stats.steiner);
  EXPECT_EQ(r.quality.tets, whole.quality.tets);
  EXPECT_EQ(seen.size(), 1 + whole.stats.steiner / params.progress_interval);

  // Stopped at the third report.
  sc::Delaunay part;
  part.insert_range(pts);
  int calls = 0;
  params.progress = [&](const sr::RefineStats&) { return ++calls < 3; };
  const sr::RefineResult s = sr::refine(part, params);
  EXPECT_TRUE(s.stopped);
  EXPECT_FALSE(s.budget_exhausted);
  EXPECT_EQ(calls, 3);
  EXPECT_GE(s.stats.steiner, 2 * params.progress_interval);
  EXPECT_LT(s.stats.steiner, 2 * params.progress_interval + 2);
  EXPECT_TRUE(sc::check_validity(part).valid());
  EXPECT_EQ(s.quality.vertices, part.num_vertices());
  EXPECT_GT(s.quality.poor_rho, 0u) << "stopped before the bounds were met";

  // A zero budget still reports the domain, once; a zero interval is refused.
  sc::Delaunay none;
  none.insert_range(pts);
  params.max_steiner = 0;
  calls = 0;
  params.progress = [&](const sr::RefineStats& st) { return ++calls, st.facets == 6; };
  EXPECT_TRUE(sr::refine(none, params).budget_exhausted);
  EXPECT_EQ(calls, 1);
  params.progress_interval = 0;
  EXPECT_THROW(sr::refine(none, params), std::invalid_argument);
}

// describe_domain reads the domain refine() would, and leaves the mesh as it is: on a
// face grid rotated about three axes (faces of many exactly planar pieces, which
// tolerance 0 keeps apart), for several tolerances.
TEST(Refiner, DescribeDomainIsRefinesDomain) {
  std::vector<int> faces;
  std::vector<double> xyz = st::cube_face_grid(6, faces);
  st::rotate(xyz, 0.3, 0.5, 0.7);
  for (const double t : {0.0, 1e-14, 1e-8}) {
    sc::Delaunay dt;
    dt.insert_range(xyz);
    sr::RefineParams params;
    params.coplanar_tolerance = t;
    const std::size_t tets = dt.num_finite_tets();
    const sr::RefineStats d = sr::describe_domain(dt, params);
    EXPECT_EQ(dt.num_finite_tets(), tets);
    params.max_steiner = 0;
    const sr::RefineStats r = sr::refine(dt, params).stats;
    std::printf("tolerance %g: %llu facets of %llu pieces, %llu flat folds\n", t,
                static_cast<unsigned long long>(d.facets), static_cast<unsigned long long>(d.facet_pieces),
                static_cast<unsigned long long>(d.flat_folds));
    EXPECT_EQ(d.facets, r.facets);
    EXPECT_EQ(d.facet_pieces, r.facet_pieces);
    EXPECT_EQ(d.segments, r.segments);
    EXPECT_EQ(d.flat_folds, r.flat_folds);
    EXPECT_EQ(d.fold_distance, r.fold_distance);
    EXPECT_EQ(d.coplanar_tolerance, r.coplanar_tolerance);
    EXPECT_EQ(d.points_put_on_facets, r.points_put_on_facets);
    EXPECT_EQ(d.protected_vertices, r.protected_vertices);
    EXPECT_EQ(d.steiner, 0u);
    if (t > 0) {
      EXPECT_EQ(d.facets, 6u);
    } else {
      EXPECT_GT(d.facets, 6u) << "each exactly planar piece a facet";
    }
  }
}

// The floor bench_refine --vertex-ratio reports: with no bound at all no tet is poor, and
// what is left is the boundary splits the input's own vertices force. Every refinement
// of that input, whatever its strategy and bounds, must begin with exactly those splits
// at the same points (the engine splits encroached boundary elements before it looks at
// a tet), so no strategy can end below that floor.
TEST(Refiner, EveryRefinementStartsWithTheFloorSplits) {
  const std::uint64_t seed = st::test_seed(31);
  const std::vector<double> pts = box_points(150, seed);
  sr::RefineParams none;
  none.strategy = sr::StrategyKind::Circumcenter;
  none.rho_bar = std::numeric_limits<double>::infinity();
  none.sigma_bar = 0;
  sr::EventLog floor_log;
  {
    sc::Delaunay dt;
    dt.insert_range(pts);
    const sr::RefineResult r = sr::refine(dt, none, &floor_log);
    ASSERT_EQ(r.stats.tets_processed, 0u);
  }
  const std::size_t floor_vertices = pts.size() / 3 + floor_log.size();
  std::printf("seed %llu: %zu boundary splits in the floor\n", static_cast<unsigned long long>(seed), floor_log.size());
  ASSERT_GE(floor_log.size(), 20u);
  for (const sr::InsertionEvent& e : floor_log)
    ASSERT_TRUE(e.branch == sr::Branch::SegmentSplit || e.branch == sr::Branch::FacetSplit) << sr::branch_name(e.branch);
  for (const sr::StrategyKind kind : {sr::StrategyKind::Circumcenter, sr::StrategyKind::SnowGlobeDistance, sr::StrategyKind::LiTeng}) {
    for (const double rho : {1.2, 2.0}) {
      sr::RefineParams params;
      params.strategy = kind;
      params.rho_bar = rho;
      sc::Delaunay dt;
      dt.insert_range(pts);
      sr::EventLog log;
      const sr::RefineResult r = sr::refine(dt, params, &log);
      ASSERT_GT(log.size(), floor_log.size());
      for (std::size_t i = 0; i < floor_log.size(); ++i) {
        ASSERT_EQ(log[i].branch, floor_log[i].branch) << "event " << i << ", strategy " << static_cast<int>(kind) << ", rho_bar " << rho;
        ASSERT_EQ(log[i].point, floor_log[i].point) << "event " << i << ", strategy " << static_cast<int>(kind) << ", rho_bar " << rho;
      }
      EXPECT_GT(r.quality.vertices, floor_vertices);
    }
  }
}

TEST(Refiner, MaximumVolumeAndSizeField) {
  sc::Delaunay dt;
  dt.insert_range(box_points(0, 1, 2, 1, 1));
  sr::RefineParams params;
  params.strategy = sr::StrategyKind::Circumcenter;
  params.max_volume = 0.002;
  sr::RefineResult r = sr::refine(dt, params);
  ASSERT_FALSE(r.budget_exhausted);
  dt.for_each_finite_tet([&](sc::TetId t) {
    const sc::VertexId* v = dt.vertices(t);
    const sr::TetQuality q = sr::tet_quality(dt.point(v[0]), dt.point(v[1]), dt.point(v[2]), dt.point(v[3]));
    EXPECT_LE(q.volume, params.max_volume);
  });
  EXPECT_EQ(r.quality.too_large, 0u);
  check_inside_box(dt, 2, 1, 1);
  check_box_boundary(dt, r, 2, 1, 1);
  // The report counts the tets above the bound, checked on the unrefined box (its
  // tets, volume 1/3 each or so, against a bound refinement never saw).
  sc::Delaunay coarse;
  coarse.insert_range(box_points(0, 1, 2, 1, 1));
  sr::RefineParams tight = params;
  tight.max_volume = 0.01;
  std::size_t above = 0;
  coarse.for_each_finite_tet([&](sc::TetId t) {
    const sc::VertexId* v = coarse.vertices(t);
    above += sr::tet_quality(coarse.point(v[0]), coarse.point(v[1]), coarse.point(v[2]), coarse.point(v[3])).volume > 0.01;
  });
  EXPECT_GT(above, 0u);
  EXPECT_EQ(sr::measure_quality(coarse, tight).too_large, above);
  sr::RefineParams fine;
  fine.size_field = [](const double*) { return 0.01; };  // below every coarse tet's circumradius
  const sr::FinalQuality fq = sr::measure_quality(coarse, fine);
  EXPECT_EQ(fq.too_large, fq.tets);

  // A graded size field: fine near the origin.
  sc::Delaunay graded;
  graded.insert_range(box_points(0, 1));
  sr::RefineParams p2;
  p2.strategy = sr::StrategyKind::OffCenter;
  p2.size_field = [](const double* x) { return 0.05 + 0.3 * std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]); };
  r = sr::refine(graded, p2);
  ASSERT_FALSE(r.budget_exhausted);
  EXPECT_EQ(r.quality.poor_rho, 0u);
  graded.for_each_finite_tet([&](sc::TetId t) {
    const sc::VertexId* v = graded.vertices(t);
    double c[3];
    ASSERT_TRUE(sr::circumcenter(graded.point(v[0]), graded.point(v[1]), graded.point(v[2]), graded.point(v[3]), c));
    const double R = std::sqrt((c[0] - graded.point(v[0])[0]) * (c[0] - graded.point(v[0])[0]) +
                               (c[1] - graded.point(v[0])[1]) * (c[1] - graded.point(v[0])[1]) +
                               (c[2] - graded.point(v[0])[2]) * (c[2] - graded.point(v[0])[2]));
    EXPECT_LE(R, p2.size_field(c) * (1 + 1e-12));
  });
  EXPECT_TRUE(sc::check_validity(graded).valid());
  EXPECT_EQ(r.quality.too_large, 0u);
  // A size field that is 0 somewhere would refine there without end, and NaN would be
  // ignored: either is an error naming the point, the mesh left valid. +inf bounds nothing.
  for (double bad : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN()}) {
    sc::Delaunay cut;
    cut.insert_range(box_points(20, 3));
    sr::RefineParams p3;
    p3.debug_checks = true;
    p3.size_field = [bad](const double* x) { return x[0] > 0.5 ? bad : 0.3; };
    try {
      sr::refine(cut, p3);
      ADD_FAILURE() << "size field " << bad << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("size_field returned"), std::string::npos) << e.what();
    }
    EXPECT_TRUE(sc::check_validity(cut).valid());
  }
  sc::Delaunay unbounded;
  unbounded.insert_range(box_points(20, 3));
  sr::RefineParams p4;
  p4.size_field = [](const double*) { return std::numeric_limits<double>::infinity(); };
  EXPECT_EQ(sr::refine(unbounded, p4).quality.poor_rho, 0u);
}

TEST(Refiner, DegenerateLatticeInput) {
  // A 5x5x5 lattice: every cell cospherical, resolved by the perturbation.
  std::vector<double> xyz;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j)
      for (int k = 0; k < 5; ++k) xyz.insert(xyz.end(), {i * 0.25, j * 0.25, k * 0.25});
  for (sr::StrategyKind kind : {sr::StrategyKind::Circumcenter, sr::StrategyKind::SnowGlobeDistance}) {
    sc::Delaunay dt;
    dt.insert_range(xyz);
    sr::RefineParams params;
    params.strategy = kind;
    params.rho_bar = 1.5;
    const sr::RefineResult r = sr::refine(dt, params);
    EXPECT_FALSE(r.budget_exhausted);
    EXPECT_EQ(r.quality.poor_rho, 0u);
    EXPECT_TRUE(sc::check_validity(dt).valid());
    check_inside_box(dt, 1, 1, 1);
  }
}

// Nothing in the engine, the strategies or the solver may depend on the units: scaled by
// a power of two (exact in binary floating point), the same input refines to the same
// mesh scaled, vertex for vertex. An absolute tolerance anywhere would break this, and
// so did the solver's double filter at 2^150 (overflow) and 2^-100 (underflow) before it
// took such problems to unit size: the snow globe's optimum moved by an ulp and the
// meshes parted.
TEST(Refiner, ScalingByAPowerOfTwoGivesTheSameMeshScaled) {
  const std::uint64_t seed = st::test_seed(21);
  const std::vector<double> unit = box_points(static_cast<std::size_t>(st::scaled(40)), seed);
  for (sr::StrategyKind kind : {sr::StrategyKind::Circumcenter, sr::StrategyKind::OffCenter, sr::StrategyKind::LiTeng,
                                sr::StrategyKind::SnowGlobeDistance, sr::StrategyKind::SnowGlobeAngle}) {
    sr::RefineParams params;
    params.strategy = kind;
    params.rho_bar = 1.4;
    sc::Delaunay base;
    base.insert_range(unit);
    const sr::RefineResult r0 = sr::refine(base, params);
    // 179: the box's corners at 2^179, next to the top of the predicates' range (2^180),
    // where degree-6 forms overflow doubles unless scaled (a box there did not end).
    for (int e : {-100, -60, 60, 150, 179}) {
      std::vector<double> xyz = unit;
      for (double& x : xyz) x = std::ldexp(x, e);
      sc::Delaunay dt;
      dt.insert_range(xyz);
      sr::RefineParams scaled = params;
      const sr::RefineResult r = sr::refine(dt, scaled);
      ASSERT_EQ(dt.vertex_capacity(), base.vertex_capacity()) << sr::strategy_name(kind) << " scaled by 2^" << e;
      ASSERT_EQ(dt.num_finite_tets(), base.num_finite_tets()) << sr::strategy_name(kind) << " scaled by 2^" << e;
      EXPECT_EQ(r.stats.steiner, r0.stats.steiner);
      for (sc::VertexId v = 0; v < dt.vertex_capacity(); ++v) {
        ASSERT_EQ(dt.in_mesh(v), base.in_mesh(v));
        if (!dt.in_mesh(v)) continue;
        for (int k = 0; k < 3; ++k)
          ASSERT_EQ(dt.point(v)[k], std::ldexp(base.point(v)[k], e))
              << sr::strategy_name(kind) << " scaled by 2^" << e << ": vertex " << v << " moved (seed " << seed << ")";
      }
    }
  }
}

// A 1 x 1 x 1e-9 slab is flat within the default coplanarity tolerance: one facet, every
// tet on it. Refining it is an error (the mesh untouched), not an empty domain that meets
// every bound; with a tolerance below its thickness it is a domain again.
// The tolerance applied is the one asked for unless the coordinates' precision raises
// it: computed as (tolerance * diagonal) / diagonal it came out an ulp above 1e-7 on a
// unit cube, and the summary said it was raised to 16 ulps of the coordinates.
TEST(Refiner, ToleranceAppliedIsTheOneAskedForUnlessRaised) {
  for (const double t : {1e-8, 1e-7, 3e-8, 1e-6, 1e-12}) {
    sc::Delaunay dt;
    dt.insert_range(box_points(20, 7));
    sr::RefineParams params;
    params.coplanar_tolerance = t;
    params.max_steiner = 0;
    EXPECT_EQ(sr::refine(dt, params).stats.coplanar_tolerance, t);
  }
  // Raised: a unit box at 2^30 from the origin (an ulp there is 2^-22).
  std::vector<double> far = box_points(20, 7);
  for (double& x : far) x += 1 << 30;
  sc::Delaunay dt;
  dt.insert_range(far);
  sr::RefineParams params;
  params.max_steiner = 0;
  EXPECT_GT(sr::refine(dt, params).stats.coplanar_tolerance, 1e-8);
}

TEST(Refiner, HullFlatWithinTheToleranceIsAnError) {
  std::vector<double> xyz = box_points(0, 1, 1, 1, 1e-9);
  xyz.insert(xyz.end(), {0.25, 0.5, 5e-10, 0.75, 0.25, 2e-10, 0.5, 0.75, 7e-10});
  sc::Delaunay dt;
  dt.insert_range(xyz);
  const std::size_t tets = dt.num_finite_tets();
  sr::RefineParams params;
  try {
    sr::refine(dt, params);
    FAIL() << "a flat hull was refined";
  } catch (const sc::DegenerateInputError& e) {
    EXPECT_NE(std::string(e.what()).find("flat within the coplanarity tolerance 1e-08"), std::string::npos) << e.what();
  }
  EXPECT_EQ(dt.num_finite_tets(), tets);
  EXPECT_EQ(dt.num_vertices(), 11u);
  params.coplanar_tolerance = 1e-12;
  params.max_steiner = 50;  // a domain again (refining it to rho 1.4 would take millions)
  const sr::RefineResult r = sr::refine(dt, params);
  EXPECT_EQ(r.stats.facets, 6u);
  EXPECT_TRUE(r.budget_exhausted);
  // 2^20 from the origin the floor, 16 ulps of the coordinates (3.7e-9), decides: the
  // slab, 4 ulps thick there, is flat whatever positive tolerance is asked for, and the
  // error says so; 0 takes it apart.
  for (double& x : xyz) x += 1048576;
  sc::Delaunay far;
  far.insert_range(xyz);
  try {
    sr::refine(far, params);
    FAIL() << "a hull thinner than its coordinates' precision was refined";
  } catch (const sc::DegenerateInputError& e) {
    EXPECT_NE(std::string(e.what()).find("raised to 16 ulps of the largest coordinate"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("tolerance 0"), std::string::npos) << e.what();
  }
  params.coplanar_tolerance = 0;
  const sr::RefineResult exact = sr::refine(far, params);
  EXPECT_EQ(exact.stats.coplanar_tolerance, 0.0);
  EXPECT_GE(exact.stats.facets, 6u);
}

// A dihedral bound of 25 degrees is one no placement meets here: each insertion leaves
// a tet with a shorter edge, and refinement cascades toward the rounding scale (1e-16
// after 6,600 insertions on the README example, each step then in exact arithmetic).
// Poor tets below the size floor are left, so the cascade stops there: no processed tet
// is shorter than the floor, and the run ends on its budget in well under a second.
TEST(Refiner, SizeFloorStopsACascade) {
  const std::uint64_t seed = st::test_seed(31);
  sc::Delaunay dt;
  dt.insert_range(box_points(300, seed));
  sr::RefineParams params;
  params.min_dihedral_deg = 25;
  params.max_steiner = 5000;
  sr::EventLog log;
  const sr::RefineResult r = sr::refine(dt, params, &log);
  EXPECT_GT(r.stats.size_floor, 0);
  EXPECT_LE(r.stats.size_floor, std::ldexp(std::sqrt(3.0), -40) * (1 + 1e-12));
  EXPECT_GT(r.stats.below_size_floor, 0u) << "no cascade reached the floor (seed " << seed << ")";
  for (const sr::InsertionEvent& e : log)
    if (e.branch != sr::Branch::SegmentSplit && e.branch != sr::Branch::FacetSplit) {
      ASSERT_GE(e.key, r.stats.size_floor) << "a tet below the size floor was refined (seed " << seed << ")";
    }
  EXPECT_TRUE(sc::check_validity(dt).valid());
  // Far from the origin the coordinates' precision sets the floor: 256 ulps of the
  // largest magnitude (a unit cube at 2^30, ulp 2^-22, gets 2^-14).
  std::vector<double> far = box_points(30, seed);
  for (double& x : far) x += 0x1p30;
  sc::Delaunay off;
  off.insert_range(far);
  sr::RefineParams once;
  once.max_steiner = 1;
  EXPECT_EQ(sr::refine(off, once).stats.size_floor, 0x1p-14 * (1 + 0x1p-30));
}

// The measures of the one finite tet of a triangulation of four points, in the mesh's
// vertex order (the order the engine measures it in).
namespace {
sr::TetQuality only_tet_quality(const sc::Delaunay& dt) {
  sc::TetId tet = 0;
  dt.for_each_finite_tet([&](sc::TetId t) { tet = t; });
  const sc::VertexId* v = dt.vertices(tet);
  return sr::tet_quality(dt.point(v[0]), dt.point(v[1]), dt.point(v[2]), dt.point(v[3]));
}
}  // namespace

// The queue's sliver test and the reported quality read sigma the same way, to the bit:
// snow-globe placements land on forbidden regions' boundaries, so tets with sigma within
// rounding of sigma_bar are common (a 212,000-vertex mesh kept one the report then called
// a sliver, when the queue took V / l^3 and the report |V| / (l l^2)). One tet is the
// whole domain here; sigma_bar is its own reported sigma, then the next double up; the
// same for rho_bar.
TEST(Refiner, PoorTestsAgreeWithTheReportToTheBit) {
  const std::uint64_t seed = st::test_seed(37);
  st::Rng rng(seed);
  const double regular[4][3] = {{0, 0, 0}, {1, 0, 0}, {0.5, 0.866, 0}, {0.5, 0.289, 0.816}};
  int tried = 0;
  for (int trial = 0; trial < 100; ++trial) {
    std::vector<double> xyz;
    for (const auto& p : regular)
      for (double x : p) xyz.push_back(x + rng.uniform(-0.15, 0.15));
    sc::Delaunay dt;
    dt.insert_range(xyz);
    const sr::TetQuality q = only_tet_quality(dt);
    const double sigma = q.sigma;
    sr::RefineParams params;
    params.rho_bar = 1e3;
    params.max_steiner = 1;
    auto processed = [&](double sigma_bar) {
      params.sigma_bar = sigma_bar;
      sc::Delaunay copy = dt;
      return sr::refine(copy, params).stats.tets_processed;
    };
    // And the radius-edge ratio: poor at rho_bar = its own rho, good just above.
    auto processed_at_rho = [&](double rho_bar) {
      sr::RefineParams p = params;
      p.rho_bar = rho_bar;
      p.sigma_bar = 0;
      sc::Delaunay copy = dt;
      const sr::RefineResult r = sr::refine(copy, p);
      return std::pair{r.stats.tets_processed, r.quality.poor_rho};
    };
    // (An obtuse tet's vertex encroaches the facet it faces: that split comes first.)
    sc::Delaunay copy = dt;
    if (sr::refine(copy, params).stats.steiner > 0) continue;
    ++tried;
    ASSERT_EQ(processed(sigma), 0u) << "the queue took a tet of sigma sigma_bar for a sliver (trial " << trial
                                    << ", seed " << seed << ")";
    ASSERT_GE(processed(std::nextafter(sigma, 1.0)), 1u) << "the queue kept a tet the report calls a sliver (trial "
                                                         << trial << ", seed " << seed << ")";
    if (q.rho > 0.62) {  // (rho_bar must exceed sqrt(6)/4)
      ASSERT_EQ(processed_at_rho(std::nextafter(q.rho, 2.0)), std::pair(std::uint64_t{0}, std::size_t{0}))
          << "trial " << trial << ", seed " << seed;
      ASSERT_GE(processed_at_rho(q.rho).first, 1u) << "trial " << trial << ", seed " << seed;
    }
  }
  EXPECT_GE(tried, 30);
}

TEST(Refiner, GradedClusterInput) {
  std::vector<double> xyz = box_points(50, st::test_seed(8));
  st::Rng rng(99);
  for (int i = 0; i < 200; ++i)
    for (int k = 0; k < 3; ++k) xyz.push_back(0.3 + 0.05 * rng.uniform());
  sc::Delaunay dt;
  dt.insert_range(xyz);
  sr::RefineParams params;
  params.strategy = sr::StrategyKind::LiTeng;
  sr::EventLog log;
  const sr::RefineResult r = sr::refine(dt, params, &log);
  EXPECT_FALSE(r.budget_exhausted);
  EXPECT_EQ(r.quality.poor_rho, 0u);
  EXPECT_EQ(r.quality.slivers, 0u);
  EXPECT_TRUE(sc::check_validity(dt).valid());
  check_log(log, params);
}

TEST(Refiner, FacetsThatAreNotAxisParallel) {
  // A rotated box and an icosahedron: boundary points can rarely be placed exactly on
  // these facets; the flat boundary tets a rounding error leaves are outside the domain,
  // and the domain's tets meet the bounds.
  std::vector<double> box = box_points(40, st::test_seed(4));
  const double a = 0.3, ca = std::cos(a), sa = std::sin(a);
  for (std::size_t i = 0; i < box.size(); i += 3) {
    const double x = box[i], y = box[i + 1];
    box[i] = ca * x - sa * y, box[i + 1] = sa * x + ca * y;
  }
  std::vector<double> ico;
  const double g = (1 + std::sqrt(5.0)) / 2;
  for (double u : {-1.0, 1.0})
    for (double w : {-g, g}) ico.insert(ico.end(), {0, u, w, u, w, 0, w, 0, u});
  st::Rng rng(st::test_seed(6));
  for (int i = 0; i < 30; ++i) ico.insert(ico.end(), {rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5)});
  for (const auto* input : {&box, &ico})
    for (sr::StrategyKind kind : {sr::StrategyKind::Circumcenter, sr::StrategyKind::SnowGlobeDistance}) {
      sc::Delaunay dt;
      dt.insert_range(*input);
      sr::RefineParams params;
      params.strategy = kind;
      params.rho_bar = kind == sr::StrategyKind::Circumcenter ? 1.4 : 1.6;
      const sr::RefineResult r = sr::refine(dt, params);
      EXPECT_FALSE(r.budget_exhausted);
      EXPECT_EQ(r.quality.poor_rho, 0u);
      if (kind != sr::StrategyKind::Circumcenter) {
        EXPECT_EQ(r.quality.slivers, 0u);
      }
      EXPECT_EQ(r.stats.unfixable, 0u);
      EXPECT_TRUE(sc::check_validity(dt).valid());
      EXPECT_GT(r.stats.boundary_points_rounded, 0u);
      // Flat boundary tets: finite, four vertices on the boundary, next to nothing
      // but a negligible volume.
      EXPECT_LT(flat_volume_share(dt, r), 1e-12);
      const double sites = r.stats.solves ? static_cast<double>(r.stats.solver_sites) / static_cast<double>(r.stats.solves) : 0.0;
      std::printf("%s, %s: %zu flat boundary tets left out, %llu boundary points rounded, %.1f sites per placement problem\n",
                  input == &box ? "rotated box" : "icosahedron", sr::strategy_name(kind), r.flat_boundary_tets.size(),
                  static_cast<unsigned long long>(r.stats.boundary_points_rounded), sites);
      // The member search leaves flat boundary tets out: their rounded circumballs met
      // everything, and the rotated box's problems had 78 sites instead of 21.
      if (kind != sr::StrategyKind::Circumcenter) {
        EXPECT_LT(sites, 40.0);
      }
    }
}

namespace {
// A box's refinement that ended within its budget: six facets, the bounds met, nothing
// given up, valid, and no volume in flat boundary tets.
void expect_box_refined(const sc::Delaunay& dt, const sr::RefineResult& r) {
  ASSERT_FALSE(r.budget_exhausted);
  EXPECT_EQ(r.stats.facets, 6u);
  EXPECT_EQ(r.quality.poor_rho, 0u);
  EXPECT_EQ(r.quality.slivers, 0u);
  EXPECT_EQ(r.stats.unfixable, 0u);
  EXPECT_TRUE(sc::check_validity(dt).valid());
  EXPECT_LT(flat_volume_share(dt, r), 1e-12);
  EXPECT_EQ(r.stats.boundary_unpaired_edges, 0u);
  EXPECT_LT(std::fabs(r.stats.boundary_area_excess), 1e-9);
}

// Refines the points plain and the same points rotated (rotated_inputs.hpp), each to
// the default bounds within a budget far above what they need: both must end with six
// facets, the bounds met, valid, and within 10% of each other's vertex count.
void expect_rotation_changes_little(const std::vector<double>& plain, const std::vector<double>& rotated) {
  std::size_t vertices[2] = {0, 0};
  for (int k = 0; k < 2; ++k) {
    sc::Delaunay dt;
    dt.insert_range(k == 0 ? plain : rotated);
    sr::RefineParams params;
    params.max_steiner = 30'000;  // a few thousand are needed; exact facets ran past 5 million
    const sr::RefineResult r = sr::refine(dt, params);
    std::printf("%s: %zu facets of %zu pieces, %zu segments, %zu vertices, %zu flat boundary tets left out, %.2f s\n",
                k == 0 ? "axis-parallel" : "rotated", static_cast<std::size_t>(r.stats.facets),
                static_cast<std::size_t>(r.stats.facet_pieces), static_cast<std::size_t>(r.stats.segments), dt.num_vertices(),
                r.flat_boundary_tets.size(), r.stats.seconds);
    expect_box_refined(dt, r);
    vertices[k] = dt.num_vertices();
  }
  EXPECT_LT(static_cast<double>(vertices[1]), 1.1 * static_cast<double>(vertices[0]));
  EXPECT_GT(static_cast<double>(vertices[1]), 0.9 * static_cast<double>(vertices[0]));
}
}  // namespace

// A 1 x 1 x 0.02 box rotated about two axes: its faces' corners are a rounding error
// off one plane. Taken exactly, each face was two facets folded along a diagonal, the
// fold a segment at 1.1 degrees to the long edges, and boundary splitting never ended
// (millions of splits into the budget). Merged within the coplanarity tolerance, the
// refinement needs about as many vertices as for the same points unrotated.
TEST(Refiner, ThinBoxRotatedAboutTwoAxes) {
  const std::vector<double> plain = box_points(100, st::test_seed(3), 1, 1, 0.02);
  std::vector<double> rotated = plain;
  st::rotate(rotated, 0.3, 0.5);
  expect_rotation_changes_little(plain, rotated);
}

// Grid points on the faces of a cube rotated about three axes: some end up a rounding
// error inside the hull. Taken as interior points they were features of that size, and
// refinement ran into the budget; on the boundary, the mesh is about the unrotated one.
TEST(Refiner, FaceGridRotatedAboutThreeAxes) {
  std::vector<int> faces;
  std::vector<double> plain = st::cube_face_grid(4, faces);
  st::Rng rng(st::test_seed(35));
  for (int i = 0; i < 200; ++i) plain.insert(plain.end(), {rng.uniform(0, 1), rng.uniform(0, 1), rng.uniform(0, 1)});
  std::vector<double> rotated = plain;
  st::rotate(rotated, 0.7, 0.4, 0.2);
  expect_rotation_changes_little(plain, rotated);
}

// A 3 x 3 x 3 grid jittered by 1e-6: its faces fold by more than the coplanarity
// tolerance, so each is several facets that meet almost flat, and boundary points can
// seldom be placed exactly on them. A facet split is the circumcentre of a subfacet
// whose vertices are a rounding error (or, for input points put on the facet, the
// tolerance) off the facet's plane, and off it by more: its triangle's tilt times its
// distance from the triangle. Left there, each generation of splits built on the last
// drifted further (8e-5 below a face after four), the tets between such points counted
// as flat boundary tets, and the mesh written lost a 1e-5 share of the domain's volume,
// its boundary no longer the hull's surface. The split is projected onto the plane first.
TEST(Refiner, FacetSplitsStayOnTheirFacetsPlane) {
  // (Found by a volume oracle over random inputs: the grid 0.1 + 0.5 (i, j, k), each
  // coordinate moved by up to 0, 1e-12, 1e-9 or 1e-6 at random. Jittered grids often run
  // away at this tolerance, splitting segments, as the fold note says; this one ends.)
  const std::vector<double> xyz = {
      0.1, 0.1, 0.09999999934191282,
      0.09999999999944478, 0.1, 0.6,
      0.1000000003025865, 0.09999914248801656, 1.1,
      0.10000000000069229, 0.6000008153403572, 0.09999955560565073,
      0.1000008316836849, 0.6000002667553073, 0.6,
      0.09999999958518413, 0.6, 1.1,
      0.1, 1.099999999712847, 0.10000000000064684,
      0.10000065038626377, 1.1, 0.6,
      0.0999992350137581, 1.1000000008365092, 1.0999999999990266,
      0.6000000004063909, 0.09999999999904328, 0.1,
      0.5999999991501405, 0.1, 0.6000000004712275,
      0.5999999999994413, 0.10000000005947682, 1.1000000009190938,
      0.6, 0.6, 0.1,
      0.6000000755591017, 0.5999996648479868, 0.6,
      0.5999999999990846, 0.6000000009290434, 1.099999697474057,
      0.6000000004079945, 1.099999423956168, 0.1,
      0.6000000000003969, 1.0999999999993115, 0.5999999999999618,
      0.5999999999998233, 1.1, 1.100000491098323,
      1.1, 0.1, 0.09999999901719474,
      1.1000000007237054, 0.09999993677735029, 0.5999999999991354,
      1.0999990342240256, 0.09999999999903396, 1.1,
      1.1, 0.5999999999994035, 0.09999999999998693,
      1.0999999999991834, 0.6, 0.5999999992453551,
      1.1, 0.6, 1.1000000000003969,
      1.1, 1.0999995132863485, 0.1000000000001914,
      1.100000000696806, 1.0999999999998635, 0.6000000000976994,
      1.1, 1.1, 1.1,
  };
  for (int run = 0; run < 3; ++run) {
    sc::Delaunay dt;
    dt.insert_range(xyz);
    sr::RefineParams params;
    params.strategy = run == 0 ? sr::StrategyKind::Circumcenter : sr::StrategyKind::SnowGlobeDistance;
    params.boundary_constraints = run != 2;  // (the run the oracle flagged)
    params.max_steiner = 30'000;
    sr::EventLog log;
    const sr::RefineResult r = sr::refine(dt, params, &log);
    EXPECT_FALSE(r.budget_exhausted);
    EXPECT_TRUE(sc::check_validity(dt).valid());
    // Every facet split within a few ulps of a face of the hull: the grid's faces are the
    // planes 0.1 and 1.1 up to the jitter, and their pieces tilt by at most about 4e-6.
    double worst = 0;
    std::size_t splits = 0;
    for (const sr::InsertionEvent& e : log) {
      if (e.branch != sr::Branch::FacetSplit) continue;
      ++splits;
      double off = std::numeric_limits<double>::infinity();
      for (double x : e.point) off = std::min({off, std::fabs(x - 0.1), std::fabs(x - 1.1)});
      worst = std::max(worst, off);
    }
    const double share = flat_volume_share(dt, r);
    std::printf("%s%s: %zu facet splits, the farthest %.3g from its face plane; %zu flat boundary tets, %.3g of the volume\n",
                sr::strategy_name(params.strategy), run == 2 ? " without boundary constraints" : "", splits, worst,
                r.flat_boundary_tets.size(), share);
    EXPECT_GT(splits, 100u);
    EXPECT_LT(worst, 1e-5);  // the jitter and the pieces' tilt over the face's size
    // Flat boundary tets are at most the coplanarity tolerance thick (domain.hpp): at most
    // that times the surface, 6, and the diagonal, sqrt 3, of the unit volume.
    EXPECT_LT(share, 6 * params.coplanar_tolerance * std::sqrt(3.0));
    EXPECT_EQ(r.stats.boundary_unpaired_edges, 0u);
    EXPECT_LT(std::fabs(r.stats.boundary_area_excess), 1e-6);
  }
}

// A 3 x 3 x 3 grid of side 7.3 jittered by up to 6e-6: some of its faces are several
// exactly planar pieces merged into one facet (within the tolerance, 1.26e-7 here), next
// to facets that meet them flat within 2.1e-6 degrees but are not merged. Facet splits
// went onto a merged facet's seed plane, which lies up to the tolerance below its other
// pieces (1.5e-9 here): they dented the boundary, a dent beside the unmerged fold
// turned a tet across the two facets outside the hull, and as its vertices were on two
// facets it stayed in the domain. Every strategy's mesh had cracks (90-114 boundary
// edges without one opposite partner) and 184-246 poor tets. Splits now go onto the
// piece under them, the hull's surface.
TEST(Refiner, MergedFacetSplitsLieOnTheHullsSurface) {
  // (Found by the volume and area oracle of RandomHullsAreFilledAndBoundedExactlyByTheirSurface
  // over session 24's random inputs: the grid 7.3 (i, j, k) / 2, each coordinate moved by
  // up to 0, 1e-12, 1e-9 or 1e-6 of the side.)
  const std::vector<double> xyz = {
      0.0, -6.209216709309807e-06, 0.0,
      1.478514493094645e-09, -4.516449683127003e-09, 3.650000000005176,
      -1.4527085170561036e-07, 0.0, 7.3,
      2.7773779465092134e-09, 3.6500054414420853, -1.6677795368700532e-12,
      0.0, 3.6499999999938586, 3.650000000000103,
      0.0, 3.650002259637246, 7.30000000000378,
      5.018302386334885e-06, 7.3, 0.0,
      6.981262192445262e-07, 7.3, 3.6500000055666426,
      -2.2505496475269922e-06, 7.299999996120063, 7.300000151712211,
      3.6499999995602317, 0.0, 1.3763129548230378e-12,
      3.650000000000063, 7.173019526974012e-12, 3.65,
      3.65, 1.3664031953020877e-06, 7.3,
      3.649999997830167, 3.6499999994742343, 0.0,
      3.650006398356288, 3.6500000029002693, 3.649999999002304,
      3.649999999996791, 3.65, 7.299999999998306,
      3.6499999999935917, 7.3, 0.0,
      3.6500000072133654, 7.300004254028623, 3.650000000000045,
      3.6499999999949355, 7.3, 7.299999999998094,
      7.299999999996105, -6.105682801209962e-09, -4.560689809944631e-06,
      7.3, 6.947080121886049e-12, 3.6500000000050776,
      7.300000422083523, -2.2824498120806517e-06, 7.300000000005584,
      7.3, 3.65, -3.0927484257423595e-09,
      7.3, 3.6499999953490816, 3.6500063189591634,
      7.299993798511007, 3.65, 7.3,
      7.300000767369578, 7.299999999993785, 1.5485593949539376e-09,
      7.3, 7.2999977264760085, 3.649999995695239,
      7.3, 7.299995616559455, 7.3000000000021235,
  };
  // The hull's planes, outward, for the distance of a point from its surface: the largest
  // signed distance to them (0 on the surface, negative inside).
  std::vector<std::array<double, 6>> planes;  // unit normal, point
  {
    sc::Delaunay hull;
    hull.insert_range(xyz);
    double centre[3] = {0, 0, 0};
    for (std::size_t i = 0; i < xyz.size(); ++i) centre[i % 3] += xyz[i] / static_cast<double>(xyz.size() / 3);
    for (const sc::FaceRecord& f : sc::hull_faces(hull)) {
      const double *a = hull.point(f.v[0]), *b = hull.point(f.v[1]), *c = hull.point(f.v[2]);
      const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
      double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
      double len = std::hypot(n[0], n[1], n[2]);
      if (n[0] * (centre[0] - a[0]) + n[1] * (centre[1] - a[1]) + n[2] * (centre[2] - a[2]) > 0) len = -len;
      planes.push_back({n[0] / len, n[1] / len, n[2] / len, a[0], a[1], a[2]});
    }
  }
  auto surface_offset = [&](const std::array<double, 3>& x) {
    double h = -std::numeric_limits<double>::infinity();
    for (const auto& p : planes) h = std::max(h, p[0] * (x[0] - p[3]) + p[1] * (x[1] - p[4]) + p[2] * (x[2] - p[5]));
    return h;
  };
  for (const sr::StrategyKind kind : {sr::StrategyKind::Circumcenter, sr::StrategyKind::OffCenter, sr::StrategyKind::LiTeng,
                                      sr::StrategyKind::SnowGlobeDistance, sr::StrategyKind::SnowGlobeAngle}) {
    sc::Delaunay dt;
    dt.insert_range(xyz);
    sr::RefineParams params;
    params.strategy = kind;
    params.max_steiner = 30'000;
    sr::EventLog log;
    const sr::RefineResult r = sr::refine(dt, params, &log);
    double worst = 0;
    std::size_t splits = 0;
    for (const sr::InsertionEvent& e : log) {
      if (e.branch != sr::Branch::FacetSplit) continue;
      ++splits;
      worst = std::max(worst, std::fabs(surface_offset(e.point)));
    }
    std::printf("%s: %llu facets of %llu pieces, %zu facet splits, the farthest %.3g from the hull's surface; "
                "%llu unpaired boundary edges, %zu tets with rho >= %.1f\n",
                sr::strategy_name(kind), static_cast<unsigned long long>(r.stats.facets),
                static_cast<unsigned long long>(r.stats.facet_pieces), splits, worst,
                static_cast<unsigned long long>(r.stats.boundary_unpaired_edges), r.quality.poor_rho, params.rho_bar);
    EXPECT_FALSE(r.budget_exhausted);
    EXPECT_TRUE(sc::check_validity(dt).valid());
    EXPECT_LT(r.stats.facets, r.stats.facet_pieces) << "some facets are merged pieces";
    EXPECT_GT(splits, 1000u);
    // An ulp or so of the coordinates (8.9e-16); on the seed planes, 7.7e-10 to 1.5e-9.
    EXPECT_LT(worst, 1e-13);
    EXPECT_EQ(r.stats.boundary_unpaired_edges, 0u);
    EXPECT_LT(std::fabs(r.stats.boundary_area_excess), 1e-6);
    EXPECT_LT(flat_volume_share(dt, r), 6 * params.coplanar_tolerance * std::sqrt(3.0));
    // A few remain, next to input vertices (2-4 on this input).
    EXPECT_LE(r.quality.poor_rho, 10u);
  }
}

// The surface under a split point is one of its facet's pieces within the tolerance of
// the seed's plane there. A rotated cube's face grid: each face is one facet grown from
// many pieces, some of them slivers of nearly collinear points along the cube's edges,
// tilted far from the face. Taking the highest piece plane at any split point, a split
// beyond a face's edge went onto such a sliver's plane, far from the face: on this input
// Li-Teng refused 28 boundary splits, gave up on 32 tets and left 28 with rho >= 1.4 and
// 4 slivers; the snow globe refused 12 and left 3 slivers.
TEST(Refiner, SplitsBesideAMergedFacetsEdgeStayOnItsPlane) {
  std::vector<int> faces;
  std::vector<double> xyz = st::cube_face_grid(15, faces);
  st::rotate(xyz, 0.3, 0.5, 0.7);
  for (const sr::StrategyKind kind : {sr::StrategyKind::LiTeng, sr::StrategyKind::SnowGlobeDistance}) {
    sc::Delaunay dt;
    dt.insert_range(xyz);
    sr::RefineParams params;
    params.strategy = kind;
    const sr::RefineResult r = sr::refine(dt, params);
    std::printf("%s: %llu facets of %llu pieces, %zu vertices, %llu boundary splits refused, %llu tets given up\n",
                sr::strategy_name(kind), static_cast<unsigned long long>(r.stats.facets),
                static_cast<unsigned long long>(r.stats.facet_pieces), dt.num_vertices(),
                static_cast<unsigned long long>(r.stats.boundary_splits_refused),
                static_cast<unsigned long long>(r.stats.unfixable));
    EXPECT_EQ(r.stats.facets, 6u);
    EXPECT_GT(r.stats.facet_pieces, 6u);
    EXPECT_FALSE(r.budget_exhausted);
    EXPECT_EQ(r.stats.boundary_splits_refused, 0u);
    EXPECT_EQ(r.stats.unfixable, 0u);
    EXPECT_EQ(r.quality.poor_rho, 0u);
    EXPECT_EQ(r.quality.slivers, 0u);
    EXPECT_EQ(r.stats.boundary_unpaired_edges, 0u);
  }
}

namespace {
double area(const sc::Delaunay& dt, const std::array<sc::VertexId, 3>& v) {
  const double *a = dt.point(v[0]), *b = dt.point(v[1]), *c = dt.point(v[2]);
  const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  return 0.5 * std::hypot(u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]);
}
}  // namespace

// A 1e-3 box at 5e5 from the origin, its points rounded there (an ulp is 5.8e-11, and
// the default tolerance, 1e-8 of the diagonal, 1.3e-11): rounding folds two of its faces
// by about an ulp, so each was two facets meeting flat within 2.3e-6 degrees, and the
// Steiner points rounded onto either no longer told them apart. Tets whose vertices all
// belonged to one of them, left out as flat boundary tets, lay between domain tets: the
// mesh written had cracks, its boundary 21% more area than the box. The tolerance is
// now at least the coordinates' precision, and merges the folds: six facets, and the
// boundary written is the hull's surface, each edge in two of its triangles.
TEST(Refiner, ASmallDomainFarFromTheOriginHasNoCracks) {
  const std::vector<double> xyz = {
      -500000.0, -500000.0, -500000.0,
      -499999.9998760042, -499999.9995598452, -499999.9997977902,
      -499999.99957691465, -499999.9999967846, -500000.0002664366,
      -499999.9994529188, -499999.9995566298, -500000.0000642268,
      -500000.000235847, -499999.99976282194, -500000.0003716487,
      -500000.0001118512, -499999.9993226672, -500000.0001694389,
      -499999.99981276173, -499999.99975960655, -500000.0006380853,
      -499999.9996887659, -499999.9993194518, -500000.0004358755,
      -499999.9998616026, -499999.99961054884, -499999.99992761627,
      -499999.99998421216, -499999.9997614191, -500000.00038067723,
      -499999.99993487255, -499999.999480892, -500000.00003929244,
      -499999.9995710129, -499999.99976330495, -500000.0001288094,
      -499999.999904523, -499999.9999488564, -500000.00013412896,
      -500000.00009876455, -499999.9995995959, -500000.00033222424,
      -499999.9996701761, -499999.9998424794, -500000.0003126965,
      -500000.00006291963, -499999.9997384726, -500000.00039363693,
      -499999.9998053046, -499999.9993975458, -500000.00021621934,
      -499999.9998521519, -499999.9995071249, -500000.0003957219,
      -499999.9996233238, -499999.9996188085, -500000.0002511463,
      -499999.9998540375, -499999.9995921209, -500000.00019492017,
      -499999.9997737157, -499999.9997946467, -500000.00038288283,
      -499999.9996947952, -499999.9995568534, -500000.00018142606,
      -499999.99971639254, -499999.99985025695, -500000.0004784528,
      -499999.9998092932, -499999.99985652836, -500000.0002422897,
      -500000.0000229723, -499999.9997502972, -500000.00024244544,
      -499999.99975657195, -499999.999866908, -500000.0002200428,
      -499999.99965696735, -499999.9999599814, -500000.00021374266,
      -499999.99999790994, -499999.99967832334, -500000.0001063411,
      -499999.9998584824, -499999.99940069014, -500000.0002832263,
      -499999.99985903554, -499999.99969779846, -499999.999998471,
      -499999.9995813947, -499999.9996214273, -500000.0000554595,
  };
  sc::Delaunay dt;
  dt.insert_range(xyz);
  double hull_area = 0;
  for (const sc::FaceRecord& f : sc::hull_faces(dt)) hull_area += area(dt, f.v);
  sr::RefineParams params;
  params.strategy = sr::StrategyKind::SnowGlobeAngle;  // the run a volume and area oracle flagged
  params.rho_bar = 2;
  const sr::RefineResult r = sr::refine(dt, params);
  EXPECT_FALSE(r.budget_exhausted);
  EXPECT_TRUE(sc::check_validity(dt).valid());
  EXPECT_GT(r.stats.coplanar_tolerance, params.coplanar_tolerance);
  EXPECT_EQ(r.stats.facets, 6u);
  EXPECT_EQ(r.quality.poor_rho, 0u);
  double boundary_area = 0;
  std::map<std::pair<sc::VertexId, sc::VertexId>, int> edges;  // directed
  for (const sc::FaceRecord& f : r.boundary_faces) {
    boundary_area += area(dt, f.v);
    for (int i = 0; i < 3; ++i) ++edges[{f.v[static_cast<std::size_t>(i)], f.v[static_cast<std::size_t>((i + 1) % 3)]}];
  }
  std::size_t unpaired = 0;
  for (const auto& [e, n] : edges) unpaired += n != 1 || !edges.count({e.second, e.first});
  std::printf("%zu boundary triangles, area %.9g of the hull's %.9g; tolerance applied %.3g\n", r.boundary_faces.size(),
              boundary_area, hull_area, r.stats.coplanar_tolerance);
  EXPECT_EQ(unpaired, 0u) << "the boundary is a closed surface";
  EXPECT_NEAR(boundary_area / hull_area, 1.0, 1e-6) << "and it is the hull's surface, once";
  // The engine's own check says the same.
  EXPECT_EQ(r.stats.boundary_unpaired_edges, 0u);
  EXPECT_NEAR(r.stats.boundary_area_excess, boundary_area / hull_area - 1, 1e-12);
  // Taken apart exactly (tolerance 0, no floor), the folds come back, and so do the
  // cracks: the check reports them.
  sc::Delaunay exact;
  exact.insert_range(xyz);
  params.coplanar_tolerance = 0;
  const sr::RefineResult cracked = sr::refine(exact, params);
  std::printf("tolerance 0: %llu facets, %llu unpaired boundary edges, boundary area %.4g times the hull's\n",
              static_cast<unsigned long long>(cracked.stats.facets),
              static_cast<unsigned long long>(cracked.stats.boundary_unpaired_edges), 1 + cracked.stats.boundary_area_excess);
  EXPECT_GT(cracked.stats.facets, 6u);
  EXPECT_GT(cracked.stats.boundary_unpaired_edges, 0u);
  EXPECT_GT(cracked.stats.boundary_area_excess, 0.1);
}

// The mesh fills its domain and nothing else, whatever the hull: the domain tets'
// volume is the input hull's, up to the flat boundary tets left out (at most the
// tolerance thick, or a few ulps of the coordinates: their area times that), and the
// boundary written is a closed surface of the hull's area. Random hulls of the kinds
// that place boundary points off their facets (rotated boxes, spheres, points a hair off
// a tet's faces, cylinders, grids jittered by 1e-12 and 1e-9, and rotated 1e-3 boxes at
// 5e5 from the origin), at scales 1e-3..1e3 and away from the origin, every strategy. (The oracle that found the drifting facet
// splits and the cracks of FacetSplitsStayOnTheirFacetsPlane and
// ASmallDomainFarFromTheOriginHasNoCracks.)
TEST(Refiner, RandomHullsAreFilledAndBoundedExactlyByTheirSurface) {
  const std::uint64_t seed = st::test_seed(2612);
  st::Rng rng(seed);
  auto volume6 = [](const double* a, const double* b, const double* c, const double* d) {
    const long double u[3] = {static_cast<long double>(b[0]) - a[0], static_cast<long double>(b[1]) - a[1], static_cast<long double>(b[2]) - a[2]};
    const long double v[3] = {static_cast<long double>(c[0]) - a[0], static_cast<long double>(c[1]) - a[1], static_cast<long double>(c[2]) - a[2]};
    const long double w[3] = {static_cast<long double>(d[0]) - a[0], static_cast<long double>(d[1]) - a[1], static_cast<long double>(d[2]) - a[2]};
    return u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0]);
  };
  const sr::StrategyKind kinds[] = {sr::StrategyKind::Circumcenter, sr::StrategyKind::OffCenter, sr::StrategyKind::LiTeng,
                                    sr::StrategyKind::SnowGlobeDistance, sr::StrategyKind::SnowGlobeAngle};
  const int runs = static_cast<int>(st::scaled(40));
  for (int run = 0; run < runs; ++run) {
    const int kind = run % 7;
    const int n = static_cast<int>(rng.integer(8, 30));
    std::vector<double> xyz;
    if (kind == 0 || kind == 6) {  // a box rotated about two axes, interior points (6: far from the origin)
      xyz = box_points(static_cast<std::size_t>(n), rng.integer(0, 1 << 30), 1, rng.uniform(0.3, 1), rng.uniform(0.3, 1));
      st::rotate(xyz, rng.uniform(0, 6.28), rng.uniform(0, 6.28));
    } else if (kind == 1) {  // points on a sphere
      while (xyz.size() < 3 * static_cast<std::size_t>(n)) {
        const double p[3] = {rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)};
        const double len = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
        if (len > 1 || len < 0.1) continue;
        for (double c : p) xyz.push_back(c / len);
      }
    } else if (kind == 2) {  // a tet, points a hair off (or on) its faces z = 0
      xyz = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
      for (int i = 0; i < n; ++i) {
        double a = rng.uniform(), b = rng.uniform();
        if (a + b > 1) a = 1 - a, b = 1 - b;
        const double off[] = {0, 1e-10, 1e-7, 1e-4};
        xyz.insert(xyz.end(), {a, b, off[rng.integer(0, 3)]});
      }
    } else if (kind == 3) {  // a cylinder: two regular polygons, interior points
      const int m = static_cast<int>(rng.integer(3, 10));
      const double h = rng.uniform(0.1, 2);
      for (int i = 0; i < m; ++i)
        for (double z : {0.0, h}) xyz.insert(xyz.end(), {std::cos(2 * std::numbers::pi * i / m), std::sin(2 * std::numbers::pi * i / m), z});
      for (int i = 0; i < n / 3; ++i) xyz.insert(xyz.end(), {rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(0, h)});
    } else {  // a 3 x 3 x 3 grid, each coordinate jittered by 0, 1e-12 or 1e-9 at random
      for (int i = 0; i < 27; ++i)
        for (int c : {i % 3, i / 3 % 3, i / 9})
          xyz.push_back(0.5 * c + (kind == 4 ? 1e-12 : 1e-9) * rng.uniform(-1, 1) * static_cast<double>(rng.integer(0, 1)));
    }
    const double scales[] = {1e-3, 1, 1e3}, offsets[] = {0, 0.1, -50};
    double scale = scales[rng.integer(0, 2)], offset = offsets[rng.integer(0, 2)] * scale;
    if (kind == 6) scale = 1e-3, offset = -5e5;  // an ulp there is 6e-8 of the box
    for (double& x : xyz) x = x * scale + offset;
    sc::Delaunay dt;
    dt.insert_range(xyz);
    long double hull = 0;
    dt.for_each_finite_tet([&](sc::TetId t) {
      const sc::VertexId* v = dt.vertices(t);
      hull += volume6(dt.point(v[0]), dt.point(v[1]), dt.point(v[2]), dt.point(v[3]));
    });
    sr::RefineParams params;
    params.strategy = kinds[run % 5];
    params.max_steiner = 4000;
    const sr::RefineResult r = sr::refine(dt, params);
    ASSERT_TRUE(sc::check_validity(dt).valid()) << "seed " << seed << ", run " << run;
    long double domain = 0;
    double largest = 0;
    std::size_t next_flat = 0;
    dt.for_each_finite_tet([&](sc::TetId t) {
      const sc::VertexId* v = dt.vertices(t);
      for (int i = 0; i < 4; ++i)
        for (int k = 0; k < 3; ++k) largest = std::max(largest, std::fabs(dt.point(v[i])[k]));
      if (std::binary_search(r.flat_boundary_tets.begin(), r.flat_boundary_tets.end(), t)) {
        ++next_flat;
        return;
      }
      domain += volume6(dt.point(v[0]), dt.point(v[1]), dt.point(v[2]), dt.point(v[3]));
    });
    EXPECT_EQ(next_flat, r.flat_boundary_tets.size());
    double area = 0, lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (const sc::FaceRecord& f : sc::hull_faces(dt)) {
      const double *a = dt.point(f.v[0]), *b = dt.point(f.v[1]), *c = dt.point(f.v[2]);
      const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
      area += 0.5 * std::hypot(u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]);
      for (const double* p : {a, b, c})
        for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], p[k]), hi[k] = std::max(hi[k], p[k]);
    }
    const double diagonal = std::hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
    const double thickness = std::max(r.stats.coplanar_tolerance * diagonal, 4096 * largest * std::numeric_limits<double>::epsilon());
    const double lost = static_cast<double>(hull - domain) / 6;
    const bool ok = std::fabs(lost) <= area * thickness;
    if (!ok || run % 8 == 0)
      std::printf("seed %llu, run %d (kind %d, %s, %zu points, scale %g, offset %g): %zu Steiner points, volume lost %.3g of %.3g "
                  "(bound %.3g), %llu unpaired boundary edges, boundary area %+.3g\n",
                  static_cast<unsigned long long>(seed), run, kind, sr::strategy_name(params.strategy), xyz.size() / 3, scale,
                  offset, static_cast<std::size_t>(r.stats.steiner), lost, static_cast<double>(hull) / 6, area * thickness,
                  static_cast<unsigned long long>(r.stats.boundary_unpaired_edges), r.stats.boundary_area_excess);
    EXPECT_TRUE(ok) << "seed " << seed << ", run " << run << ": the domain tets miss " << lost << " of the hull's volume";
    EXPECT_EQ(r.stats.boundary_unpaired_edges, 0u) << "seed " << seed << ", run " << run;
    EXPECT_LT(std::fabs(r.stats.boundary_area_excess), std::max(1e-6, 10 * r.stats.coplanar_tolerance)) << "seed " << seed << ", run " << run;
  }
}

// A refined mesh refined again to stricter bounds, as a CGAL user refines a c3t3 twice:
// the second run reads its domain off a hull that now holds the first run's boundary
// points (on a rotated box, a rounding error off their facets) and must find the same
// six facets, meet the new bounds and stay valid, with about as many vertices as one
// refinement straight to those bounds. (Each hull edge between two facets is a segment
// of its own: the first run's splits of the box's 12 edges come back as 44-103.)
TEST(Refiner, RefinedAgainToStricterBounds) {
  std::vector<double> rotated = box_points(200, st::test_seed(41));
  st::rotate(rotated, 0.3, 0.5);
  for (const bool rotate : {false, true}) {
    const std::vector<double> xyz = rotate ? rotated : box_points(200, st::test_seed(41));
    sc::Delaunay twice, once;
    twice.insert_range(xyz);
    once.insert_range(xyz);
    sr::RefineParams loose;
    loose.rho_bar = 2.0;
    loose.max_steiner = 30'000;
    const sr::RefineResult first = sr::refine(twice, loose);
    ASSERT_FALSE(first.budget_exhausted);
    sr::RefineParams strict = loose;
    strict.rho_bar = 1.3;
    const sr::RefineResult second = sr::refine(twice, strict);
    sr::refine(once, strict);
    std::printf("%s: rho 2 then 1.3: %zu then %zu vertices; 1.3 directly: %zu\n", rotate ? "rotated" : "axis-parallel",
                static_cast<std::size_t>(first.quality.vertices), twice.num_vertices(), once.num_vertices());
    expect_box_refined(twice, second);
    EXPECT_GE(second.stats.segments, 12u);
    EXPECT_LT(static_cast<double>(twice.num_vertices()), 1.15 * static_cast<double>(once.num_vertices()));
  }
}

TEST(Refiner, BudgetStopsTheLoop) {
  sc::Delaunay dt;
  dt.insert_range(box_points(100, 2));
  sr::RefineParams params;
  params.strategy = sr::StrategyKind::Circumcenter;
  params.max_steiner = 10;
  const sr::RefineResult r = sr::refine(dt, params);
  EXPECT_TRUE(r.budget_exhausted);
  EXPECT_EQ(r.stats.steiner, 10u);
  EXPECT_TRUE(sc::check_validity(dt).valid());
}

namespace {
// Circumcentres, except once: a point with a coordinate the predicates cannot take.
class OneOutOfRange final : public sr::SteinerStrategy {
 public:
  explicit OneOutOfRange(int which) : which_(which) {}
  const char* name() const noexcept override { return "one-out-of-range"; }
  bool removes_slivers() const noexcept override { return false; }
  sr::Placement place(const sr::StrategyContext&, const sr::PoorTet& t) override {
    sr::Placement p{t.circumcentre, sr::Branch::Circumcenter};
    if (++calls_ != 20) return p;
    switch (which_) {
      case 0: p.point = {0.5, 0.5, 1e-50}; break;  // below the range, a hair above the facet z = 0
      case 1: p.point = {1e200, 0.5, 0.5}; break;  // beyond it, far outside the box
      default: p.point = {std::numeric_limits<double>::quiet_NaN(), 0.5, 0.5}; break;
    }
    return p;
  }

 private:
  int which_, calls_ = 0;
};
}  // namespace

// A strategy's point outside the predicates' exact range neither throws nor reaches an
// inexact test: below the range a coordinate is 0 (the point is then on the facet z = 0,
// so outside the open domain), beyond it the point is outside; both are rejected and a
// subfacet split, as for any point outside. A non-finite point gives the tet up.
TEST(Refiner, PointsOutsideThePredicatesRangeAreRejected) {
  for (int which : {0, 1, 2}) {
    sc::Delaunay dt;
    dt.insert_range(box_points(20, st::test_seed(3)));
    sr::RefineParams params;
    params.debug_checks = true;
    OneOutOfRange strategy(which);
    const sr::RefineResult r = sr::refine(dt, params, strategy);
    if (which < 2) {
      EXPECT_GE(r.stats.rejected_outside, 1u) << "case " << which;
    } else {
      EXPECT_GE(r.stats.unfixable, 1u);
    }
    EXPECT_TRUE(sc::check_validity(dt).valid()) << "case " << which;
    for (sc::VertexId v = 0; v < dt.vertex_capacity(); ++v) {
      if (!dt.in_mesh(v)) continue;
      for (int k = 0; k < 3; ++k) ASSERT_TRUE(sp::is_admissible(dt.point(v)[k])) << "vertex " << v;
    }
    if (which < 2) {
      EXPECT_EQ(r.quality.poor_rho, 0u) << "case " << which;
    }
  }
}

namespace {
// A strategy that proposes anything: circumcentres, random points around the domain, the
// tet's vertices, points an ulp from them, edge midpoints, points inside the tet, points
// on the bounding box's planes, coordinates below or beyond the predicates' range, NaN.
class Chaos final : public sr::SteinerStrategy {
 public:
  explicit Chaos(std::uint64_t seed) : rng_(seed) {}
  const char* name() const noexcept override { return "chaos"; }
  bool removes_slivers() const noexcept override { return false; }
  sr::Placement place(const sr::StrategyContext&, const sr::PoorTet& t) override {
    sr::Placement p{t.circumcentre, sr::Branch::Circumcenter};
    const int v = static_cast<int>(rng_.uniform(0, 4)) % 4, w = (v + 1) % 4, axis = static_cast<int>(rng_.uniform(0, 3)) % 3;
    switch (static_cast<int>(rng_.uniform(0, 11))) {
      case 0: break;
      case 1: for (double& x : p.point) x = rng_.uniform(-0.2, 1.2); break;
      case 2: p.point = t.p[v]; break;
      case 3:
        for (int k = 0; k < 3; ++k) p.point[k] = std::nextafter(t.p[v][k], rng_.uniform(0, 1) < 0.5 ? -1e9 : 1e9);
        break;
      case 4: for (int k = 0; k < 3; ++k) p.point[k] = 0.5 * (t.p[v][k] + t.p[w][k]); break;
      case 5: for (int k = 0; k < 3; ++k) p.point[k] = 0.25 * (t.p[0][k] + t.p[1][k] + t.p[2][k] + t.p[3][k]); break;
      case 6: p.point[axis] = rng_.uniform(0, 1) < 0.5 ? 0.0 : 1.0; break;
      case 7: p.point[axis] = std::ldexp(rng_.uniform(0.5, 1), -150); break;
      case 8: p.point[axis] = 1e300; break;
      case 9: p.point[axis] = -1e200; break;
      default: p.point[axis] = std::numeric_limits<double>::quiet_NaN(); break;
    }
    return p;
  }

 private:
  st::Rng rng_;
};
}  // namespace

// Whatever a strategy proposes, the engine keeps a valid Delaunay mesh of admissible
// points in the domain: a point outside it (or on its boundary) is rejected, as is one
// that encroaches, and one that cannot be fixed gives its tet up. Vertices may lie
// outside the input's hull only as boundary points a rounding error off a slanted facet
// (RefineStats::boundary_points_rounded); the tet domain's facet x + y + z = 1 has them.
TEST(Refiner, ArbitraryProposalsKeepTheMeshValidAndInTheDomain) {
  const std::uint64_t seed = st::test_seed(77);
  st::Rng rng(seed);
  for (int kind = 0; kind < 3; ++kind) {
    std::vector<double> xyz;
    if (kind < 2) {
      xyz = box_points(30, seed + static_cast<std::uint64_t>(kind), 1, 1, kind == 0 ? 1 : 0.3);
    } else {
      xyz = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
      for (int i = 0; i < 30; ++i)
        for (int k = 0; k < 3; ++k) xyz.push_back(rng.uniform(0, 0.3));
    }
    sc::Delaunay input, dt;
    input.insert_range(xyz);
    dt.insert_range(xyz);
    sr::RefineParams params;
    params.max_steiner = 1500;  // not scaled down: the rejections below need that many proposals
    Chaos chaos(seed + 10 + static_cast<std::uint64_t>(kind));
    const sr::RefineResult r = sr::refine(dt, params, chaos);
    EXPECT_TRUE(sc::check_validity(dt).valid()) << "kind " << kind << " (seed " << seed << ")";
    EXPECT_GT(r.stats.rejected_outside, 0u);
    EXPECT_GT(r.stats.rejected_encroaching, 0u);
    EXPECT_GT(r.stats.unfixable, 0u);
    std::uint64_t outside = 0;
    for (sc::VertexId v = 0; v < dt.vertex_capacity(); ++v) {
      if (!dt.in_mesh(v)) continue;
      for (int k = 0; k < 3; ++k) ASSERT_TRUE(sp::is_admissible(dt.point(v)[k])) << "vertex " << v << " (seed " << seed << ")";
      outside += input.locate(dt.point(v)).outside;
    }
    EXPECT_LE(outside, r.stats.boundary_points_rounded) << "kind " << kind << " (seed " << seed << ")";
    if (kind < 2) {
      EXPECT_EQ(outside, 0u) << "kind " << kind << " (seed " << seed << ")";
    }
  }
}

// Experiments refine many inputs at once: separate meshes on separate threads give what
// they give one after another (the strategies' and the solver's caches are per thread).
TEST(Refiner, SeparateMeshesRefineOnSeparateThreadsAsInSequence) {
  const std::uint64_t seed = st::test_seed(91);
  const sr::StrategyKind kinds[] = {sr::StrategyKind::SnowGlobeDistance, sr::StrategyKind::SnowGlobeAngle,
                                    sr::StrategyKind::LiTeng, sr::StrategyKind::OffCenter};
  auto run = [&](int i) {
    sc::Delaunay dt;
    dt.insert_range(box_points(60, seed + static_cast<std::uint64_t>(i)));
    sr::RefineParams params;
    params.strategy = kinds[i];
    sr::refine(dt, params);
    std::vector<double> xyz;
    for (sc::VertexId v = 0; v < dt.vertex_capacity(); ++v)
      if (dt.in_mesh(v)) xyz.insert(xyz.end(), dt.point(v), dt.point(v) + 3);
    return xyz;
  };
  std::vector<std::vector<double>> alone, together(4);
  for (int i = 0; i < 4; ++i) alone.push_back(run(i));
  std::vector<std::thread> threads;
  for (int i = 0; i < 4; ++i) threads.emplace_back([&, i] { together[static_cast<std::size_t>(i)] = run(i); });
  for (std::thread& t : threads) t.join();
  for (int i = 0; i < 4; ++i) {
    EXPECT_GT(alone[static_cast<std::size_t>(i)].size(), 3u * 100);
    EXPECT_EQ(together[static_cast<std::size_t>(i)], alone[static_cast<std::size_t>(i)])
        << sr::strategy_name(kinds[i]) << " (seed " << seed << ")";
  }
}

// A refined mesh read back (the same points in the same order: the same tets, their
// vertices in another order) meets the bounds, and refining it again inserts nothing.
// The snow globe used to leave tets on its sphere, rho = rho_bar up to rounding, which
// evaluated above the bound in another vertex order, and tets on forbidden regions'
// boundaries, sigma = sigma_bar up to rounding; the off-centre put its points where
// rho = rho_bar.
TEST(Refiner, AMeshReadBackMeetsTheBoundsAndIsNotRefinedAgain) {
  const std::uint64_t seed = st::test_seed(93);
  for (sr::StrategyKind kind : {sr::StrategyKind::Circumcenter, sr::StrategyKind::OffCenter, sr::StrategyKind::LiTeng,
                                sr::StrategyKind::SnowGlobeDistance, sr::StrategyKind::SnowGlobeAngle}) {
    sc::Delaunay dt;
    dt.insert_range(box_points(1000, seed));
    sr::RefineParams params;
    params.strategy = kind;
    const sr::RefineResult first = sr::refine(dt, params);
    ASSERT_EQ(first.quality.poor_rho, 0u);
    std::vector<double> xyz;
    for (sc::VertexId v = 0; v < dt.vertex_capacity(); ++v)
      if (dt.in_mesh(v)) xyz.insert(xyz.end(), dt.point(v), dt.point(v) + 3);
    sc::Delaunay back;
    back.insert_range(xyz);
    const sr::FinalQuality q = sr::measure_quality(back, params);
    EXPECT_EQ(q.poor_rho, 0u) << sr::strategy_name(kind) << " (seed " << seed << ")";
    if (kind != sr::StrategyKind::Circumcenter && kind != sr::StrategyKind::OffCenter) {  // (they leave slivers)
      EXPECT_EQ(q.slivers, 0u) << sr::strategy_name(kind) << " (seed " << seed << ")";
    }
    // No tet within rounding of either bound (the margins put the globe's sphere a
    // relative 2^-40 inside rho_bar and the slabs' boundaries that far beyond sigma_bar).
    std::size_t near = 0;
    back.for_each_finite_tet([&](sc::TetId t) {
      const sc::VertexId* v = back.vertices(t);
      const sr::TetQuality tq = sr::tet_quality(back.point(v[0]), back.point(v[1]), back.point(v[2]), back.point(v[3]));
      near += std::fabs(tq.rho - params.rho_bar) < 1e-13 * params.rho_bar ||
              std::fabs(tq.sigma - params.sigma_bar) < 1e-13 * params.sigma_bar;
    });
    EXPECT_EQ(near, 0u) << sr::strategy_name(kind) << " (seed " << seed << ")";
    EXPECT_EQ(sr::refine(back, params).stats.steiner, 0u) << sr::strategy_name(kind) << " (seed " << seed << ")";
  }
}

TEST(Refiner, RejectsBadParameters) {
  sc::Delaunay dt;
  dt.insert_range(box_points(5, 1));
  auto with = [](auto f) {
    sr::RefineParams p;
    f(p);
    return p;
  };
  EXPECT_THROW(sr::refine(dt, with([](auto& p) { p.rho_bar = 0.5; })), std::invalid_argument);
  EXPECT_THROW(sr::refine(dt, with([](auto& p) { p.sigma_bar = -1; })), std::invalid_argument);
  EXPECT_THROW(sr::refine(dt, with([](auto& p) { p.gamma = -0.1; })), std::invalid_argument);
  EXPECT_THROW(sr::refine(dt, with([](auto& p) { p.gamma = 1.5; })), std::invalid_argument);
  EXPECT_THROW(sr::refine(dt, with([](auto& p) { p.delta = 0; })), std::invalid_argument);
  EXPECT_THROW(sr::refine(dt, with([](auto& p) { p.delta = 1.5; })), std::invalid_argument);
  // A picking region whose points may come closer than the shortest edge (gamma < 1 and
  // delta > 1 - 1/rho_bar): gamma 0.1 with delta 1 refined the README example for
  // minutes, its worst radius-edge ratio growing into the thousands.
  EXPECT_THROW(sr::refine(dt, with([](auto& p) { p.gamma = 0.1, p.delta = 1; })), std::invalid_argument);
  EXPECT_THROW(sr::refine(dt, with([](auto& p) { p.gamma = 0.99, p.delta = 0.3; })), std::invalid_argument);
  EXPECT_THROW(sr::refine(dt, with([](auto& p) { p.gamma = 0, p.rho_bar = 1.2; })), std::invalid_argument);
  for (auto f : {+[](sr::RefineParams& p) { p.gamma = 0, p.rho_bar = 1.25; },  // (1 - 0.2) 1.25 = 1
                 +[](sr::RefineParams& p) { p.gamma = 0.5, p.delta = 2.0 / 7; },
                 +[](sr::RefineParams& p) { p.delta = 1; }}) {
    sc::Delaunay copy = dt;
    EXPECT_NO_THROW(sr::refine(copy, with(f)));
  }
  EXPECT_THROW(sr::parse_strategy("bogus"), std::invalid_argument);
  sc::Delaunay empty;
  EXPECT_THROW(sr::refine(empty, sr::RefineParams{}), sc::DegenerateInputError);
}

namespace {
// A snow-globe strategy wrapped by a test: the wrapper looks at each placement (its
// problem, its answer) and leaves the placing to the strategy itself.
class Wrapping : public sr::SteinerStrategy {
 public:
  explicit Wrapping(sr::StrategyKind kind) : inner_(sr::make_strategy(kind)) {}
  bool removes_slivers() const noexcept override { return true; }

 protected:
  sr::Placement inner(const sr::StrategyContext& ctx, const sr::PoorTet& t) { return inner_->place(ctx, t); }

 private:
  std::unique_ptr<sr::SteinerStrategy> inner_;
};

// Refines the unit box with n random points (seed) with strategy s at the default bounds
// (the mesh is gone afterwards: the result's flat-tet list is not to be used).
sr::RefineResult refine_box(sr::SteinerStrategy& s, std::size_t n, std::uint64_t seed) {
  sc::Delaunay dt;
  dt.insert_range(box_points(n, seed));
  return sr::refine(dt, sr::RefineParams{}, s);
}
}  // namespace

namespace {
// Wraps the snow-globe strategy: on sampled insertions, solves the same placement
// problem by brute force and compares with the branch-and-bound answer.
class Comparing final : public Wrapping {
 public:
  explicit Comparing(sr::StrategyKind kind) : Wrapping(kind), kind_(kind) {}
  const char* name() const noexcept override { return "comparing"; }
  sr::Placement place(const sr::StrategyContext& ctx, const sr::PoorTet& t) override {
    const auto objective = kind_ == sr::StrategyKind::SnowGlobeAngle ? sr::PlacementObjective::Angle
                                                                     : sr::PlacementObjective::Distance;
    // Every other insertion: the problem without forbidden regions, and with the three
    // nearest the picking centre (each region brings four primitives: brute force on
    // all of them, C(200, 4) combinations, would take minutes per problem).
    if (calls_++ % 2 == 0)
      for (bool forbid : {true, false}) {
        auto pp = sr::placement_problem(ctx.mesh, ctx.params, t, objective, ctx.params.sigma_bar, forbid, 3);
        if (!pp) continue;
        const ss::Problem& pb = pp->problem;
        const std::size_t size = pb.sites().size() + pb.weighted_planes().size() + pb.primitives().size();
        if (size > 45) continue;
        const ss::SolverResult fast = ss::solve_branch_and_bound(pb);
        const ss::SolverResult brute = ss::solve_brute_force(pb);
        EXPECT_EQ(fast.status, brute.status);
        if (fast.status == ss::SolverResult::Status::Optimal && brute.status == fast.status) {
          EXPECT_LE(fast.value_lo, brute.value_hi) << "instance " << compared;
          EXPECT_LE(brute.value_lo, fast.value_hi) << "instance " << compared;
        }
        ++compared;
        with_forbidden += forbid && pp->facets > 0;
      }
    return inner(ctx, t);
  }
  int compared = 0, with_forbidden = 0;

 private:
  int calls_ = 0;
  sr::StrategyKind kind_;
};
}  // namespace

TEST(Refiner, SnowGlobePlacementEqualsBruteForce) {
  for (sr::StrategyKind kind : {sr::StrategyKind::SnowGlobeDistance, sr::StrategyKind::SnowGlobeAngle}) {
    sc::Delaunay dt;
    dt.insert_range(box_points(12, st::test_seed(21)));
    sr::RefineParams params;
    params.rho_bar = 2.0;
    Comparing strategy(kind);
    const sr::RefineResult r = sr::refine(dt, params, strategy);
    EXPECT_FALSE(r.budget_exhausted);
    std::printf("%s: %d placements compared with brute force, %d with forbidden regions\n", sr::strategy_name(kind),
                strategy.compared, strategy.with_forbidden);
    EXPECT_GE(strategy.compared, 10) << "too few small placement problems to compare";
    EXPECT_GE(strategy.with_forbidden, 2);
  }
}

namespace {
// Wraps the snow-globe strategy: for every poor tet, the placement problem with the
// engine's boundary (no forbidden regions, so that only the boundary can empty it)
// against an oracle that knows the box and finds the mesh's subfacets (faces with a
// ghost across: the box's facets are axis-parallel, so no flat tets) and subsegments
// (edges on two of the box's facets) by looking at every tet.
class BoundaryChecking final : public Wrapping {
 public:
  BoundaryChecking(sr::Point3 box, std::uint64_t seed) : Wrapping(sr::StrategyKind::SnowGlobeDistance), box_(box), rng_(seed) {}
  const char* name() const noexcept override { return "boundary-checking"; }
  sr::Placement place(const sr::StrategyContext& ctx, const sr::PoorTet& t) override {
    const auto plain = sr::placement_problem(ctx.mesh, ctx.params, t, sr::PlacementObjective::Distance, 0, false);
    const auto bounded = sr::placement_problem(ctx.mesh, ctx.params, t, sr::PlacementObjective::Distance, 0, false,
                                               std::numeric_limits<std::size_t>::max(), ctx.boundary);
    EXPECT_EQ(plain.has_value(), bounded.has_value());
    if (bounded) {
      // No constraint twice: a repeated sphere only makes candidates on it exact ties.
      const auto& prims = bounded->problem.primitives();
      for (std::size_t a = 0; a < prims.size(); ++a)
        for (std::size_t b = 0; b < a; ++b)
          if (prims[a].kind == prims[b].kind && prims[a].v == prims[b].v && prims[a].s == prims[b].s && prims[a].w == prims[b].w)
            ++repeated;
    }
    if (plain && bounded) {
      collect(ctx.mesh);
      const ss::SolverResult r = ss::solve_branch_and_bound(bounded->problem);
      // Found empty without solving: the certified solver must agree.
      if (bounded->empty) {
        ++found_empty;
        EXPECT_EQ(r.status, ss::SolverResult::Status::Infeasible) << "a region flagged empty has a feasible point";
      }
      if (r.status == ss::SolverResult::Status::Optimal) {
        ++optimal;
        constrained += bounded->problem.primitives().size() > plain->problem.primitives().size();
        const double x[3] = {r.point[0], r.point[1], r.point[2]};
        EXPECT_TRUE(inside_box(x, 0)) << "placement " << x[0] << " " << x[1] << " " << x[2] << " leaves the box";
        EXPECT_FALSE(encroaches(x, -1e-12)) << "placement " << x[0] << " " << x[1] << " " << x[2] << " encroaches";
      } else if (r.status == ss::SolverResult::Status::Infeasible) {
        // Empty: no sampled point of the region without the boundary is inside the box
        // and off every diametral ball.
        const ss::Problem& pb = plain->problem;
        if (ss::solve_branch_and_bound(pb).status == ss::SolverResult::Status::Optimal) {
          ++emptied;
          const ss::Primitive& ball = pb.primitives()[0];  // the first ball of the region
          int hits = 0;
          for (int i = 0; i < 4000 && hits < 300; ++i) {
            ss::Vec3 y;
            for (int k = 0; k < 3; ++k) y[k] = ball.v[k] + ball.s * rng_.uniform(-1, 1);
            if (!pb.contains_point(y)) continue;
            ++hits;
            const double* yy = y.data();
            EXPECT_TRUE(!inside_box(yy, 1e-9) || encroaches(yy, 1e-7))
                << "the boundary emptied a region holding the admissible point " << y[0] << " " << y[1] << " " << y[2];
          }
        }
      }
    }
    return inner(ctx, t);
  }
  int optimal = 0, constrained = 0, emptied = 0, repeated = 0, found_empty = 0;

 private:
  bool inside_box(const double* x, double margin) const {
    for (int k = 0; k < 3; ++k)
      if (!(x[k] > margin * box_[k] && x[k] < box_[k] * (1 - margin))) return false;
    return true;
  }
  // Strictly inside a diametral ball by more than tol (relative to its radius).
  bool encroaches(const double* x, double tol) const {
    for (const auto& [c, r] : balls_) {
      const double d = std::hypot(x[0] - c[0], x[1] - c[1], x[2] - c[2]);
      if (d < r * (1 - tol)) return true;
    }
    return false;
  }
  void collect(const sc::Delaunay& m) {
    balls_.clear();
    auto on_face = [&](const double* p, int k) { return p[k] == 0 || p[k] == box_[k]; };
    m.for_each_finite_tet([&](sc::TetId t) {
      const sc::VertexId* v = m.vertices(t);
      for (int f = 0; f < 4; ++f) {
        if (!m.is_ghost(sc::tet_of(m.neighbors(t)[f]))) continue;
        sr::Point3 c;
        double r;
        ASSERT_TRUE(sr::triangle_circumcircle(m.point(v[sc::kFacetVertex[f][0]]), m.point(v[sc::kFacetVertex[f][1]]),
                                              m.point(v[sc::kFacetVertex[f][2]]), c, r));
        balls_.push_back({c, r});
      }
      for (const auto& e : sr::kTetEdges) {
        const double *a = m.point(v[e[0]]), *b = m.point(v[e[1]]);
        int shared = 0;
        for (int k = 0; k < 3; ++k) shared += on_face(a, k) && on_face(b, k) && a[k] == b[k];
        if (shared < 2) continue;
        balls_.push_back({{0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]), 0.5 * (a[2] + b[2])},
                          0.5 * std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2])});
      }
    });
  }
  sr::Point3 box_;
  st::Rng rng_;
  std::vector<std::pair<sr::Point3, double>> balls_;
};
}  // namespace

TEST(Refiner, SnowGlobePlacementAvoidsTheBoundary) {
  const std::uint64_t seed = st::test_seed(22);
  const sr::Point3 box = {1, 0.75, 0.5};  // dyadic: cocircular boundary points are exact, so are repeated balls
  sc::Delaunay dt;
  dt.insert_range(box_points(20, seed, box[0], box[1], box[2]));
  sr::RefineParams params;
  params.rho_bar = 1.6;
  BoundaryChecking strategy(box, seed);
  const sr::RefineResult r = sr::refine(dt, params, strategy);
  ASSERT_FALSE(r.budget_exhausted);
  std::printf("seed %llu: %d optimal placements (%d with boundary constraints), %d regions emptied by the boundary (%d "
              "found empty without solving)\n",
              static_cast<unsigned long long>(seed), strategy.optimal, strategy.constrained, strategy.emptied,
              strategy.found_empty);
  EXPECT_GE(strategy.constrained, 20);
  EXPECT_GE(strategy.emptied, 3);
  EXPECT_GE(strategy.found_empty, 1);
  EXPECT_EQ(strategy.repeated, 0) << "placement problems with a repeated primitive";
  EXPECT_EQ(r.quality.poor_rho, 0u);
  EXPECT_EQ(r.quality.slivers, 0u);
  check_inside_box(dt, box[0], box[1], box[2]);
  // The engine rejects only circumcentres: the strategy's last fallback, and tets
  // without a picking region.
  EXPECT_LE(r.stats.rejected_encroaching + r.stats.rejected_outside, r.stats.optimizer_failed + r.stats.picking_empty);
  EXPECT_GT(r.stats.optimizer_failed, 0u);
  EXPECT_EQ(r.stats.rejected_by_branch[static_cast<int>(sr::Branch::Circumcenter)],
            r.stats.rejected_encroaching + r.stats.rejected_outside)
      << "a rejected point that is not a circumcentre came from the optimizer";
  EXPECT_GT(r.stats.rejected_encroaching, 0u);
}

namespace {
// Wraps the snow-globe strategy: for every poor tet with a snow globe, the placement
// problem without forbidden regions and boundary is exactly snow globe ∩ picking ball,
// checked on random points against the two balls built independently from the tet --
// whether the problem states both balls or only the smaller one, which lies inside the
// other (the solver then never tests a redundant sphere).
class RegionChecking final : public Wrapping {
 public:
  explicit RegionChecking(std::uint64_t seed) : Wrapping(sr::StrategyKind::SnowGlobeDistance), rng_(seed) {}
  const char* name() const noexcept override { return "region-checking"; }
  sr::Placement place(const sr::StrategyContext& ctx, const sr::PoorTet& t) override {
    const auto pick = sr::picking_region(t.p.data(), ctx.params.gamma, ctx.params.delta);
    const auto globe = sr::snow_globe(t.p.data(), sr::smallest_facet(t.p.data()), ctx.params.rho_bar);
    const auto pp = sr::placement_problem(ctx.mesh, ctx.params, t, sr::PlacementObjective::Distance, 0, false);
    if (pick && globe && pp && !pp->torus) {
      ++problems;
      std::size_t balls = 0;
      for (const ss::Primitive& q : pp->problem.primitives()) balls += q.kind == ss::Primitive::Kind::Ball;
      one_ball += balls == 1;
      auto rel = [](const double* y, const sr::Ball& b) {  // signed distance to the sphere, relative to the radius
        return (std::sqrt(sq(y[0] - b.centre[0]) + sq(y[1] - b.centre[1]) + sq(y[2] - b.centre[2])) - b.radius) / b.radius;
      };
      for (int i = 0; i < 200; ++i) {
        ss::Vec3 y;
        for (int k = 0; k < 3; ++k) y[k] = pick->centre[k] + 1.2 * pick->radius * rng_.uniform(-1, 1);
        const double a = rel(y.data(), *pick), b = rel(y.data(), *globe);
        if (std::fabs(a) < 1e-9 || std::fabs(b) < 1e-9) continue;  // on a sphere: rounding decides
        const bool expected = a < 0 && b < 0;
        if (pp->problem.contains_point(y) != expected) ++wrong;
      }
    }
    return inner(ctx, t);
  }
  int problems = 0, one_ball = 0, wrong = 0;

 private:
  static double sq(double x) { return x * x; }
  st::Rng rng_;
};
}  // namespace

TEST(Refiner, PlacementRegionIsSnowGlobeAndPickingBall) {
  const std::uint64_t seed = st::test_seed(25);
  RegionChecking strategy(seed);
  const sr::RefineResult r = refine_box(strategy, 60, seed);
  ASSERT_FALSE(r.budget_exhausted);
  std::printf("seed %llu: %d placement problems, %d with the picking ball alone (inside the globe)\n",
              static_cast<unsigned long long>(seed), strategy.problems, strategy.one_ball);
  EXPECT_EQ(strategy.wrong, 0) << "sample points the problem's region misjudges";
  EXPECT_GE(strategy.problems, 20);
  EXPECT_GE(strategy.one_ball, 5);
  EXPECT_LT(strategy.one_ball, strategy.problems) << "no problem needed both balls: the test sees only one case";
}

namespace {
// Wraps the snow-globe strategy: for every poor tet, random points of its placement
// problem's region (no forbidden regions), their nearest site in the problem against
// their nearest vertex of the whole mesh by brute force. The problem keeps only the
// vertices that can be nearest somewhere in the region: a site wrongly left out shows
// as a point whose nearest vertex is missing.
class SitesChecking final : public Wrapping {
 public:
  explicit SitesChecking(std::uint64_t seed) : Wrapping(sr::StrategyKind::SnowGlobeDistance), rng_(seed) {}
  const char* name() const noexcept override { return "sites-checking"; }
  sr::Placement place(const sr::StrategyContext& ctx, const sr::PoorTet& t) override {
    const auto pick = sr::picking_region(t.p.data(), ctx.params.gamma, ctx.params.delta);
    const auto pp = sr::placement_problem(ctx.mesh, ctx.params, t, sr::PlacementObjective::Distance, 0, false);
    if (pick && pp) {
      ++problems;
      sites += pp->problem.sites().size();
      for (int i = 0; i < 100; ++i) {
        ss::Vec3 y;
        for (int k = 0; k < 3; ++k) y[k] = pick->centre[k] + pick->radius * rng_.uniform(-1, 1);
        if (!pp->problem.contains_point(y)) continue;
        ++points;
        double in_problem = INFINITY, in_mesh = INFINITY;
        for (const ss::Vec3& p : pp->problem.sites()) in_problem = std::min(in_problem, dist(y, p.data()));
        for (sc::VertexId v = 0; v < ctx.mesh.vertex_capacity(); ++v)
          if (ctx.mesh.in_mesh(v)) in_mesh = std::min(in_mesh, dist(y, ctx.mesh.point(v)));
        if (in_problem != in_mesh) ++wrong;
      }
    }
    return inner(ctx, t);
  }
  int problems = 0, points = 0, wrong = 0;
  std::size_t sites = 0;

 private:
  static double dist(const ss::Vec3& y, const double* p) {
    return std::sqrt((y[0] - p[0]) * (y[0] - p[0]) + (y[1] - p[1]) * (y[1] - p[1]) + (y[2] - p[2]) * (y[2] - p[2]));
  }
  st::Rng rng_;
};
}  // namespace

TEST(Refiner, PlacementSitesHoldEveryNearestVertex) {
  const std::uint64_t seed = st::test_seed(26);
  SitesChecking strategy(seed);
  const sr::RefineResult r = refine_box(strategy, 60, seed);
  ASSERT_FALSE(r.budget_exhausted);
  std::printf("seed %llu: %d placement problems, %.1f sites on average, %d sample points\n",
              static_cast<unsigned long long>(seed), strategy.problems,
              static_cast<double>(strategy.sites) / std::max(1, strategy.problems), strategy.points);
  EXPECT_EQ(strategy.wrong, 0) << "sample points whose nearest vertex the problem lacks";
  EXPECT_GE(strategy.problems, 20);
  EXPECT_GE(strategy.points, 1000);
}

namespace {
// Wraps the snow-globe strategy: each placement from a snow globe is checked against the
// problems the strategy's order defines, solved here one by one -- sigma_bar, then
// sigma_bar halved up to three times, then no forbidden regions: the answer is the
// optimum of the first of them with a feasible point (value within its enclosure; the
// solver's point, or one inside the region, exactly), whatever shortcuts the strategy
// takes.
class RelaxationChecking final : public Wrapping {
 public:
  RelaxationChecking() : Wrapping(sr::StrategyKind::SnowGlobeDistance) {}
  const char* name() const noexcept override { return "relaxation-checking"; }
  sr::Placement place(const sr::StrategyContext& ctx, const sr::PoorTet& t) override {
    const sr::Placement pl = inner(ctx, t);
    const bool from_globe = pl.branch == sr::Branch::SnowGlobe || pl.branch == sr::Branch::SnowGlobeRelaxed ||
                            pl.branch == sr::Branch::SnowGlobeUnforbidden;
    if (!from_globe) return pl;
    double sigma = ctx.params.sigma_bar;
    for (int level = 0; level <= 4; ++level, sigma *= 0.5) {
      const bool forbid = level < 4;
      const auto pp = sr::placement_problem(ctx.mesh, ctx.params, t, sr::PlacementObjective::Distance, sigma, forbid,
                                            std::numeric_limits<std::size_t>::max(), ctx.boundary);
      if (!pp || pp->torus) return pl;
      const ss::SolverResult r = ss::solve_branch_and_bound(pp->problem);
      if (r.status != ss::SolverResult::Status::Optimal) continue;
      const sr::Branch expected = level == 0 ? sr::Branch::SnowGlobe : (forbid ? sr::Branch::SnowGlobeRelaxed : sr::Branch::SnowGlobeUnforbidden);
      ++checked;
      relaxed += level > 0;
      double value = INFINITY;
      for (const ss::Vec3& p : pp->problem.sites())
        value = std::min(value, std::sqrt((pl.point[0] - p[0]) * (pl.point[0] - p[0]) + (pl.point[1] - p[1]) * (pl.point[1] - p[1]) +
                                          (pl.point[2] - p[2]) * (pl.point[2] - p[2])));
      // (The solver's own point may sit a rounding outside a thin region: then no double
      // point is inside, and it is left where it is.)
      const bool same = pl.point[0] == r.point[0] && pl.point[1] == r.point[1] && pl.point[2] == r.point[2];
      const double slack = 1e-12 * r.value_hi;
      if (pl.branch != expected || (!same && !pp->problem.contains_point({pl.point[0], pl.point[1], pl.point[2]})) ||
          value < r.value_lo - slack || value > r.value_hi + slack)
        ++wrong;
      return pl;
    }
    ++wrong;  // a snow-globe answer where every problem is empty
    return pl;
  }
  int checked = 0, relaxed = 0, wrong = 0;
};
}  // namespace

TEST(Refiner, SnowGlobePlacementIsTheFirstFeasibleRelaxation) {
  const std::uint64_t seed = st::test_seed(27);
  RelaxationChecking strategy;
  const sr::RefineResult r = refine_box(strategy, 150, seed);
  ASSERT_FALSE(r.budget_exhausted);
  std::printf("seed %llu: %d snow-globe placements checked, %d of them relaxed\n", static_cast<unsigned long long>(seed),
              strategy.checked, strategy.relaxed);
  EXPECT_EQ(strategy.wrong, 0) << "placements that are not the optimum of the first feasible relaxation";
  EXPECT_GE(strategy.checked, 100);
  EXPECT_GE(strategy.relaxed, 5);
}

namespace {
// Wraps the snow-globe strategy: for each point it places at sigma_bar (branch
// SnowGlobe, no torus), the faces of the point's cavity -- the faces of its star once
// inserted -- against the definition of a sliver, measured here on the new tets
// directly: no face g with rho(g) < rho_bar may make a tet (g, x) with circumradius
// below rho_bar l_g and volume below sigma_bar l_g^3 (x in g's forbidden region). This
// checks the whole chain of gathering faces, dropping those that cannot matter, and
// the solver keeping out of the rest.
class StarChecking final : public Wrapping {
 public:
  StarChecking() : Wrapping(sr::StrategyKind::SnowGlobeDistance) {}
  const char* name() const noexcept override { return "star-checking"; }
  sr::Placement place(const sr::StrategyContext& ctx, const sr::PoorTet& t) override {
    const sr::Placement pl = inner(ctx, t);
    if (pl.branch != sr::Branch::SnowGlobe) return pl;
    ++placements;
    std::vector<sc::TetId> cavity;
    ctx.mesh.conflict_region(pl.point.data(), cavity, t.v[0]);
    std::sort(cavity.begin(), cavity.end());
    const double rho_bar = ctx.params.rho_bar, sigma_bar = ctx.params.sigma_bar;
    for (sc::TetId c : cavity) {
      const sc::VertexId* v = ctx.mesh.vertices(c);
      for (int f = 0; f < 4; ++f) {
        if (std::binary_search(cavity.begin(), cavity.end(), sc::tet_of(ctx.mesh.neighbors(c)[f]))) continue;
        const sc::VertexId a = v[sc::kFacetVertex[f][0]], b = v[sc::kFacetVertex[f][1]], d = v[sc::kFacetVertex[f][2]];
        if (a == sc::kGhost || b == sc::kGhost || d == sc::kGhost) continue;
        const double *pa = ctx.mesh.point(a), *pb = ctx.mesh.point(b), *pd = ctx.mesh.point(d);
        sr::Point3 cc;
        double rg;
        if (!sr::triangle_circumcircle(pa, pb, pd, cc, rg)) continue;
        auto len = [](const double* p, const double* q) { return std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2])); };
        const double lg = std::min({len(pa, pb), len(pb, pd), len(pd, pa)});
        if (rg >= rho_bar * lg) continue;  // no forbidden region
        ++faces;
        const sr::TetQuality q = sr::tet_quality(pa, pb, pd, pl.point.data());
        if (q.circumradius < rho_bar * lg * (1 - 1e-6) && std::fabs(q.volume) < sigma_bar * lg * lg * lg * (1 - 1e-6)) ++slivers;
      }
    }
    return pl;
  }
  int placements = 0, faces = 0, slivers = 0;
};
}  // namespace

TEST(Refiner, SnowGlobePlacementMakesNoSliverInItsStar) {
  const std::uint64_t seed = st::test_seed(28);
  StarChecking strategy;
  const sr::RefineResult r = refine_box(strategy, 150, seed);
  ASSERT_FALSE(r.budget_exhausted);
  std::printf("seed %llu: %d snow-globe placements, %d faces of their stars checked\n", static_cast<unsigned long long>(seed),
              strategy.placements, strategy.faces);
  EXPECT_EQ(strategy.slivers, 0) << "new tets inside a forbidden region";
  EXPECT_GE(strategy.placements, 100);
}

namespace {
// Random points on the unit sphere: their hull has a vertex per point, each with about
// six hull edges (segments: no four points are coplanar), so nearly every vertex has two
// segments at less than 90 degrees -- the small input angles where midpoint splitting
// never ends (the hull of a smooth surface sample is like this).
std::vector<double> sphere_points(std::size_t n, std::uint64_t seed) {
  st::Rng rng(seed);
  std::vector<double> xyz;
  while (xyz.size() < 3 * n) {
    const double p[3] = {rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)};
    const double len = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    if (len > 1 || len < 0.1) continue;
    for (double c : p) xyz.push_back(c / len);
  }
  return xyz;
}

struct AcuteVertex {
  std::array<double, 3> p;
  double r;
};
// The oracle for the engine's protecting balls (domain.hpp), from the hull alone: the
// vertices with two hull edges at less than 90 degrees, each with the largest power of
// two at most 0.4 times its distance to the nearest other point (brute force).
std::vector<AcuteVertex> acute_vertices(const std::vector<double>& xyz) {
  sc::Delaunay dt;
  dt.insert_range(xyz);
  std::vector<std::vector<sc::VertexId>> nbr(dt.vertex_capacity());
  for (sc::TetId t = 0; t < dt.tet_capacity(); ++t) {
    if (dt.is_dead(t) || !dt.is_ghost(t)) continue;
    const sc::VertexId* v = dt.vertices(t);  // a hull triangle v[0..2]
    for (int i = 0; i < 3; ++i) nbr[v[i]].push_back(v[(i + 1) % 3]);
  }
  std::vector<AcuteVertex> out;
  const std::size_t n = xyz.size() / 3;
  for (sc::VertexId v = 0; v < n; ++v) {
    const double* p = &xyz[3 * v];
    bool acute = false;
    for (sc::VertexId a : nbr[v])
      for (sc::VertexId b : nbr[v]) {
        const double* q = &xyz[3 * a];
        const double* s = &xyz[3 * b];
        if (a != b && (q[0] - p[0]) * (s[0] - p[0]) + (q[1] - p[1]) * (s[1] - p[1]) + (q[2] - p[2]) * (s[2] - p[2]) > 0) acute = true;
      }
    if (!acute) continue;
    double nn = INFINITY;
    for (std::size_t w = 0; w < n; ++w)
      if (w != v) nn = std::min(nn, std::hypot(xyz[3 * w] - p[0], xyz[3 * w + 1] - p[1], xyz[3 * w + 2] - p[2]));
    double r = 1;
    while (r > 0.4 * nn) r /= 2;
    while (2 * r <= 0.4 * nn) r *= 2;
    out.push_back({{p[0], p[1], p[2]}, r});
  }
  return out;
}
}  // namespace

// Small input angles: refinement ends (it ran to its budget before the protecting
// balls), never puts a Steiner point strictly inside a protecting ball, and the only
// tets it leaves poor touch one (a vertex within 1.5 radii of the acute vertex: the
// pieces of its segments end on the ball's sphere).
TEST(Refiner, SmallInputAnglesEndWithPoorTetsOnlyAtTheirVertices) {
  const std::uint64_t seed = st::test_seed(26);
  const std::vector<double> xyz = sphere_points(120, seed);
  const std::vector<AcuteVertex> acute = acute_vertices(xyz);
  ASSERT_GT(acute.size(), 60u) << "the input should have many small angles";
  for (sr::StrategyKind kind : {sr::StrategyKind::Circumcenter, sr::StrategyKind::SnowGlobeDistance}) {
    sc::Delaunay dt;
    dt.insert_range(xyz);
    sr::RefineParams params;
    params.strategy = kind;
    params.max_steiner = 200'000;
    const sr::RefineResult r = sr::refine(dt, params);
    std::printf("seed %llu, %s: %zu acute vertices, %llu Steiner points, %zu poor tets left, %llu points refused in the balls\n",
                static_cast<unsigned long long>(seed), sr::strategy_name(kind), acute.size(),
                static_cast<unsigned long long>(r.stats.steiner), r.quality.poor_rho,
                static_cast<unsigned long long>(r.stats.protected_refusals));
    ASSERT_FALSE(r.budget_exhausted);
    EXPECT_EQ(r.stats.protected_vertices, acute.size());
    EXPECT_TRUE(sc::check_validity(dt).valid());
    auto dist = [](const double* x, const AcuteVertex& a) { return std::hypot(x[0] - a.p[0], x[1] - a.p[1], x[2] - a.p[2]); };
    std::size_t inside = 0;
    for (sc::VertexId v = xyz.size() / 3; v < dt.vertex_capacity(); ++v)
      for (const AcuteVertex& a : acute) inside += dist(dt.point(v), a) < a.r * (1 - 1e-6);
    EXPECT_EQ(inside, 0u) << "Steiner points strictly inside a protecting ball";
    std::size_t poor = 0, away = 0;
    const std::vector<sc::TetId>& flat = r.flat_boundary_tets;
    dt.for_each_finite_tet([&](sc::TetId t) {
      if (std::binary_search(flat.begin(), flat.end(), t)) return;
      const sc::VertexId* v = dt.vertices(t);
      const sr::TetQuality q = sr::tet_quality(dt.point(v[0]), dt.point(v[1]), dt.point(v[2]), dt.point(v[3]));
      const bool sliver = kind != sr::StrategyKind::Circumcenter && q.sigma < params.sigma_bar;
      if (q.rho < params.rho_bar && !sliver) return;
      ++poor;
      bool near = false;
      for (int i = 0; i < 4 && !near; ++i)
        for (const AcuteVertex& a : acute) near |= dist(dt.point(v[i]), a) <= 1.5 * a.r * (1 + 1e-12);  // (a rounded piece midpoint)
      away += !near;
    });
    EXPECT_GT(poor, 0u) << "no tet left poor: the test no longer sees the small angles";
    EXPECT_EQ(away, 0u) << "poor tets left away from every small angle";
  }
}

// Facets meeting at a small dihedral angle split each other without end (each split
// point encroaches the other facet's piece next to their segment): a tet domain with a
// 45-degree dihedral angle refined to a volume bound went past 200,000 insertions. A
// segment under 60 degrees is covered by protecting balls and split only at their
// centres; refinement ends, with no other Steiner point next to the segment.
TEST(Refiner, SharpSegmentsEndRefinement) {
  for (double theta : {10.0, 25.0, 45.0, 70.0}) {
    const double t = theta * std::numbers::pi / 180;
    const std::vector<double> xyz = {0, 0, 0, 1, 0, 0, 0.5, 1, 0, 0.5, std::cos(t), std::sin(t)};
    sc::Delaunay dt;
    dt.insert_range(xyz);
    // The oracle: the input tet's own dihedral angles under 60 degrees (none near it).
    const sr::TetQuality q = only_tet_quality(dt);
    std::size_t sharp = 0;
    for (double a : q.dihedral) {
      ASSERT_GT(std::fabs(a * 180 / std::numbers::pi - 60), 1) << "theta " << theta;
      sharp += a < std::numbers::pi / 3;
    }
    sr::RefineParams params;
    params.max_volume = 1e-4;
    params.max_steiner = 100'000;
    sr::EventLog log;
    const sr::RefineResult r = sr::refine(dt, params, &log);
    check_log(log, params);
    std::printf("theta %g: %zu sharp segments, %llu Steiner points, %zu poor and %zu too large tets left\n", theta, sharp,
                static_cast<unsigned long long>(r.stats.steiner), r.quality.poor_rho, r.quality.too_large);
    ASSERT_FALSE(r.budget_exhausted) << "theta " << theta;
    EXPECT_EQ(r.stats.protected_segments, sharp) << "theta " << theta;
    EXPECT_GT(r.stats.steiner, 150u) << "theta " << theta << ": the domain was hardly refined";
    EXPECT_TRUE(sc::check_validity(dt).valid());
    if (theta < 60) {
      // Edge ab (the x axis from 0 to 1) is sharp; c and d are 1 from it, so its balls
      // have radius 1/16, centres that apart: they cover the tube of radius sqrt(3)/32
      // around it, and no Steiner point off ab comes closer. On ab: only inner centres,
      // at multiples of 1/16.
      std::size_t on_edge = 0;
      for (sc::VertexId w = 4; w < dt.vertex_capacity(); ++w) {
        if (!dt.in_mesh(w)) continue;
        const double* p = dt.point(w);
        const double x = std::clamp(p[0], 0.0, 1.0), d = std::hypot(p[0] - x, p[1], p[2]);
        if (d < 1e-12) {  // on ab: a split of it, which must be at a ball's centre
          ++on_edge;
          EXPECT_NEAR(p[0] * 16, std::round(p[0] * 16), 1e-9) << "theta " << theta << ", vertex " << w;
          continue;
        }
        ASSERT_GE(d, std::sqrt(3.0) / 32 * (1 - 1e-6)) << "theta " << theta << ", vertex " << w;
      }
      EXPECT_GT(on_edge, 0u) << "theta " << theta << ": the sharp segment was never split";
      // The splits count against the budget like any insertion.
      sc::Delaunay small;
      small.insert_range(xyz);
      sr::RefineParams three = params;
      three.max_steiner = 3;
      const sr::RefineResult b = sr::refine(small, three);
      EXPECT_TRUE(b.budget_exhausted);
      EXPECT_EQ(b.stats.steiner, 3u);
    }
  }
}

// A needle 1e-6 long and 1e-8 thick at 5e5 from the origin, where a double's ulp is
// 6e-11: its hull segments lie a rounding error apart and encroach each other, and
// without the size floor on boundary splits they split each other down to neighbouring
// doubles, each split's cavity thousands of tets (this needle used up the budget of
// 3,000; a fuzzed one like it took 1.2 s for 4,000 splits and did not reach 5,000 in
// 100 s). Now the splits stop at the floor and refinement ends, the tets there left as
// they are.
TEST(Refiner, BoundarySplitsStopAtTheSizeFloor) {
  const std::uint64_t seed = st::test_seed(47);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> xyz;
  for (int i = 0; i < 31; ++i)
    for (double scale : {1e-6, 1e-8, 1e-8}) xyz.push_back(-5e5 + scale * u(rng));
  sc::Delaunay dt;
  dt.insert_range(xyz);
  sr::RefineParams params;
  params.max_steiner = 3000;
  const sr::RefineResult r = sr::refine(dt, params);
  std::printf("needle: %llu Steiner points, %llu boundary splits refused at the size floor %g\n",
              static_cast<unsigned long long>(r.stats.steiner), static_cast<unsigned long long>(r.stats.boundary_below_size_floor),
              r.stats.size_floor);
  EXPECT_FALSE(r.budget_exhausted);
  EXPECT_GT(r.stats.boundary_below_size_floor, 0u);
  EXPECT_GE(r.stats.boundary_splits_refused, r.stats.boundary_below_size_floor);
  EXPECT_TRUE(sc::check_validity(dt).valid());
}

// The torus placements' small box budget is the only source of approximate answers
// (a good feasible point, a wider certified enclosure); without the torus fallback
// every solve is exact.
TEST(Refiner, OnlyTorusPlacementsAreApproximate) {
  const std::uint64_t seed = st::test_seed(24);
  for (bool torus : {true, false}) {
    sc::Delaunay dt;
    dt.insert_range(box_points(60, seed));
    sr::RefineParams params;
    params.strategy = sr::StrategyKind::SnowGlobeDistance;
    params.torus_fallback = torus;
    const sr::RefineResult r = sr::refine(dt, params);
    ASSERT_FALSE(r.budget_exhausted);
    std::printf("torus fallback %s: %llu torus placements, %llu of %llu solves approximate\n", torus ? "on" : "off",
                static_cast<unsigned long long>(r.stats.torus_fallbacks), static_cast<unsigned long long>(r.stats.solver_approximate),
                static_cast<unsigned long long>(r.stats.solves));
    if (torus) {
      EXPECT_GT(r.stats.torus_fallbacks, 0u);
      EXPECT_GT(r.stats.solver_approximate, 0u);
    } else {
      EXPECT_EQ(r.stats.torus_fallbacks, 0u);
      EXPECT_EQ(r.stats.solver_approximate, 0u);
    }
    EXPECT_LT(r.stats.solver_approximate, r.stats.solves);
    EXPECT_EQ(r.quality.poor_rho, 0u);
    EXPECT_EQ(r.quality.slivers, 0u);
  }
}

// The final quality summary against the refined mesh measured here tet by tet, with
// textbook formulas: each dihedral angle from the two other vertices projected onto the
// plane across its edge, the circumradius from the circumcentre's closed form. Every
// tet is counted once in the rho and sigma histograms and six times in the dihedral one,
// each in its bin (a value within 1e-9 of a bin edge may fall either side).
TEST(Refiner, FinalQualityHistogramsCountEveryTet) {
  const std::uint64_t seed = st::test_seed(29);
  sc::Delaunay dt;
  dt.insert_range(box_points(80, seed));
  const sr::RefineParams params;
  const sr::RefineResult r = sr::refine(dt, params);
  ASSERT_FALSE(r.budget_exhausted);
  const sr::FinalQuality& q = r.quality;
  using V = std::array<double, 3>;
  auto sub = [](const double* a, const double* b) { return V{a[0] - b[0], a[1] - b[1], a[2] - b[2]}; };
  auto dot = [](const V& a, const V& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; };
  auto cross = [](const V& a, const V& b) { return V{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}; };
  std::vector<std::uint64_t> dihedral(36, 0), rho(25, 0), sigma(30, 0);
  std::size_t tets = 0, near_edge = 0, near_rho = 0, near_sigma = 0;
  double min_angle = 180, max_angle = 0;
  auto bin = [](double x, double lo, double width, std::size_t n) {
    return static_cast<std::size_t>(std::clamp<long>(static_cast<long>(std::floor((x - lo) / width)), 0, static_cast<long>(n) - 1));
  };
  dt.for_each_finite_tet([&](sc::TetId t) {
    if (std::binary_search(r.flat_boundary_tets.begin(), r.flat_boundary_tets.end(), t)) return;
    ++tets;
    const sc::VertexId* v = dt.vertices(t);
    const double* p[4] = {dt.point(v[0]), dt.point(v[1]), dt.point(v[2]), dt.point(v[3])};
    double l = INFINITY;
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) {
        const V e = sub(p[j], p[i]);
        l = std::min(l, std::sqrt(dot(e, e)));
        int k = 0;
        while (k == i || k == j) ++k;
        int m = k + 1;
        while (m == i || m == j) ++m;
        const double ee = dot(e, e);
        V a = sub(p[k], p[i]), b = sub(p[m], p[i]);
        const double ta = dot(a, e) / ee, tb = dot(b, e) / ee;
        for (int c = 0; c < 3; ++c) a[c] -= ta * e[c], b[c] -= tb * e[c];
        const V ab = cross(a, b);
        const double deg = std::atan2(std::sqrt(dot(ab, ab)), dot(a, b)) * (180.0 / 3.14159265358979323846);
        min_angle = std::min(min_angle, deg), max_angle = std::max(max_angle, deg);
        const double off = deg / 5 - std::round(deg / 5);
        if (std::fabs(off) * 5 < 1e-9) ++near_edge;
        ++dihedral[bin(deg, 0, 5, 36)];
      }
    const V u = sub(p[1], p[0]), w1 = sub(p[2], p[0]), w2 = sub(p[3], p[0]);
    const double det = dot(u, cross(w1, w2));
    V c{};
    const V a1 = cross(w1, w2), a2 = cross(w2, u), a3 = cross(u, w1);
    for (int k = 0; k < 3; ++k) c[k] = (dot(u, u) * a1[k] + dot(w1, w1) * a2[k] + dot(w2, w2) * a3[k]) / (2 * det);
    const double R = std::sqrt(dot(c, c)), rho_t = R / l, sigma_t = std::fabs(det) / 6 / (l * l * l) / sr::kRegularSigma;
    near_rho += std::fabs(rho_t * 10 - std::round(rho_t * 10)) < 1e-9;
    near_sigma += std::fabs(sigma_t * 10 - std::round(sigma_t * 10)) < 1e-9;
    ++rho[bin(rho_t, 0.6, 0.1, 25)];
    ++sigma[bin(sigma_t, 0, 0.1, 30)];
  });
  EXPECT_EQ(q.tets, tets);
  EXPECT_NEAR(q.min_dihedral_deg, min_angle, 1e-7);
  EXPECT_NEAR(q.max_dihedral_deg, max_angle, 1e-7);
  auto differ = [](const std::vector<std::uint64_t>& a, const std::vector<std::uint64_t>& b) {
    std::uint64_t d = 0;
    for (std::size_t i = 0; i < a.size(); ++i) d += a[i] > b[i] ? a[i] - b[i] : b[i] - a[i];
    return d;
  };
  ASSERT_EQ(q.dihedral_deg.counts.size(), 36u);
  ASSERT_EQ(q.rho.counts.size(), 25u);
  ASSERT_EQ(q.sigma_normalized.counts.size(), 30u);
  std::uint64_t total = 0;
  for (std::uint64_t n : q.dihedral_deg.counts) total += n;
  EXPECT_EQ(total, 6 * tets);
  EXPECT_LE(differ(q.dihedral_deg.counts, dihedral), 2 * near_edge) << "dihedral angles binned elsewhere";
  EXPECT_LE(differ(q.rho.counts, rho), 2 * near_rho) << "radius-edge ratios binned elsewhere";
  EXPECT_LE(differ(q.sigma_normalized.counts, sigma), 2 * near_sigma) << "volume-edge ratios binned elsewhere";
  std::printf("seed %llu: %zu tets; within 1e-9 of a bin edge: %zu dihedral angles, %zu rho, %zu sigma\n",
              static_cast<unsigned long long>(seed), tets, near_edge, near_rho, near_sigma);
}

TEST(Refiner, MinimumDihedralAngleBound) {
  const std::uint64_t seed = st::test_seed(23);
  for (sr::StrategyKind kind : {sr::StrategyKind::LiTeng, sr::StrategyKind::SnowGlobeDistance}) {
    sc::Delaunay dt;
    dt.insert_range(box_points(kind == sr::StrategyKind::LiTeng ? 200 : 40, seed));
    sr::RefineParams params;
    params.strategy = kind;
    params.rho_bar = 1.4;
    params.min_dihedral_deg = 12;
    const sr::RefineResult r = sr::refine(dt, params);
    ASSERT_FALSE(r.budget_exhausted);
    EXPECT_EQ(r.quality.poor_rho, 0u);
    EXPECT_EQ(r.quality.small_dihedral, 0u);
    EXPECT_GE(r.quality.min_dihedral_deg, 12.0) << sr::strategy_name(kind) << ", seed " << seed;
    EXPECT_TRUE(sc::check_validity(dt).valid());
  }
  // The bound is a property of the sliver-removing strategies only; circumcentres keep
  // their slivers (and say so).
  sc::Delaunay dt;
  dt.insert_range(box_points(200, seed));
  sr::RefineParams params;
  params.strategy = sr::StrategyKind::Circumcenter;
  params.min_dihedral_deg = 12;
  const sr::RefineResult r = sr::refine(dt, params);
  EXPECT_GT(r.quality.small_dihedral, 0u);
  EXPECT_THROW(sr::refine(dt, [] { sr::RefineParams p; p.min_dihedral_deg = 75; return p; }()), std::invalid_argument);
}

// Whether a tet at vertex v is good by rho (< 1.4) but has a dihedral angle under
// bound_deg (only those with sigma >= 0.02 count), or, with sigma_too, any sigma < 0.02:
// the tets a placement is to avoid making. Margins keep rounding out of it (the tets'
// vertex order differs from the placement's). Brute force over v's star.
bool star_makes_sliver(const sc::Delaunay& dt, sc::VertexId v, double bound_deg, bool sigma_too) {
  const double below = (bound_deg - 1e-6) * std::numbers::pi / 180;
  std::vector<sc::TetId> star;
  dt.incident_tets(v, star);
  for (sc::TetId t : star) {
    if (dt.is_ghost(t)) continue;
    const sc::VertexId* w = dt.vertices(t);
    const sr::TetQuality q = sr::tet_quality(dt.point(w[0]), dt.point(w[1]), dt.point(w[2]), dt.point(w[3]));
    if (!(q.rho < 1.4 * (1 - 1e-9))) continue;
    if (sigma_too ? (q.min_dihedral < below || q.sigma < 0.02 * (1 - 1e-9)) : (q.sigma > 0.02 * (1 + 1e-9) && q.min_dihedral < below))
      return true;
  }
  return false;
}

// RefineParams::dihedral_retries. Oracle: after every insertion that the snow globe
// moved clear of small angles (dihedral_cleared went up), no tet at the new vertex is
// good by rho and sigma yet has an angle below the bound -- the tets such a placement
// would otherwise have made, which the engine would then process again. Without retries
// the same check finds such vertices, so it can fail.
TEST(Refiner, DihedralRetriesSteerClearOfSmallAngles) {
  const std::uint64_t seed = st::test_seed(29);
  constexpr double kBound = 10;
  struct Run {
    std::size_t vertices = 0, checked = 0, offending_vertices = 0;
    sr::RefineStats stats;
  };
  auto run = [&](int retries) {
    sc::Delaunay dt;
    dt.insert_range(box_points(300, seed));
    sr::RefineParams params;
    params.min_dihedral_deg = kBound;
    params.dihedral_retries = retries;
    params.progress_interval = 1;
    Run out;
    std::uint64_t cleared = 0;
    params.progress = [&](const sr::RefineStats& s) {  // after every insertion
      const bool moved = s.dihedral_cleared > cleared;
      cleared = s.dihedral_cleared;
      if (s.steiner == 0 || (retries > 0 && !moved)) return true;  // without retries: every vertex
      const sc::VertexId v = static_cast<sc::VertexId>(dt.vertex_capacity() - 1);
      if (!dt.in_mesh(v)) return true;
      ++out.checked;
      if (star_makes_sliver(dt, v, kBound, false)) ++out.offending_vertices;
      return true;
    };
    sr::EventLog log;
    const sr::RefineResult r = sr::refine(dt, params, &log);
    EXPECT_FALSE(r.budget_exhausted);
    EXPECT_EQ(r.quality.poor_rho, 0u);
    EXPECT_EQ(r.quality.small_dihedral, 0u);
    EXPECT_TRUE(sc::check_validity(dt).valid());
    check_log(log, params);  // the moved points stay in the picking region, the order stays
    check_inside_box(dt, 1, 1, 1);
    out.vertices = r.quality.vertices;
    out.stats = r.stats;
    return out;
  };
  const Run off = run(0), on = run(3);
  std::printf("seed %llu: %zu vertices without retries (%zu of %zu new vertices with a good tet under %g deg), "
              "%zu with 3 (%llu placements offending, %llu cleared, %llu solves; %zu of those %zu)\n",
              static_cast<unsigned long long>(seed), off.vertices, off.offending_vertices, off.checked, kBound,
              on.vertices, static_cast<unsigned long long>(on.stats.dihedral_offending),
              static_cast<unsigned long long>(on.stats.dihedral_cleared),
              static_cast<unsigned long long>(on.stats.dihedral_resolves), on.offending_vertices, on.checked);
  EXPECT_EQ(off.stats.dihedral_offending + off.stats.dihedral_cleared + off.stats.dihedral_resolves, 0u);
  EXPECT_GT(off.offending_vertices, 0u) << "the oracle finds the tets retries avoid";
  EXPECT_GT(on.stats.dihedral_cleared, 0u);
  EXPECT_GE(on.stats.dihedral_resolves, on.stats.dihedral_cleared);
  EXPECT_LE(on.stats.dihedral_cleared, on.stats.dihedral_offending);
  EXPECT_EQ(on.checked, on.stats.dihedral_cleared) << "every cleared placement was inserted as placed";
  EXPECT_EQ(on.offending_vertices, 0u);
  EXPECT_LT(on.stats.dihedral_slivers_processed, off.stats.dihedral_slivers_processed);
  EXPECT_GT(off.stats.dihedral_slivers_processed, 0u);
  EXPECT_LT(on.vertices, off.vertices);
}

// Li-Teng with a dihedral bound: a try is accepted only when no new tet good by rho has
// sigma < sigma_bar or an angle under the bound. Oracle: the star of every vertex so
// accepted (PickingRandom) has no such tet (brute force over the new vertex's tets).
TEST(Refiner, LiTengTriesAvoidSmallDihedralAngles) {
  const std::uint64_t seed = st::test_seed(31);
  constexpr double kBound = 10;
  sc::Delaunay dt;
  dt.insert_range(box_points(200, seed));
  sr::RefineParams params;
  params.strategy = sr::StrategyKind::LiTeng;
  params.min_dihedral_deg = kBound;
  params.progress_interval = 1;
  std::uint64_t accepted = 0, checked = 0, offending = 0;
  params.progress = [&](const sr::RefineStats& s) {
    const std::uint64_t now = s.by_branch[static_cast<int>(sr::Branch::PickingRandom)];
    const bool fresh = now > accepted;
    accepted = now;
    if (!fresh) return true;
    const sc::VertexId v = static_cast<sc::VertexId>(dt.vertex_capacity() - 1);
    ++checked;
    if (star_makes_sliver(dt, v, kBound, true)) ++offending;
    return true;
  };
  const sr::RefineResult r = sr::refine(dt, params);
  std::printf("seed %llu: %zu vertices, %llu accepted tries checked, %llu with a sliver in their star\n",
              static_cast<unsigned long long>(seed), r.quality.vertices, static_cast<unsigned long long>(checked),
              static_cast<unsigned long long>(offending));
  EXPECT_FALSE(r.budget_exhausted);
  EXPECT_EQ(r.quality.small_dihedral, 0u);
  EXPECT_GT(checked, 100u);
  EXPECT_EQ(offending, 0u);
  EXPECT_TRUE(sc::check_validity(dt).valid());
}

TEST(Refiner, DihedralRetriesNeedADihedralBound) {
  const std::uint64_t seed = st::test_seed(30);
  auto run = [&](int retries) {
    sc::Delaunay dt;
    dt.insert_range(box_points(100, seed));
    sr::RefineParams params;
    params.dihedral_retries = retries;
    return sr::refine(dt, params);
  };
  const sr::RefineResult a = run(0), b = run(5);
  EXPECT_EQ(a.quality.vertices, b.quality.vertices) << "seed " << seed;
  EXPECT_EQ(a.quality.tets, b.quality.tets);
  EXPECT_EQ(a.stats.solves, b.stats.solves);
  EXPECT_EQ(b.stats.dihedral_offending + b.stats.dihedral_resolves, 0u);
  for (int bad : {-1, 17}) {
    sc::Delaunay dt;
    dt.insert_range(box_points(10, seed));
    sr::RefineParams params;
    params.min_dihedral_deg = 10;
    params.dihedral_retries = bad;
    EXPECT_THROW(sr::refine(dt, params), std::invalid_argument) << bad;
  }
}

// --- The constructions -----------------------------------------------------------------

TEST(Construction, SnowGlobePassesThroughTheSmallestFacet) {
  st::Rng rng(st::test_seed(31));
  int built = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    sr::Point3 p[4];
    for (auto& q : p)
      for (double& x : q) x = rng.uniform(-1, 1);
    const int opp = sr::smallest_facet(p);
    const double rho = 1.4;
    const auto ball = sr::snow_globe(p, opp, rho);
    // The facet holds the shortest edge.
    const sr::TetQuality q = sr::tet_quality(p[0].data(), p[1].data(), p[2].data(), p[3].data());
    const int e = q.shortest_edge_index;
    EXPECT_NE(sr::kTetEdges[e][0], opp);
    EXPECT_NE(sr::kTetEdges[e][1], opp);
    if (!ball) continue;
    ++built;
    EXPECT_NEAR(ball->radius, rho * q.shortest_edge, 1e-12);
    for (int s = 0; s < 4; ++s) {
      if (s == opp) continue;
      const double d = std::sqrt(std::pow(ball->centre[0] - p[s][0], 2) + std::pow(ball->centre[1] - p[s][1], 2) +
                                 std::pow(ball->centre[2] - p[s][2], 2));
      EXPECT_NEAR(d, ball->radius, 1e-9 * (1 + ball->radius));
    }
  }
  EXPECT_GT(built, 100);
}

TEST(Construction, ForbiddenRegionIsWhereSliversForm) {
  // Sample points: inside the forbidden region of g exactly when the tet (g, x) has
  // circumradius < rho_bar * l_g and volume < sigma_bar * l_g^3 (away from the boundary).
  st::Rng rng(st::test_seed(32));
  const double a[3] = {0, 0, 0}, b[3] = {1, 0, 0}, c[3] = {0.4, 0.9, 0};
  const double rho = 1.4, sigma = 0.05;
  const auto fr = sr::forbidden_region(a, b, c, rho, sigma);
  ASSERT_TRUE(fr);
  int inside = 0;
  for (int i = 0; i < 20000; ++i) {
    const double x[3] = {rng.uniform(-1, 2), rng.uniform(-1, 2), rng.uniform(-0.3, 0.3)};
    auto in_ball = [&](const sr::Ball& B) {
      return std::pow(x[0] - B.centre[0], 2) + std::pow(x[1] - B.centre[1], 2) + std::pow(x[2] - B.centre[2], 2) <
             B.radius * B.radius;
    };
    const double dist = fr->normal[0] * x[0] + fr->normal[1] * x[1] + fr->normal[2] * x[2] - fr->offset;
    const bool predicted = (in_ball(fr->plus) != in_ball(fr->minus)) && std::fabs(dist) < fr->half_width;
    double cc[3];
    if (!sr::circumcenter(a, b, c, x, cc)) continue;
    const double R = std::sqrt(cc[0] * cc[0] + cc[1] * cc[1] + cc[2] * cc[2]);
    const double lg = 0.9848857801796104;  // |ac|, the shortest edge of g
    const double vol = std::fabs(sr::tet_quality(a, b, c, x).volume);
    const double margin_r = std::fabs(R - rho * lg), margin_v = std::fabs(vol - sigma * lg * lg * lg);
    if (margin_r < 1e-6 || margin_v < 1e-9) continue;
    const bool actual = R < rho * lg && vol < sigma * lg * lg * lg;
    EXPECT_EQ(predicted, actual) << x[0] << " " << x[1] << " " << x[2];
    inside += actual;
  }
  EXPECT_GT(inside, 100);
}

TEST(Construction, SpindleTorusIsTheAngleLocus) {
  st::Rng rng(st::test_seed(33));
  const double a[3] = {0.1, -0.2, 0.3}, b[3] = {0.8, 0.4, -0.1};
  const double rho = 1.4;
  const sr::SpindleTorus torus = sr::spindle_torus(a, b, rho);
  const double theta = std::asin(1.0 / (2 * rho));
  int inside = 0;
  for (int i = 0; i < 20000; ++i) {
    const double x[3] = {rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-2, 2)};
    double u[3], v[3];
    for (int k = 0; k < 3; ++k) u[k] = a[k] - x[k], v[k] = b[k] - x[k];
    const double angle = std::acos((u[0] * v[0] + u[1] * v[1] + u[2] * v[2]) /
                                   std::sqrt((u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2])));
    if (std::fabs(angle - theta) < 1e-6) continue;
    EXPECT_EQ(sr::inside_spindle_torus(torus, x), angle > theta);
    inside += angle > theta;
    // The meridian ball towards x lies inside the torus and holds x when the torus does.
    const auto ball = sr::torus_meridian_ball(torus, x);
    ASSERT_TRUE(ball);
    const double d2 = std::pow(x[0] - ball->centre[0], 2) + std::pow(x[1] - ball->centre[1], 2) + std::pow(x[2] - ball->centre[2], 2);
    if (std::fabs(std::sqrt(d2) - ball->radius) > 1e-9) {
      EXPECT_EQ(d2 < ball->radius * ball->radius, angle > theta);
    }
  }
  EXPECT_GT(inside, 1000);
}

TEST(Construction, PickingRegionKeepsItsDistance) {
  st::Rng rng(st::test_seed(34));
  int capped = 0, uncapped = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    sr::Point3 p[4];
    for (auto& q : p)
      for (double& x : q) x = rng.uniform(-1, 1);
    // Whole-range and boundary values of both parameters.
    const double gamma = trial % 4 == 0 ? 1.0 : (trial % 4 == 1 ? 0.0 : rng.uniform(0, 1));
    const double delta = trial % 3 == 0 ? 1.0 : rng.uniform(0.01, 1);
    const auto ball = sr::picking_region(p, gamma, delta);
    const sr::TetQuality q = sr::tet_quality(p[0].data(), p[1].data(), p[2].data(), p[3].data());
    const double R = q.circumradius, l = q.shortest_edge;
    const double want = std::min(R - gamma * l, delta * R);
    if (!(want > 0)) {
      EXPECT_FALSE(ball) << "trial " << trial;
      continue;
    }
    ASSERT_TRUE(ball) << "trial " << trial;
    EXPECT_NEAR(ball->radius, want, 1e-9 * R);
    (delta * R < R - gamma * l ? capped : uncapped)++;
    for (const auto& v : p) {
      const double d = std::sqrt(std::pow(ball->centre[0] - v[0], 2) + std::pow(ball->centre[1] - v[1], 2) +
                                 std::pow(ball->centre[2] - v[2], 2));
      EXPECT_GE(d - ball->radius, std::max(gamma * l, (1 - delta) * R) - 1e-9 * R) << "trial " << trial;
    }
  }
  EXPECT_GT(capped, 100);
  EXPECT_GT(uncapped, 100);
}
