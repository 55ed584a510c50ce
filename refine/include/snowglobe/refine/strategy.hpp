#pragma once
// One interface for every Steiner strategy, so that the engine (refiner.hpp) is the same
// for all of them and the comparison is fair: a strategy sees the mesh and the poor tet,
// proposes one point, and names the construction that produced it. Where the point goes
// from there — rejected for leaving the domain or encroaching the boundary, or
// inserted — is the engine's business, identical for all.

#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <random>
#include <vector>

#include <snowglobe/core/delaunay.hpp>
#include <snowglobe/refine/quality.hpp>
#include <snowglobe/refine/refiner.hpp>
#include <snowglobe/solver/kkt_enumerator.hpp>
#include <snowglobe/solver/problem.hpp>

namespace snowglobe::refine {

struct PoorTet {
  core::TetId tet = core::kNone;
  std::array<core::VertexId, 4> v{};
  std::array<std::array<double, 3>, 4> p{};  // the vertices' coordinates
  TetQuality quality;
  std::array<double, 3> circumcentre{};
  bool sliver = false;  // poor only for its volume-edge ratio
};

// The engine's boundary, read-only, for strategies that place points away from it
// instead of having them rejected (snow globe: the diametral balls and the domain's
// facet planes become constraints of the placement problem).
class BoundaryView {
 public:
  virtual ~BoundaryView() = default;
  // t is a tet of the domain (finite and not a flat boundary tet): a face between a
  // domain tet and another tet is a subfacet. O(1).
  virtual bool in_domain(core::TetId t) const = 0;
  // ab is a subsegment. O(1) expected.
  virtual bool subsegment(core::VertexId a, core::VertexId b) const = 0;
  // False only for a vertex on no subfacet and no subsegment (a cheap prefilter for
  // the tests above; the default, true, is always correct). O(1).
  virtual bool on_boundary(core::VertexId) const { return true; }
  // The input facet the subfacet with vertices v[0..2] lies on, or -1. O(1).
  virtual int facet_of(const core::VertexId* v) const = 0;
  // Facet f's plane as an outward normal n (unit, rounded) and offset d: the domain is
  // n.x < d up to rounding (the engine's test is exact). O(1).
  virtual void facet_plane(int f, std::array<double, 3>& n, double& d) const = 0;
};

// A circumball as the engine computed it when the tet was created: centre and radius
// (refine::circumcenter, the radius measured to the tet's first vertex), radius -1 for a
// tet without a circumcentre, NaN where nothing is cached (ghost and flat tets).
using CachedCircumball = std::array<double, 4>;

struct StrategyContext {
  const core::Delaunay& mesh;
  const RefineParams& params;
  RefineStats& stats;
  std::mt19937_64& rng;
  const BoundaryView* boundary = nullptr;
  // The circumballs of the mesh's live tets, by TetId (entries past its end: not
  // cached), or null. Strategies that look at many tets around the poor one read them
  // here instead of computing them again.
  const std::vector<CachedCircumball>* circumballs = nullptr;
};

struct Placement {
  std::array<double, 3> point{};
  Branch branch = Branch::Circumcenter;
};

class SteinerStrategy {
 public:
  virtual ~SteinerStrategy() = default;
  virtual const char* name() const noexcept = 0;
  // Whether sigma_bar makes a tet poor for this strategy (those that can remove
  // slivers; circumcentre-like strategies would not terminate on slivers).
  virtual bool removes_slivers() const noexcept = 0;
  // A Steiner point for the poor tet t (a finite tet of ctx.mesh). Must not modify
  // the mesh; may return a point outside the domain (the engine rejects it).
  virtual Placement place(const StrategyContext& ctx, const PoorTet& t) = 0;
};

std::unique_ptr<SteinerStrategy> make_strategy(StrategyKind kind);

// The solver options strategies 4-6 solve placement problems with: the defaults, except
// that a torus placement (which needs a good point, not a tight enclosure) stops after
// a few boxes. Exposed so that benchmarks solve the recorded problems the same way.
solver::SolverOptions placement_solver_options();

// The placement problem strategies 4-6 hand to the optimizer for a poor tet, exposed so
// that tests and experiments can solve it otherwise (brute force) and compare.
//
// The search region is the snow globe of t (or, without one and with the torus
// fallback, the solid spindle torus of t's shortest edge) ∩ the picking region, stated
// as the smaller of the two balls alone when it lies inside the other. The sites are
// the vertices of the tets whose circumballs meet both the picking ball and the globe
// (for the torus: its bounding ball), flat boundary tets left out -- the nearest vertex
// of any point there is among them -- less those that cannot be nearest anywhere in the
// ball that holds the region (the smaller one; with the torus, the picking ball):
// farther from its centre than the nearest one plus its diameter. The
// potential sliver facets are the faces of those tets with rho < rho_bar whose forbidden
// regions can meet the search region (by slab, washer and balls); with forbid
// they are subtracted from it (distance maximisation, strategy 4),
// otherwise (angle maximisation, strategy 5) they become the objective as area-weighted
// plane distances |n.x - d| area / (3 l_g^3) — the volume-edge ratio of the tet (g, x)
// measured with l_g. max_facets keeps only that many facets, those whose planes pass
// nearest the picking centre (tests use it to make brute force affordable). With a
// boundary, x must also stay inside the domain's facet planes and outside the diametral
// balls of the subfacets and subsegments among the members' faces and edges (those are
// all that x's cavity can hold), so that the engine never rejects the point for
// encroaching; when that leaves nothing, the strategy's fallbacks decide. Empty when the
// tet has no picking region, or no snow globe and the torus fallback is off.
struct PlacementProblem {
  solver::Problem problem;
  bool torus = false;         // the region came from the spindle-torus fallback
  std::size_t facets = 0;     // potential sliver facets used
  std::size_t forbidden_dropped = 0;  // facets whose forbidden region misses the search region
  // The region is certainly empty, without solving: a diametral ball of the boundary
  // holds the whole picking ball or globe, or the picking ball lies beyond a facet
  // plane. The problem then omits the forbidden regions (they cannot matter).
  bool empty = false;
};
enum class PlacementObjective : std::uint8_t { Distance, Angle };
std::optional<PlacementProblem> placement_problem(const core::Delaunay& mesh, const RefineParams& params,
                                                  const PoorTet& t, PlacementObjective objective,
                                                  double sigma_bar, bool forbid,
                                                  std::size_t max_facets = std::numeric_limits<std::size_t>::max(),
                                                  const BoundaryView* boundary = nullptr);

}  // namespace snowglobe::refine
