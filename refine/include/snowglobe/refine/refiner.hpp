#pragma once
// Delaunay refinement of a convex domain (the convex hull of the input points) on the
// Bowyer–Watson kernel, with every Steiner strategy behind one interface
// (strategy.hpp) so that they are compared on the same engine (DESIGN.md section 3).
//
// The loop: encroached boundary elements first (subsegments, then subfacets), then the
// poor tet with the shortest shortest edge. A poor tet's Steiner point comes from the
// strategy; if it lies outside the domain or inside the diametral ball of a subsegment
// or subfacet, it is rejected and an encroached element is split instead (Ruppert,
// Shewchuk): the one the point lies deepest in, a subsegment before a subfacet, after
// which the tet is tried again; subsegments at their midpoints, subfacets at their
// circumcentres (or, when that circumcentre encroaches a subsegment, the subsegment).
// So every vertex stays in the domain.
//
// The boundary is read off the initial mesh with exact predicates: facets are maximal
// groups of hull triangles coplanar within RefineParams::coplanar_tolerance (exactly
// coplanar when 0), segments the hull edges between two facets; every
// vertex remembers the facet or segment it was placed on. A boundary Steiner point is
// snapped to a double exactly on its facet or segment when there is one within a few
// ulps (always on axis-parallel facets, rarely on others); otherwise it stays a rounding
// error off the plane, and the hull grows or shrinks by flat tets whose four vertices all
// lie on one facet. Those "flat boundary tets" are not part of the domain: never queued,
// left out of the quality figures and of the output (RefineResult::flat_boundary_tets),
// and the faces between them and domain tets are subfacets like hull triangles.

// The paper's guarantees are not relied on: an insertion budget (max_steiner) stops the
// loop, and RefineResult says whether the mesh met the bounds.

#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <snowglobe/core/delaunay.hpp>
#include <snowglobe/core/point_io.hpp>

namespace snowglobe::refine {

enum class StrategyKind : std::uint8_t {
  Circumcenter,       // 1. Shewchuk / Si baseline
  OffCenter,          // 2. Üngör; Jampani–Üngör in 3D
  LiTeng,             // 3. random point in the picking region avoiding small slivers
  SnowGlobeDistance,  // 4. snow globe + certified distance maximisation (section 4.2)
  SnowGlobeAngle,     // 5. snow globe + angle (area-weighted plane distance) maximisation (App. B)
};

// "circumcenter", "offcenter", "liteng", "snowglobe" (or "snowglobe-distance"),
// "snowglobe-angle"; throws std::invalid_argument naming the unknown strategy.
StrategyKind parse_strategy(const std::string& name);
const char* strategy_name(StrategyKind kind) noexcept;

struct RefineStats;

struct RefineParams {
  StrategyKind strategy = StrategyKind::SnowGlobeDistance;
  double rho_bar = 1.4;     // radius-edge bound: a tet with rho >= rho_bar is poor
  double sigma_bar = 0.02;  // sliver bound (volume-edge ratio) for the strategies that remove slivers (3-5)
  // Dihedral bound in degrees for the same strategies (TetGen's -q ratio/angle): a tet
  // with a smaller dihedral angle is a sliver too. sigma_bar alone does not bound angles
  // (a tet with sigma = 0.06, half the regular tet's, can have a 3-degree dihedral).
  // 0: off. The forbidden regions stay those of sigma_bar (see dihedral_retries).
  double min_dihedral_deg = 0;
  // Snow globe with distance maximisation and a dihedral bound: when an optimum (of a
  // problem with forbidden regions: sigma_bar's, a relaxed one's, a torus problem's)
  // would make a new tet good by rho and sigma but with a dihedral angle below the bound
  // (it would be processed again later), solve that problem again up to this many times
  // with those facets' forbidden slabs widened to 1.3 times the point's distance from
  // their planes, and take the first point that makes no such tet (else the one making
  // fewest). The picking region and snow globe (or torus) are unchanged, so is every
  // guarantee. In [0, 16]; 0: off. Cost: one cavity search per placement (the insertion
  // reuses it), a solve per retry. Measured (2026-12-24, rho_bar 1.4, 3 retries): at 10
  // degrees 7-8% fewer vertices on bench_refine's cube, graded and sphere inputs, 1.5%
  // more on the boxes, and 21-26% fewer Steiner points per second; on the README example
  // 8,474 vertices instead of 9,048 at 10 degrees, 15,980 instead of 39,594 at 20 (and
  // faster).
  int dihedral_retries = 0;
  // Picking region: the ball at the circumcentre of radius min(R - gamma*l, delta*R);
  // every point of it is at least max(gamma*l, (1 - delta)*R) from every vertex. gamma
  // in [0, 1] (0: Li and Teng's delta*R alone), delta in (0, 1] (1: the paper's R -
  // gamma*l alone). In a tet poor by its radius-edge ratio (R >= rho_bar l) that distance
  // must be at least l, so that no new edge is shorter than the shortest one (termination
  // by packing): gamma = 1 or delta <= 1 - 1/rho_bar (with delta = 0.2, any gamma for
  // rho_bar >= 1.25). The cap delta = 0.2 was chosen by measurement (2026-12-17, README
  // example and the three bench_refine inputs, snow globe): against delta = 1 it has 2%
  // fewer vertices on the cube and graded inputs and 0.3% more on the box at rho_bar 1.4,
  // 7% fewer at 1.2, the same at 2.0, and the placement problems shrink (4 forbidden
  // regions on average instead of 16), so refinement runs 1.3-1.7x faster.
  double gamma = 1.0;
  double delta = 0.2;
  double max_volume = 0;  // > 0: tets larger than this are poor
  // Optional size field: the largest acceptable circumradius at a point (evaluated at
  // the tet's circumcentre, which for a tet at the boundary may lie outside the domain);
  // tets with a larger circumradius are poor. It must return a positive value (+inf: no
  // bound there): refine() throws std::invalid_argument naming the point where it
  // returned 0, a negative value or NaN, the mesh left valid and partly refined.
  std::function<double(const double*)> size_field;
  bool torus_fallback = true;  // strategies 4-5: the spindle-torus fallback when a tet has no snow globe
  // Strategies 4-5: the placement stays inside the domain and outside the diametral
  // balls of nearby subfacets and subsegments (constraints of the optimizer), instead of
  // proposing points the engine rejects for encroaching.
  bool boundary_constraints = true;
  // Hull triangles this close to coplanar form one facet (TetGen's -T): the largest
  // distance of a facet's vertices from its plane, relative to the input's bounding-box
  // diagonal. 0: exactly coplanar triangles only. Rounded input (a box rotated about two
  // axes) otherwise has facets folded by 1e-16 along their diagonals, and those folds
  // become segments meeting the edges at small angles (refinement then never ends on a
  // thin box). Input points this close to a facet (or a segment) are put on it: rounding
  // leaves grid points meant for a rotated box's faces a hair inside the hull. Tets
  // thinner than this between the facet and the true hull are left out as flat boundary
  // tets. A positive tolerance is at least 16 ulps of the largest coordinate magnitude:
  // facets of a small domain far from the origin that differ by less cannot be told
  // from rounding (RefineStats::coplanar_tolerance says what was applied).
  double coplanar_tolerance = 1e-8;
  std::size_t max_steiner = 5'000'000;  // insertion budget
  // Optional progress report, for long runs (a budget of millions of insertions takes
  // minutes): called with the statistics so far once before the first insertion, when
  // the domain's counters (facets, segments, folds, tolerance applied, protected
  // features) are known, and then after every progress_interval insertions (seconds:
  // the time so far). Returning false stops the refinement there, like a spent budget
  // (RefineResult::stopped): the mesh is valid, the result and quality summary complete.
  // Called on refine()'s thread; it may read the mesh (describe_domain), not change it.
  // Off when empty (no cost).
  std::function<bool(const RefineStats&)> progress;
  std::size_t progress_interval = 100'000;  // >= 1
  std::uint64_t seed = 1;               // Li–Teng's random points
  bool debug_checks = false;            // full validity check after every insertion (tests)
};

// Which construction placed a vertex (the event log and the statistics use it).
enum class Branch : std::uint8_t {
  Circumcenter,        // a tet's circumcentre (strategy 1, and the last fallback of the others)
  OffCenter,
  PickingRandom,       // Li–Teng: a random point of the picking region with no small sliver
  PickingBestRandom,   // Li–Teng: every try made a sliver; the best of them
  SnowGlobe,           // the optimizer's point in snow globe ∩ picking region minus forbidden regions
  SnowGlobeRelaxed,    // ... with sigma_bar halved for this insertion (once or more)
  SnowGlobeUnforbidden,  // ... without forbidden regions (they left nothing)
  Torus,               // no snow globe: the optimizer's point inside the spindle torus ∩ picking region
  SegmentSplit,        // boundary: a subsegment's midpoint
  FacetSplit,          // boundary: a subfacet's circumcentre
};
const char* branch_name(Branch b) noexcept;
inline constexpr int kBranchCount = 10;

// One insertion, for the experiments (RefineParams-independent, cheap to record).
struct InsertionEvent {
  double key = 0;             // the processed tet's shortest edge (0 for boundary splits)
  std::array<double, 3> point{};
  double nearest = 0;         // distance from the point to the nearest vertex before insertion
  double min_pushed_key = 0;  // smallest key of the poor tets this insertion queued (inf: none)
  Branch branch = Branch::Circumcenter;
  std::uint32_t vertex = 0;
};

struct Histogram {
  double lo = 0, width = 1;
  std::vector<std::uint64_t> counts;
};

struct FinalQuality {
  std::size_t vertices = 0, tets = 0;
  double min_dihedral_deg = 0, max_dihedral_deg = 0;
  double max_rho = 0, min_sigma = 0, min_sigma_normalized = 0;
  std::size_t poor_rho = 0, slivers = 0;  // tets still violating rho_bar / sigma_bar
  std::size_t small_dihedral = 0;         // tets with a dihedral angle below min_dihedral_deg
  // Tets above max_volume, or whose circumradius exceeds the size field at their
  // circumcentre (the engine's own tests: next to protecting balls they can be left).
  std::size_t too_large = 0;
  Histogram dihedral_deg;  // 5-degree bins over [0, 180)
  Histogram rho;           // 0.1-wide bins over [0.6, 3), last bin open
  Histogram sigma_normalized;  // 0.1-wide bins over [0, 3), last bin open (sigma uses the shortest edge: it can exceed the regular tet's)
};

struct RefineStats {
  std::uint64_t steiner = 0;           // vertices inserted
  std::uint64_t by_branch[kBranchCount] = {};
  // The domain read off the hull: facets, the exactly planar pieces they were grown
  // from (more than facets when RefineParams::coplanar_tolerance merged some), segments.
  std::uint64_t facets = 0, facet_pieces = 0, segments = 0;
  // The coplanarity tolerance applied (relative to the bounding-box diagonal): the
  // parameter, or the coordinates' precision when that is coarser (RefineParams).
  double coplanar_tolerance = 0;
  // Input points within the coplanarity tolerance of a facet they were not a vertex of
  // (interior points a rounding error inside the hull among them), put on it.
  std::uint64_t points_put_on_facets = 0;
  // How close to coplanar facets left apart come, over the pairs that share a hull edge:
  // the sine of the angle between the flattest pair (infinity without one; each facet's
  // normal is its vector area), how many pairs meet at a sine below 1e-4 (0.0057
  // degrees), and the distance, relative to the bounding-box diagonal, that a
  // coplanarity tolerance must exceed to merge each of those pairs (within which the
  // vertices of the later-grown facet all lie of the other's plane; 0 without such
  // pairs). A tiny angle says the input was rounded coarsely (6 digits leave a rotated
  // box's faces 1e-6 from planar), unless the hull is that thin: fold_width is its width
  // across one of those facets (relative; infinity without flat pairs), and a tolerance
  // that reaches it would flatten the hull.
  double fold_sine = std::numeric_limits<double>::infinity(), fold_distance = 0;
  double fold_width = std::numeric_limits<double>::infinity();
  std::uint64_t flat_folds = 0;
  std::uint64_t tets_processed = 0, stale_entries = 0;
  std::uint64_t rejected_outside = 0, rejected_encroaching = 0;  // Steiner points rejected
  // The same rejections by the branch that proposed the point: where a strategy's own
  // constructions still hit the boundary, and where only its fallbacks do.
  std::uint64_t rejected_by_branch[kBranchCount] = {};
  std::uint64_t boundary_splits_refused = 0;  // splits given up (circumcentre beyond the domain, adjacent doubles)
  std::uint64_t boundary_points_rounded = 0;  // boundary points a rounding error off their facet/segment
  std::uint64_t unfixable = 0;                // poor tets given up (refused splits around them)
  // Whether RefineResult::boundary_faces is the hull's surface, checked at the end:
  // directed edges of its triangles without exactly one opposite partner (0 for a closed
  // surface), and its area over the hull's, less 1 (within 1e-6 of 0, or of 10 times the
  // coplanarity tolerance, when it is the hull's; the flat boundary tets left out change
  // it by about their thickness times the segments' length). Where facets meet flat
  // within the rounding (tolerance 0 on rounded input, or a tolerance near a thin
  // domain's thickness) a flat tet can lie between domain tets, and the mesh written
  // then has a crack there: an unpaired edge where it opens, twice its area where not.
  std::uint64_t boundary_unpaired_edges = 0;
  double boundary_area_excess = 0;
  // The size floor: min(2^-40 of the bounding-box diagonal, 2^-10 of the input's shortest
  // edge), or 2^-44 of the largest coordinate magnitude (256 ulps) when that is more.
  // Poor tets with a shorter shortest edge are left as they are (counted as they are
  // created): a bound no placement can meet -- a dihedral bound of 25 degrees on the
  // cube with 1,000 points -- otherwise drives refinement down a cascade of ever shorter
  // edges (1e-16 after 6,600 insertions) into exact arithmetic at every step.
  double size_floor = 0;
  std::uint64_t below_size_floor = 0;
  // Boundary splits refused because their point would lie nearer than the size floor to
  // the split element's vertices (counted in boundary_splits_refused too).
  std::uint64_t boundary_below_size_floor = 0;
  // Acute input vertices (two input segments at less than 90 degrees), sharp segments
  // (two facets at an interior dihedral angle under 60 degrees), and the Steiner points
  // and boundary splits refused inside their protecting balls (refine()'s contract).
  std::uint64_t protected_vertices = 0, protected_segments = 0, protected_refusals = 0;
  std::uint64_t snow_globes_built = 0, snow_globes_absent = 0, torus_fallbacks = 0;
  std::uint64_t picking_empty = 0;  // no picking region (R <= gamma l, or a flat tet): circumcentre
  std::uint64_t sigma_relaxations = 0, forbidden_dropped = 0, optimizer_failed = 0;
  // RefineParams::dihedral_retries: placements whose optimum would make a tet good but
  // for a dihedral angle below the bound; of them, those moved to a point that makes
  // none; and the solves spent on them (also counted in solves).
  std::uint64_t dihedral_offending = 0, dihedral_cleared = 0, dihedral_resolves = 0;
  // With a dihedral bound: tets processed that were poor by it alone (sigma >= sigma_bar).
  std::uint64_t dihedral_slivers_processed = 0;
  // Placement problems not solved: the boundary's constraints certainly leave nothing
  // (PlacementProblem::empty); they count as failed attempts.
  std::uint64_t placements_found_empty = 0;
  std::uint64_t liteng_tries = 0;
  // Optimizer statistics summed over the strategy's solves.
  std::uint64_t solves = 0, solver_combinations = 0, solver_candidates = 0, solver_escalated = 0;
  std::uint64_t solver_mpfr_signs = 0, solver_exact_signs = 0;  // signs past the double intervals
  // Solves answered with SolverResult::approximate (torus placements, whose small box
  // budget leaves a good feasible point and a wider certified value enclosure).
  std::uint64_t solver_approximate = 0;
  std::uint64_t solver_sites = 0, solver_forbidden = 0;
  double solver_seconds = 0;
  double seconds = 0;
};

struct RefineResult {
  bool budget_exhausted = false;
  bool stopped = false;  // RefineParams::progress returned false
  // Finite tets of the Delaunay mesh outside the domain: flat tets whose four vertices
  // lie on one input facet (see the top of this header). Sorted; empty when every
  // boundary point landed exactly on its facet. Valid until the mesh changes.
  std::vector<core::TetId> flat_boundary_tets;
  // The domain's boundary: each face of a domain tet with a ghost or flat tet across,
  // counterclockwise seen from outside, marked with its input facet's number + 1 (as
  // TetGen numbers facets; facets are numbered as RefineStats::facets counts them). For
  // core::write_tetgen's PREFIX.face. Valid until the mesh changes.
  std::vector<core::FaceRecord> boundary_faces;
  RefineStats stats;
  FinalQuality quality;
};

// The event log: off (null) by default; an insertion costs one nearest-vertex query and a
// push_back when on.
using EventLog = std::vector<InsertionEvent>;

// Refines the Delaunay triangulation of `mesh` (dimension 3; its convex hull is the
// domain) in place. Vertices inserted get payload 1 (Steiner), input vertices keep
// theirs. Deterministic for fixed parameters (ties in the queue are broken by vertex
// ids, Li–Teng draws from params.seed). Throws std::invalid_argument for bad parameters
// (rho_bar <= sqrt(6)/4, which no tet meets; negative sigma_bar or max_volume; gamma
// outside [0, 1]; delta outside (0, 1]; gamma < 1 with delta > 1 - 1/rho_bar, which lets
// points come closer than the shortest edge) and DegenerateInputError, the mesh unchanged,
// when it is not 3D or its hull is flat within params.coplanar_tolerance (every tet lies
// on one facet: no domain).
// Small input angles: an input vertex where two hull segments meet at less than 90
// degrees (most vertices of the hull of a smooth surface sample) gets a protecting ball
// (radius: the largest power of two at most 0.4 times its distance to the nearest other
// input vertex). Its segments are split on concentric shells, and no Steiner point goes
// strictly inside the ball, so refinement ends; the bounds are met except in tets with a
// vertex next to such a ball (within about 1.5 radii), which are left as they are
// (RefineStats::protected_vertices, protected_refusals). Likewise a hull segment where
// two facets meet at an interior dihedral angle under 60 degrees (a tet domain's sharp
// edge) is covered by a chain of protecting balls and split only at their centres, and
// no other Steiner point goes inside them; the tets next to it
// are left as they are (RefineStats::protected_segments). Inputs without small angles
// (a box) are refined exactly as without the rules.
// Poor tets whose shortest edge is below RefineStats::size_floor are left as they are
// (RefineStats::below_size_floor), and a boundary split whose point would be nearer
// than it to the split element's vertices is refused (boundary_below_size_floor): the
// bounds are then not met there, and the final quality says so. No benchmark input or
// bundled surface comes near the floor.
// Scale: the mesh of an input scaled by a power of two is the mesh scaled, up to the top
// of the predicates' range (2^180). A Steiner point's coordinate below 2^-140 is 0 (and
// a strategy's point beyond 2^180 is outside the domain), so meshes can part from the
// scaled-up ones near the range's bottom: for a domain across a coordinate plane, once
// its size is below about 2^-87, since rounding leaves coordinates of about 2^-53 of
// the size next to the plane (a cylinder around the z axis parted at 2^-89).
// Threads: separate meshes can be refined on separate threads at once, with the results
// they get one after another (the caches are per thread); a mesh takes one thread.
// Cost: O(log n) queue work per insertion plus the strategy's placement.
RefineResult refine(core::Delaunay& mesh, const RefineParams& params, EventLog* log = nullptr);

class SteinerStrategy;
// The same loop with a caller's strategy (strategy.hpp); params.strategy is ignored.
RefineResult refine(core::Delaunay& mesh, const RefineParams& params, SteinerStrategy& strategy,
                    EventLog* log = nullptr);

// The domain refine() would read off this mesh with these parameters, without refining
// or changing it: a RefineStats with the domain's counters set (facets, facet_pieces,
// segments, coplanar_tolerance, points_put_on_facets, the fold_* and protected_*
// counters) and the rest 0. For trying coplanarity tolerances: the fold note of the
// command-line tool checks the one it names. Throws as refine() does on bad parameters
// or a mesh that is not three-dimensional. O(n) plus O(hull) work (and a copy of the
// mesh when the hull has many facets, as refine() makes).
RefineStats describe_domain(const core::Delaunay& mesh, const RefineParams& params);

// The quality summary of the finite tets of a mesh, except those in skip (sorted),
// against the bounds of params.
FinalQuality measure_quality(const core::Delaunay& mesh, const RefineParams& params,
                             std::span<const core::TetId> skip = {});

}  // namespace snowglobe::refine
