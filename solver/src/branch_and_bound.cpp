// Spatial branch and bound in front of the certified enumeration (kkt_enumerator.hpp).
#include "kkt_internal.hpp"

#include <algorithm>
#include <set>
#include <unordered_set>

namespace snowglobe::solver {

using namespace detail;

namespace {

struct Box {
  V3<DI> x;   // the box as an interval vector
  double ub;  // upper bound on the score over it
  int depth;
  // What can matter inside: a child inherits these from its parent, since a site that
  // cannot be nearest in the parent cannot in the child, and a primitive whose sign is
  // certain on the parent keeps it on the child (signs hold those).
  std::vector<int> sites, surfaces;
  std::vector<int> signs;
  bool operator<(const Box& o) const { return ub < o.ub; }
};

// Range of (x - c)² over an interval x.
DI square_range(const DI& x, const DI& c) {
  const DI d = x - c;
  return sqr(d);
}

}  // namespace

SolverResult solve_branch_and_bound(const Problem& problem, const SolverOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const int bound = bounding_ball(problem, problem.root());
  if (objective_count(problem) == 0 || bound < 0) return trivial(problem);
  const Inputs<DI> in = make_inputs<DI>(problem);
  const std::size_t n = objective_count(problem), np = problem.primitives().size();
  const Primitive& bb = problem.primitives()[static_cast<std::size_t>(bound)];
  Enumerator e(problem, options, bound);

  // Score bounds over a box: sites t² = |x - p|², planes t = |w n.x - w d|.
  auto objective_range = [&](std::size_t i, const V3<DI>& x) {
    if (in.planes) {
      const DI a = dot(in.N[i], x) - in.Nd[i];
      const double hi = std::max(std::fabs(a.lo()), std::fabs(a.hi()));
      const double lo = (a.lo() <= 0 && a.hi() >= 0) ? 0.0 : std::min(std::fabs(a.lo()), std::fabs(a.hi()));
      return DI(lo, hi);
    }
    return square_range(x[0], in.P[i][0]) + square_range(x[1], in.P[i][1]) + square_range(x[2], in.P[i][2]);
  };
  std::vector<DI> radius2(np);  // balls: r² = |c|² - Cterm
  for (std::size_t j = 0; j < np; ++j)
    if (in.ball[j]) radius2[j] = dot(in.C[j], in.C[j]) - in.Cterm[j];
  auto primitive_sign = [&](std::size_t j, const V3<DI>& x) {
    if (in.torus[j]) {
      const V3<DI> d = sub(x, in.TM[j]);
      const DI dd = square_range(x[0], in.TM[j][0]) + square_range(x[1], in.TM[j][1]) + square_range(x[2], in.TM[j][2]);
      const auto [E, G] = torus_polynomials(in, j, dd, dot(d, in.TW[j]));
      const Sgn sg = torus_side(sgn(E), sgn(G));
      return sg == Sgn::Neg ? -1 : (sg == Sgn::Pos ? 1 : 0);
    }
    const DI g = in.ball[j] ? square_range(x[0], in.C[j][0]) + square_range(x[1], in.C[j][1]) +
                                  square_range(x[2], in.C[j][2]) - radius2[j]
                            : dot(in.C[j], x) - in.Cterm[j];
    return g.lo() > 0 ? 1 : (g.hi() < 0 ? -1 : 0);
  };
  // Torus surfaces have no KKT closed form (kkt_internal.hpp): boxes they cross are split
  // down to torus_leaf, and the ones left bound the optimum from above.
  const bool has_torus = problem.has_torus();
  const double torus_leaf = options.torus_leaf * bb.s;
  double unresolved_ub = -INFINITY;
  // The best certainly feasible box centre (with a torus it may be the answer).
  struct CentrePoint {
    bool found = false;
    Vec3 x{};
    double lo = -INFINITY;  // a lower bound on the score at x
  } best_centre;
  std::vector<DI> range(n);  // scratch: objective ranges over the current box

  // A lower bound on the optimum from feasible box centres (prunes, never answers).
  double point_bound = -INFINITY;
  // Active sets already enumerated, packed: 4 + 4 indices of 16 bits (the problem sizes
  // the solver sees are far below 65535; larger ones fall back to the tree set).
  struct PackedHash {
    std::size_t operator()(const std::pair<std::uint64_t, std::uint64_t>& k) const noexcept {
      return std::hash<std::uint64_t>()(k.first * 0x9E3779B97F4A7C15ull ^ k.second);
    }
  };
  std::unordered_set<std::pair<std::uint64_t, std::uint64_t>, PackedHash> tried_packed;
  std::set<std::pair<std::vector<int>, std::vector<int>>> tried_wide;
  const bool packable = n < 0xFFFF && np < 0xFFFF;
  auto first_time = [&](const std::vector<int>& k, const std::vector<int>& m) {
    if (!packable) return tried_wide.insert({k, m}).second;
    std::uint64_t a = 0, b = 0;
    for (int i : k) a = (a << 16) | static_cast<std::uint64_t>(i + 1);
    for (int j : m) b = (b << 16) | static_cast<std::uint64_t>(j + 1);
    return tried_packed.insert({a, b}).second;
  };
  std::vector<int> K, M;
  // A binary heap on a vector (std::priority_queue's top() can only be copied out, and a
  // box carries three vectors).
  std::vector<Box> queue;
  auto push = [&](Box&& b) {
    queue.push_back(std::move(b));
    std::push_heap(queue.begin(), queue.end());
  };
  {
    const double R = bb.s;
    Box root{{DI(bb.v[0] - R, bb.v[0] + R), DI(bb.v[1] - R, bb.v[1] + R), DI(bb.v[2] - R, bb.v[2] + R)}, INFINITY, 0,
             {}, {}, std::vector<int>(np, 0)};
    for (std::size_t i = 0; i < n; ++i) root.sites.push_back(static_cast<int>(i));
    for (std::size_t j = 0; j < np; ++j) root.surfaces.push_back(static_cast<int>(j));
    push(std::move(root));
  }
  const double leaf_size = 1e-3 * bb.s;
  std::vector<int> still_sites, still_surfaces, at_centre;
  while (!queue.empty()) {
    std::pop_heap(queue.begin(), queue.end());
    Box box = std::move(queue.back());
    queue.pop_back();
    if (box.ub < std::max(e.incumbent(), point_bound)) continue;  // cannot beat what is known
    ++e.stats.boxes;
    // Surfaces that still cross the box; the others get their certain sign.
    still_surfaces.clear();
    for (int j : box.surfaces) {
      const int sg = primitive_sign(static_cast<std::size_t>(j), box.x);
      box.signs[static_cast<std::size_t>(j)] = sg;
      if (sg == 0) still_surfaces.push_back(j);
    }
    if (problem.classify(box.signs) == Problem::Membership::Outside) continue;
    double ub = INFINITY;
    for (int i : box.sites) {
      range[static_cast<std::size_t>(i)] = objective_range(static_cast<std::size_t>(i), box.x);
      ub = std::min(ub, range[static_cast<std::size_t>(i)].hi());
    }
    if (ub < std::max(e.incumbent(), point_bound)) continue;
    still_sites.clear();
    for (int i : box.sites)
      if (range[static_cast<std::size_t>(i)].lo() <= ub) still_sites.push_back(i);
    // The centre, if certainly feasible, bounds the optimum from below.
    {
      const V3<DI> c{DI(0.5 * (box.x[0].lo() + box.x[0].hi())), DI(0.5 * (box.x[1].lo() + box.x[1].hi())),
                     DI(0.5 * (box.x[2].lo() + box.x[2].hi()))};
      at_centre.assign(box.signs.begin(), box.signs.end());
      bool certain = true;
      for (int j : still_surfaces) {
        at_centre[static_cast<std::size_t>(j)] = primitive_sign(static_cast<std::size_t>(j), c);
        certain &= at_centre[static_cast<std::size_t>(j)] != 0;
      }
      if (certain && problem.classify(at_centre) == Problem::Membership::Inside) {
        double value = INFINITY;
        for (int i : still_sites) value = std::min(value, objective_range(static_cast<std::size_t>(i), c).lo());
        point_bound = std::max(point_bound, value);
        if (has_torus && value > best_centre.lo) best_centre = {true, {c[0].lo(), c[1].lo(), c[2].lo()}, value};
      }
    }
    const double size = std::max({box.x[0].hi() - box.x[0].lo(), box.x[1].hi() - box.x[1].lo(), box.x[2].hi() - box.x[2].lo()});
    bool torus_crossing = false;
    if (has_torus)
      for (int j : still_surfaces) torus_crossing |= in.torus[static_cast<std::size_t>(j)];
    const bool small_sets = still_sites.size() <= 3 && still_surfaces.size() <= 3;
    const bool torus_leaf_reached = size < torus_leaf || box.depth >= 80 || e.stats.boxes >= options.torus_box_budget;
    if (torus_crossing && !torus_leaf_reached) {
      // fall through to the split
    } else if (torus_crossing && !small_sets) {
      // Left unresolved: whatever optimum it holds, on the torus or not, is at most ub.
      ++e.stats.unresolved_boxes;
      unresolved_ub = std::max(unresolved_ub, ub);
      continue;
    } else if (small_sets || size < leaf_size || box.depth >= 40 || torus_crossing) {
      if (torus_crossing) {
        ++e.stats.unresolved_boxes;
        unresolved_ub = std::max(unresolved_ub, ub);
      }
      // Every combination of the local functions and surfaces, once per solve.
      for_each_subset(still_sites, 4, K, [&](const std::vector<int>& k) {
        if (k.empty()) return;
        for_each_subset(still_surfaces, 4 - k.size(), M, [&](const std::vector<int>& m) {
          if (first_time(k, m)) e.consider(k, m);
        });
      });
      continue;
    }
    // Split along the longest axis; the children inherit what can still matter.
    std::size_t axis = 0;
    for (std::size_t k = 1; k < 3; ++k)
      if (box.x[k].hi() - box.x[k].lo() > box.x[axis].hi() - box.x[axis].lo()) axis = k;
    const double mid = 0.5 * (box.x[axis].lo() + box.x[axis].hi());
    box.sites = still_sites;
    box.surfaces = still_surfaces;
    box.ub = ub;
    ++box.depth;
    Box upper = box;
    box.x[axis] = DI(box.x[axis].lo(), mid);
    upper.x[axis] = DI(mid, upper.x[axis].hi());
    push(std::move(box));
    push(std::move(upper));
  }
  SolverResult r = e.finish();
  if (unresolved_ub > -INFINITY) {
    // The optimum may sit on a torus surface inside an unresolved box: the enclosure
    // widens to cover those boxes, and the best feasible point known answers.
    const bool planes = in.planes;
    auto value = [&](double score, bool up) {
      if (planes) return score;
      const double v = std::sqrt(std::max(0.0, score));
      return up ? detail::next_up(v) : detail::next_down(v);
    };
    const double hi = value(unresolved_ub, true);
    const bool optimal = r.status == SolverResult::Status::Optimal;
    if (!optimal || hi > r.value_hi) {
      r.approximate = true;
      if (best_centre.found && (!optimal || value(best_centre.lo, false) > r.value_lo)) {
        r.status = SolverResult::Status::Optimal;
        r.point = best_centre.x;
        r.value_lo = value(best_centre.lo, false);
        r.active_sites.clear();
        r.active_primitives.clear();
        r.tie = false;
      }
      if (r.status == SolverResult::Status::Optimal) r.value_hi = std::max(r.value_hi, hi);
      else r.status = SolverResult::Status::Undecided;
      r.stats = e.stats;
    }
  }
  r.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace snowglobe::solver
