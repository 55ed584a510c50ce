// The kernel against independent oracles: brute-force empty spheres (GMP), exact
// volumes, and the full validity checker after every operation.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <map>
#include <numeric>
#include <set>
#include <vector>

#include <snowglobe/core/delaunay.hpp>
#include <snowglobe/core/validity.hpp>
#include <snowglobe/predicates/perturbation.hpp>
#include <snowglobe/predicates/range.hpp>

#include "support/exact_oracle.hpp"
#include "support/random.hpp"

namespace sc = snowglobe::core;
namespace sp = snowglobe::predicates;
namespace st = snowglobe::testing;

namespace {

std::vector<double> random_points(st::Rng& rng, std::size_t n) {
  std::vector<double> xyz(3 * n);
  for (double& x : xyz) x = rng.uniform();
  return xyz;
}

std::vector<double> grid(int n, double spacing = 1.0) {
  std::vector<double> xyz;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) xyz.insert(xyz.end(), {i * spacing, j * spacing, k * spacing});
  return xyz;
}

void expect_valid(const sc::Delaunay& dt) {
  const sc::ValidityReport r = sc::check_validity(dt);
  ASSERT_TRUE(r.valid()) << r.summary();
}

using TetKey = std::array<sc::VertexId, 4>;
std::set<TetKey> tet_set(const sc::Delaunay& dt) {
  std::set<TetKey> s;
  dt.for_each_finite_tet([&](sc::TetId t) {
    TetKey k;
    std::copy(dt.vertices(t), dt.vertices(t) + 4, k.begin());
    std::sort(k.begin(), k.end());
    s.insert(k);
  });
  return s;
}

// 6 * volume, exact for small integer coordinates.
long six_volume(const double* a, const double* b, const double* c, const double* d) {
  const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  const double w[3] = {d[0] - a[0], d[1] - a[1], d[2] - a[2]};
  return std::lround(u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) +
                     u[2] * (v[0] * w[1] - v[1] * w[0]));
}

long total_six_volume(const sc::Delaunay& dt) {
  long total = 0;
  dt.for_each_finite_tet([&](sc::TetId t) {
    const sc::VertexId* v = dt.vertices(t);
    total += six_volume(dt.point(v[0]), dt.point(v[1]), dt.point(v[2]), dt.point(v[3]));
  });
  return total;
}

}  // namespace

TEST(Delaunay, EqualsBruteForceEmptySphereTets) {
  st::Rng rng(st::test_seed(3001));
  for (std::size_t n : {5u, 8u, 13u, 21u, 30u, 40u}) {
    for (int rep = 0; rep < (n < 30 ? 6 : 1); ++rep) {
      const std::vector<double> xyz = random_points(rng, n);
      sc::Delaunay dt;
      dt.insert_range(xyz);
      expect_valid(dt);
      std::set<TetKey> brute;
      auto P = [&](std::size_t i) { return &xyz[3 * i]; };
      for (std::size_t a = 0; a < n; ++a)
        for (std::size_t b = a + 1; b < n; ++b)
          for (std::size_t c = b + 1; c < n; ++c)
            for (std::size_t d = c + 1; d < n; ++d) {
              const st::Sign o = st::oracle_orient3d(P(a), P(b), P(c), P(d));
              ASSERT_NE(o, st::Sign::Zero) << "random points must be in general position";
              bool empty = true;
              for (std::size_t e = 0; e < n && empty; ++e) {
                if (e == a || e == b || e == c || e == d) continue;
                const st::Sign s = st::oracle_insphere(P(a), P(b), P(c), P(d), P(e));
                empty = (o == st::Sign::Positive ? s : -s) == st::Sign::Negative;
              }
              if (empty)
                brute.insert({static_cast<sc::VertexId>(a), static_cast<sc::VertexId>(b),
                              static_cast<sc::VertexId>(c), static_cast<sc::VertexId>(d)});
            }
      ASSERT_EQ(tet_set(dt), brute) << "n = " << n << ", rep " << rep;
    }
  }
}

TEST(Delaunay, IntegerGridsAreValidAndFillTheCube) {
  for (int n : {2, 3, 10, 30}) {
    const std::vector<double> xyz = grid(n);
    sc::Delaunay dt;
    dt.insert_range(xyz);
    expect_valid(dt);
    EXPECT_EQ(dt.num_vertices(), static_cast<std::size_t>(n * n * n));
    EXPECT_EQ(total_six_volume(dt), 6L * (n - 1) * (n - 1) * (n - 1)) << "grid " << n;
    std::printf("[ grid     ] %d^3: %zu tets, %zu hull facets\n", n, dt.num_finite_tets(), dt.num_ghost_tets());
  }
}

TEST(Delaunay, CosphericalCoplanarLayersAndDuplicates) {
  st::Rng rng(st::test_seed(3002));
  // Every integer point on the sphere x²+y²+z² = 25² (exactly cospherical), plus centre.
  std::vector<double> sphere{0, 0, 0};
  for (int x = -25; x <= 25; ++x)
    for (int y = -25; y <= 25; ++y)
      for (int z = -25; z <= 25; ++z)
        if (x * x + y * y + z * z == 625) sphere.insert(sphere.end(), {double(x), double(y), double(z)});
  {
    sc::Delaunay dt;
    dt.insert_range(sphere);
    expect_valid(dt);
    std::printf("[ sphere   ] %zu cospherical points: %zu tets\n", sphere.size() / 3 - 1, dt.num_finite_tets());
  }
  // Coplanar layers: random points on the planes z = 0, 1, 2, 3.
  std::vector<double> layers;
  for (int i = 0; i < 2000; ++i)
    layers.insert(layers.end(), {double(rng.integer(0, 40)), double(rng.integer(0, 40)), double(i % 4)});
  {
    sc::Delaunay dt;
    const auto ids = dt.insert_range(layers);
    expect_valid(dt);
    // Many duplicates among them: each maps to an existing vertex at the same place.
    std::size_t dups = 0;
    for (std::size_t i = 0; i < ids.size(); ++i) {
      ASSERT_TRUE(dt.in_mesh(ids[i]));
      ASSERT_TRUE(std::equal(dt.point(ids[i]), dt.point(ids[i]) + 3, &layers[3 * i]));
      dups += ids[i] != i;
    }
    EXPECT_EQ(dups, dt.duplicates().size());
    EXPECT_EQ(dt.num_vertices() + dups, ids.size());
    EXPECT_GT(dups, 0u);
  }
  // A point set made of the same 50 points repeated 20 times.
  std::vector<double> repeated;
  const std::vector<double> base = random_points(rng, 50);
  for (int r = 0; r < 20; ++r) repeated.insert(repeated.end(), base.begin(), base.end());
  sc::Delaunay dt;
  dt.insert_range(repeated);
  expect_valid(dt);
  EXPECT_EQ(dt.num_vertices(), 50u);
  EXPECT_EQ(dt.duplicates().size(), 950u);
  // A single insertion of a duplicate reports the existing vertex.
  const sc::InsertResult again = dt.insert(&base[3 * 7]);
  EXPECT_FALSE(again.inserted);
  EXPECT_EQ(again.vertex, 7u);
}

TEST(Delaunay, DegenerateInputsGiveClearErrors) {
  auto message = [](const std::vector<double>& xyz) -> std::string {
    sc::Delaunay dt;
    try {
      dt.insert_range(xyz);
    } catch (const sc::DegenerateInputError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message({}).find("no points were given"), std::string::npos) << message({});
  EXPECT_NE(message({1, 2, 3, 1, 2, 3, 1, 2, 3}).find("coincident"), std::string::npos);
  EXPECT_NE(message({0, 0, 0, 1, 1, 1, 2, 2, 2, 3, 3, 3, 4, 4, 4}).find("collinear"), std::string::npos);
  std::vector<double> plane;
  for (int i = 0; i < 100; ++i) plane.insert(plane.end(), {double(i % 10), double(i / 10), 0.0});
  EXPECT_NE(message(plane).find("all 100 points seen so far are coplanar"), std::string::npos) << message(plane);
  // Incremental insertion buffers until the points span 3D.
  sc::Delaunay dt;
  for (int i : {0, 1, 10}) dt.insert(&plane[3 * i]);  // (0,0,0), (1,0,0), (0,1,0)
  EXPECT_EQ(dt.dimension(), -1);
  const double apex[3] = {0.5, 0.5, 1};
  dt.insert(apex);
  EXPECT_EQ(dt.dimension(), 3);
  expect_valid(dt);
}

TEST(Delaunay, BadCoordinatesThrowNamingThePoint) {
  sc::Delaunay dt;
  const std::vector<double> xyz{0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, NAN};
  try {
    dt.insert_range(xyz);
    FAIL();
  } catch (const sp::CoordinateOutOfRange& e) {
    EXPECT_EQ(e.point_index(), 3u);
    EXPECT_EQ(e.axis(), 2);
  }
  EXPECT_EQ(dt.vertex_capacity(), 0u) << "nothing is added before validation";
}

TEST(Delaunay, InsertionOrderDoesNotMatter) {
  st::Rng rng(st::test_seed(3003));
  const std::size_t n = 2000;
  const std::vector<double> xyz = random_points(rng, n);
  using Geo = std::array<std::array<double, 3>, 4>;
  auto geometric_tets = [&](const sc::Delaunay& dt) {
    std::set<Geo> s;
    dt.for_each_finite_tet([&](sc::TetId t) {
      Geo g;
      for (int i = 0; i < 4; ++i) std::copy(dt.point(dt.vertices(t)[i]), dt.point(dt.vertices(t)[i]) + 3, g[i].begin());
      std::sort(g.begin(), g.end());
      s.insert(g);
    });
    return s;
  };
  sc::Delaunay bulk;
  bulk.insert_range(xyz);
  const auto reference = geometric_tets(bulk);
  for (int rep = 0; rep < 3; ++rep) {
    std::vector<std::size_t> order(n);
    std::iota(order.begin(), order.end(), 0);
    std::shuffle(order.begin(), order.end(), rng.engine());
    sc::Delaunay dt;
    for (std::size_t i : order) dt.insert(&xyz[3 * i]);
    expect_valid(dt);
    ASSERT_EQ(geometric_tets(dt), reference) << "order " << rep;
  }
}

TEST(Delaunay, QueriesAgreeWithBruteForce) {
  st::Rng rng(st::test_seed(3004));
  const std::vector<double> xyz = random_points(rng, 500);
  sc::Delaunay dt;
  dt.insert_range(xyz);
  std::vector<sc::TetId> region;
  for (int q = 0; q < 200; ++q) {
    // Queries inside and outside the hull.
    const double p[3] = {rng.uniform(-0.3, 1.3), rng.uniform(-0.3, 1.3), rng.uniform(-0.3, 1.3)};
    // nearest vertex
    std::size_t best = 0;
    double best_d = 1e300;
    for (std::size_t i = 0; i < 500; ++i) {
      const double dx = xyz[3 * i] - p[0], dy = xyz[3 * i + 1] - p[1], dz = xyz[3 * i + 2] - p[2];
      const double d = dx * dx + dy * dy + dz * dz;
      if (d < best_d) best_d = d, best = i;
    }
    ASSERT_EQ(dt.nearest_vertex(p), best);
    // conflict region = tets whose circumsphere contains p (ghosts: beyond their facet);
    // its boundary asked for first on even queries (a search of its own), after the
    // region on odd ones (the region's search reused)
    std::vector<sc::Delaunay::CavityFacet> boundary;
    if (q % 2 == 0) dt.conflict_boundary(p, boundary);
    dt.conflict_region(p, region);
    if (q % 2 == 1) dt.conflict_boundary(p, boundary);
    std::set<sc::TetId> got(region.begin(), region.end()), want;
    const auto pid = static_cast<sc::VertexId>(dt.vertex_capacity());
    for (sc::TetId t = 0; t < dt.tet_capacity(); ++t) {
      if (dt.is_dead(t)) continue;
      const sc::VertexId* v = dt.vertices(t);
      bool conflict;
      if (dt.is_ghost(t)) {
        conflict = st::oracle_orient3d(dt.point(v[0]), dt.point(v[1]), dt.point(v[2]), p) == st::Sign::Positive;
      } else {
        conflict = sp::insphere_sos(dt.point(v[0]), dt.point(v[1]), dt.point(v[2]), dt.point(v[3]), p, v[0],
                                    v[1], v[2], v[3], pid) == sp::Sign::Positive;
      }
      if (conflict) want.insert(t);
    }
    ASSERT_EQ(got, want) << "query " << q;
    // its boundary: each facet of a conflicting tet whose neighbour does not conflict,
    // in the tet's vertex order
    std::multiset<std::pair<sc::TetId, std::array<sc::VertexId, 3>>> facets_got, facets_want;
    for (const sc::Delaunay::CavityFacet& g : boundary) facets_got.insert({g.inside, g.v});
    for (sc::TetId t : want) {
      const sc::VertexId* v = dt.vertices(t);
      for (int f = 0; f < 4; ++f)
        if (!want.count(sc::tet_of(dt.neighbors(t)[f])))
          facets_want.insert({t, {v[sc::kFacetVertex[f][0]], v[sc::kFacetVertex[f][1]], v[sc::kFacetVertex[f][2]]}});
    }
    ASSERT_EQ(facets_got, facets_want) << "query " << q;
    // locate: the located tet contains p, or p is beyond its hull facet
    const sc::Location loc = dt.locate(p);
    const sc::VertexId* v = dt.vertices(loc.tet);
    if (loc.outside) {
      ASSERT_EQ(st::oracle_orient3d(dt.point(v[0]), dt.point(v[1]), dt.point(v[2]), p), st::Sign::Positive);
    } else {
      for (int f = 0; f < 4; ++f)
        ASSERT_NE(st::oracle_orient3d(dt.point(v[sc::kFacetVertex[f][0]]), dt.point(v[sc::kFacetVertex[f][1]]),
                                      dt.point(v[sc::kFacetVertex[f][2]]), p),
                  st::Sign::Negative);
    }
  }
  // incident tets and vertices are consistent with the tet list
  std::vector<sc::TetId> tets;
  std::vector<sc::VertexId> adj;
  for (sc::VertexId v = 0; v < 500; v += 37) {
    dt.incident_tets(v, tets);
    std::size_t brute = 0;
    std::set<sc::VertexId> neighbours;
    for (sc::TetId t = 0; t < dt.tet_capacity(); ++t) {
      if (dt.is_dead(t)) continue;
      const sc::VertexId* tv = dt.vertices(t);
      if (std::find(tv, tv + 4, v) == tv + 4) continue;
      ++brute;
      for (int i = 0; i < 4; ++i)
        if (tv[i] != v && tv[i] != sc::kGhost) neighbours.insert(tv[i]);
    }
    EXPECT_EQ(tets.size(), brute);
    dt.incident_vertices(v, adj);
    EXPECT_EQ(std::set<sc::VertexId>(adj.begin(), adj.end()), neighbours);
  }
}

TEST(Delaunay, InsertRemoveStreamsStayValid) {
  st::Rng rng(st::test_seed(3005));
  for (int family = 0; family < 2; ++family) {
    sc::Delaunay dt;
    std::vector<sc::VertexId> alive;
    // family 0: random points; family 1: points of a 12^3 grid (degenerate everywhere)
    auto next_point = [&](double p[3]) {
      for (int k = 0; k < 3; ++k) p[k] = family == 0 ? rng.uniform() : double(rng.integer(0, 11));
    };
    const long ops = st::scaled(10000);
    long removals = 0;
    for (long op = 0; op < ops; ++op) {
      const bool remove = alive.size() > 40 && rng.uniform() < (alive.size() > 300 ? 0.6 : 0.4);
      if (remove) {
        const std::size_t k = static_cast<std::size_t>(rng.integer(0, static_cast<long>(alive.size()) - 1));
        dt.remove(alive[k]);
        alive[k] = alive.back();
        alive.pop_back();
        ++removals;
      } else {
        double p[3];
        next_point(p);
        const sc::InsertResult r = dt.insert(p);
        if (r.inserted) alive.push_back(r.vertex);
      }
      if (dt.dimension() == 3 && (op % 10 == 0 || op == ops - 1)) {
        const sc::ValidityReport rep = sc::check_validity(dt);
        ASSERT_TRUE(rep.valid()) << "family " << family << " after operation " << op << ": " << rep.summary();
      }
    }
    std::printf("[ stream   ] family %d: %ld operations, %ld removals, %zu vertices left\n", family, ops,
                removals, dt.num_vertices());
    EXPECT_GT(removals, ops / 5);
  }
}

// Inserting the point of the last conflict_region reuses its cavity, unless the mesh or
// the cavity scratch changed in between. Mixed with other queries, removals and
// duplicates, on random points and a degenerate grid, against the same operations
// without conflict queries: the same tets, valid, and fewer walk steps (the reuse ran).
TEST(Delaunay, InsertAfterConflictRegionReusesTheCavity) {
  st::Rng rng(st::test_seed(3011));
  for (int family = 0; family < 2; ++family) {
    sc::Delaunay dt, reference;
    std::vector<sc::VertexId> alive;
    auto next_point = [&](double p[3]) {
      for (int k = 0; k < 3; ++k) p[k] = family == 0 ? rng.uniform() : double(rng.integer(0, 7));
    };
    std::vector<sc::TetId> region;
    const long ops = st::scaled(3000);
    for (long op = 0; op < ops; ++op) {
      double p[3];
      next_point(p);
      const long kind = dt.dimension() == 3 ? rng.integer(0, 4) : 4;
      if (kind == 0) {  // then insert p: reused (the boundary's query alone, or after the region's)
        std::vector<sc::Delaunay::CavityFacet> boundary;
        if (op % 3 != 1) dt.conflict_region(p, region);
        if (op % 3 != 0) dt.conflict_boundary(p, boundary);
      }
      if (kind == 1) {                              // another point's query in between
        dt.conflict_region(p, region);
        double q[3];
        next_point(q);
        dt.conflict_region(q, region);
      }
      if (kind == 2 && alive.size() > 20) {  // a removal in between
        dt.conflict_region(p, region);
        const std::size_t k = static_cast<std::size_t>(rng.integer(0, static_cast<long>(alive.size()) - 1));
        dt.remove(alive[k]);
        reference.remove(alive[k]);
        alive[k] = alive.back();
        alive.pop_back();
      }
      if (kind == 3) {  // the query, then a different point inserted first
        dt.conflict_region(p, region);
        double q[3];
        next_point(q);
        const sc::InsertResult a = dt.insert(q), b = reference.insert(q);
        ASSERT_EQ(a.vertex, b.vertex);
        if (a.inserted) alive.push_back(a.vertex);
      }
      const sc::InsertResult a = dt.insert(p), b = reference.insert(p);
      ASSERT_EQ(a.vertex, b.vertex) << "family " << family << ", operation " << op;
      ASSERT_EQ(a.inserted, b.inserted);
      if (a.inserted) alive.push_back(a.vertex);
      if (op % 100 == 0 && dt.dimension() == 3) expect_valid(dt);
    }
    expect_valid(dt);
    EXPECT_EQ(tet_set(dt), tet_set(reference)) << "family " << family;
    EXPECT_LT(dt.stats().walk_steps, reference.stats().walk_steps) << "family " << family;
  }
}

TEST(Delaunay, RemovalErrors) {
  sc::Delaunay dt;
  dt.insert_range(std::vector<double>{0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1});
  EXPECT_THROW(dt.remove(17), sc::RemovalError);
  try {
    dt.remove(0);
    FAIL() << "removing from a single tet leaves no 3D triangulation";
  } catch (const sc::RemovalError& e) {
    EXPECT_NE(std::string(e.what()).find("vertex 0"), std::string::npos) << e.what();
  }
  expect_valid(dt);
  EXPECT_EQ(dt.num_vertices(), 4u);
}

TEST(Delaunay, RemovingAHullVertexWithAPlanarLink) {
  // The apex of a square pyramid standing on an octahedron's lower half: its link is the
  // planar square, so the hole has no volume and the square becomes hull.
  const std::vector<double> xyz{0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0.5, 0.5, 1, 0.5, 0.5, -1};
  sc::Delaunay dt;
  dt.insert_range(xyz);
  expect_valid(dt);
  dt.remove(4);
  expect_valid(dt);
  EXPECT_EQ(dt.num_vertices(), 5u);
  EXPECT_EQ(total_six_volume(dt), 2);  // the lower pyramid: 6 * (1 * 1 / 3)
  // Removing the last vertex off the plane would leave a flat set: refused, unchanged.
  EXPECT_THROW(dt.remove(5), sc::RemovalError);
  expect_valid(dt);
  EXPECT_EQ(dt.num_vertices(), 5u);
}

TEST(Delaunay, DebugModeAndPayloads) {
  // In debug mode every operation is validated; payloads stay with their vertices.
  st::Rng rng(st::test_seed(3006));
  sc::Delaunay dt;
  dt.set_debug_checks(true);
  dt.insert_range(random_points(rng, 30));
  for (sc::VertexId v = 0; v < 30; ++v) dt.set_payload(v, 1000 + v);
  for (int i = 0; i < 60; ++i) {
    const double p[3] = {rng.uniform(), rng.uniform(), rng.uniform()};
    const sc::InsertResult r = dt.insert(p);
    dt.set_payload(r.vertex, 7);
    if (i % 3 == 0) dt.remove(static_cast<sc::VertexId>(i / 3));
  }
  for (sc::VertexId v = 20; v < 30; ++v) EXPECT_EQ(dt.payload(v), 1000 + v);
  EXPECT_EQ(dt.payload(35), 7u);
  EXPECT_EQ(dt.payload(10), 1010u) << "a removed vertex keeps its payload slot";
}
