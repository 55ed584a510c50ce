// Spatial branch and bound in front of the certified enumeration (kkt_enumerator.hpp).
#include "box_bound.hpp"
#include "kkt_internal.hpp"

#include <algorithm>
#include <array>
#include <unordered_map>
#include <set>
#include <span>
#include <cstdint>

namespace snowglobe::solver {

using namespace detail;

namespace {

// A box of the search: its extent, an upper bound on the score over it, and what can
// still matter inside, as ranges of the shared pools (a child inherits its parent's:
// a site that cannot be nearest in the parent cannot in the child, and a primitive whose
// sign is certain on the parent keeps it on the child). Both children share the
// parent's lists, so a split costs no allocation.
struct Box {
  double lo[3], hi[3];
  double ub;
  int depth;
  std::uint32_t sites, n_sites;        // into the site pool
  std::uint32_t surfaces, n_surfaces;  // into the surface pool
  std::uint32_t signs;                 // into the sign pool: one sign per primitive
  std::uint32_t conjuncts, n_conjuncts;  // into the conjunct pool: the ones not yet certain
};

// Box bounds are computed in plain doubles and widened afterwards: every quantity below
// is a sum of at most four nonnegative rounded terms (relative error <= 5u), or a
// linear form whose rounding error is bounded by its magnitudes, so a relative margin of
// 1e-15 (> 8u) and an absolute one for underflow make the bounds sound without the
// per-operation outward rounding of DoubleInterval.
constexpr double kRel = 1e-15, kAbs = 1e-300;
// Surface-free boxes with up to this many sites are leaves (4: 1 combination, 5: 5;
// 4 and 6 measured slightly slower).
constexpr std::size_t kInteriorLeafSites = 5;
// The largest box, relative to the bounding ball's radius, searched for torus KKT points.
constexpr double kTorusSearchScale = 1.0 / 16;
// Boxes with at most this many sites left, below the root, get the second-order bound
// (box_bound.hpp), and its programme's vertex is tried as a lower bound. Measured
// (2026-12-17, instructions): once that guess existed, 24 and 1 against 12-64 and 0-4
// -- 12 and 4, the best before it, cost 6% more on refinement's problems and 12-14%
// on the bench's.
constexpr std::size_t kBoundSites = 24;
constexpr int kBoundDepth = 1;
inline double widen_up(double x) { return x + std::fabs(x) * kRel + kAbs; }
inline double widen_down(double x) { return x - std::fabs(x) * kRel - kAbs; }

// Range of |x - p|² over the box, unwidened: the sign of each difference is exact.
inline void distance2_range(const double* lo, const double* hi, const double* p, double& mn, double& mx) {
  mn = 0.0;
  mx = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double a = lo[k] - p[k], b = hi[k] - p[k];
    const double a2 = a * a, b2 = b * b;
    mx += a2 > b2 ? a2 : b2;
    if (a > 0) mn += a2;
    else if (b < 0) mn += b2;
  }
}

// An upper bound on max over the box of min(|x - p|², |x - q|²). The region where p is
// the nearer is the box cut by the bisector halfspace, a polytope whose vertices are box
// corners and the points where box edges cross the bisector plane; |x - p|² is convex,
// so it peaks at one of them. Plain doubles: the corner values carry the relative
// margin of distance2_range, and a crossing -- where the rounded g = |x - p|² - |x - q|²
// changes sign by more than its error -- is computed at t = g0 / (g0 - g1) along the
// edge, its value widened by the distance's slope times the crossing's position error
// (|dt| <= (e0 + e1) / (|g0 - g1| - e0 - e1) for errors e of g); an edge whose sign change is not
// certain is bounded by its endpoints' larger distance (both are convex along it).
// Stops as soon as the bound reaches cap (then returns at least cap), since only a bound
// below the caller's single-site one is of use.
double nearer_of_two_bound(const double* lo, const double* hi, const double* p, const double* q, double cap) {
  constexpr double u = 1.2e-16;  // unit roundoff, rounded up
  auto d2 = [](const double* x, const double* s) {
    const double a = x[0] - s[0], b = x[1] - s[1], c = x[2] - s[2];
    return a * a + b * b + c * c;
  };
  // Corner c takes hi on axis k when bit k of c is set. Its squared distances are sums
  // of per-axis squares, added in the order d2 adds them (the same rounded values).
  double sp[3][2], sq[3][2];
  for (int k = 0; k < 3; ++k) {
    const double a = lo[k] - p[k], b = hi[k] - p[k], c = lo[k] - q[k], d = hi[k] - q[k];
    sp[k][0] = a * a, sp[k][1] = b * b, sq[k][0] = c * c, sq[k][1] = d * d;
  }
  double dp[8], dq[8], best = 0;
  for (int c = 0; c < 8; ++c) {
    const int i = c & 1, j = (c >> 1) & 1, k = c >> 2;
    dp[c] = sp[0][i] + sp[1][j] + sp[2][k];
    dq[c] = sq[0][i] + sq[1][j] + sq[2][k];
    best = std::max(best, std::min(dp[c], dq[c]));
  }
  best = widen_up(best);
  if (best >= cap) return best;
  // The certain side of the bisector at each corner (0: within rounding of it).
  double g[8], e[8];
  int side[8];
  bool one_side = true;
  for (int c = 0; c < 8; ++c) {
    g[c] = dp[c] - dq[c];
    e[c] = 8 * u * (dp[c] + dq[c]) + kAbs;
    side[c] = g[c] > e[c] ? 1 : (g[c] < -e[c] ? -1 : 0);
    one_side &= side[c] != 0 && side[c] == side[0];
  }
  if (one_side) return best;  // the bisector misses the box: the corners decide
  // The box's twelve edges: corner c (bit k clear) to corner o along axis k.
  static constexpr int kEdges[12][3] = {{0, 1, 0}, {2, 3, 0}, {4, 5, 0}, {6, 7, 0}, {0, 2, 1}, {1, 3, 1},
                                        {4, 6, 1}, {5, 7, 1}, {0, 4, 2}, {1, 5, 2}, {2, 6, 2}, {3, 7, 2}};
  for (const auto& edge : kEdges) {
    const int c = edge[0], o = edge[1], k = edge[2];
    if (side[c] != 0 && side[c] == side[o]) continue;  // no crossing
    if (side[c] == 0 || side[o] == 0) {
      best = std::max(best, widen_up(std::max({dp[c], dq[c], dp[o], dq[o]})));
      if (best >= cap) return best;
      continue;
    }
    const double g0 = g[c], g1 = g[o], e0 = e[c], e1 = e[o];
    const double t = g0 / (g0 - g1);
    const double dt = (e0 + e1) / (std::fabs(g0 - g1) - e0 - e1) + 4 * u;  // > 0: |g0|, |g1| exceed e0, e1
    const double len = hi[k] - lo[k];
    double x[3];
    for (int a = 0; a < 3; ++a) x[a] = (c >> a) & 1 ? hi[a] : lo[a];
    x[k] = lo[k] + t * len;
    const double dx = dt * len + 4 * u * (std::fabs(lo[k]) + std::fabs(hi[k]));
    const double v = std::max(d2(x, p), d2(x, q));
    best = std::max(best, widen_up(v + 2 * (std::sqrt(v) + dx) * dx * (1 + 8 * u)));
    if (best >= cap) return best;
  }
  return best;
}

// Shrinks the box [lo, hi] to a box that still holds its intersection with the ball
// |x - c|² <= r2 (r2 an upper bound on the squared radius): along each axis, the ball's
// chord at the box's nearest point in the other two. False when the intersection is
// empty. Every rounded quantity is pushed outward, so no point of box and ball is lost.
bool contract_to_ball(double* lo, double* hi, const double* c, double r2) {
  for (int k = 0; k < 3; ++k) {
    double d2 = 0;
    for (int j = 0; j < 3; ++j) {
      if (j == k) continue;
      const double a = lo[j] - c[j], b = c[j] - hi[j];
      if (a > 0) d2 += a * a;
      else if (b > 0) d2 += b * b;
    }
    const double s2 = widen_up(r2 - widen_down(d2));
    if (s2 < 0) return false;
    const double h = widen_up(std::sqrt(s2));
    const double from = widen_down(c[k] - h), to = widen_up(c[k] + h);
    if (from > lo[k]) lo[k] = from;
    if (to < hi[k]) hi[k] = to;
    if (lo[k] > hi[k]) return false;
  }
  return true;
}

// The same for the halfspace n.x <= d: along each axis k with n_k != 0, the bound the
// other axes' smallest n_j x_j leave to x_k (errors of the sum and the division widened).
bool contract_to_halfspace(double* lo, double* hi, const double* n, double d) {
  for (int k = 0; k < 3; ++k) {
    if (n[k] == 0) continue;
    double rest = d, mag = std::fabs(d);
    for (int j = 0; j < 3; ++j) {
      if (j == k) continue;
      const double a = n[j] * lo[j], b = n[j] * hi[j];
      rest -= std::min(a, b);
      mag += std::max(std::fabs(a), std::fabs(b));
    }
    const double t = rest + mag * kRel + kAbs;  // >= the exact d - sum_j min n_j x_j
    if (n[k] > 0) {
      const double to = widen_up(t / n[k]);
      if (to < hi[k]) hi[k] = to;
    } else {
      const double from = t / n[k];
      const double down = widen_down(from);
      if (down > lo[k]) lo[k] = down;
    }
    if (lo[k] > hi[k]) return false;
  }
  return true;
}

// Shrinks the box [lo, hi] to a box that still holds every point whose squared distance
// to each of the n points (X[i], Y[i], Z[i]) is at least lb: a slab of the box along a
// face that lies wholly inside one ball |x - p|² < lb holds no such point. The slab
// [lo_k, t] is inside the ball when its farthest points are, that is when the other two
// axes' largest squares Mo leave r² = lb - Mo >= (lo_k - p_k)² and t <= p_k + r.
// Every rounded quantity is pushed so that only certainly covered slabs go (the closed
// complement of the balls stays whole). False when the whole box goes. O(n).
bool contract_to_outside_balls(double* lo, double* hi, const double* X, const double* Y, const double* Z, std::size_t n,
                               double lb) {
  constexpr double u = 1.2e-16;  // unit roundoff, rounded up
  const double lbm = lb * (1 - 8 * u);
  for (std::size_t i = 0; i < n; ++i) {
    const double p[3] = {X[i], Y[i], Z[i]};
    double a[3], b[3], a2[3], b2[3], f[3];
    for (int k = 0; k < 3; ++k) {
      a[k] = lo[k] - p[k], b[k] = hi[k] - p[k];
      a2[k] = a[k] * a[k], b2[k] = b[k] * b[k];
      f[k] = std::max(a2[k], b2[k]);
    }
    // A face inside the ball has its two far axes' squares below lb: most sites have no
    // such face, and skip the per-axis work.
    if ((f[0] + f[1] + f[2] - std::max({f[0], f[1], f[2]})) * (1 - 4 * u) >= lbm) continue;
    for (int k = 0; k < 3; ++k) {
      const int k1 = k == 0 ? 1 : 0, k2 = k == 2 ? 1 : 2;
      const double r2 = lbm - ((f[k1] + f[k2]) * (1 + 8 * u) + kAbs);
      if (!(r2 > 0) || (a2[k] > r2 && b2[k] > r2)) continue;
      const double r = std::sqrt(r2) * (1 - 4 * u);
      const double slack = (std::fabs(p[k]) + r) * (4 * u) + kAbs;
      if (std::fabs(a[k]) * (1 + 4 * u) <= r) {
        const double t = p[k] + r - slack;
        if (t >= hi[k]) return false;
        if (t > lo[k]) lo[k] = t;
      }
      if (std::fabs(b[k]) * (1 + 4 * u) <= r) {
        const double t = p[k] - r + slack;
        if (t <= lo[k]) return false;
        if (t < hi[k]) hi[k] = t;
      }
      a[k] = lo[k] - p[k], b[k] = hi[k] - p[k];
      a2[k] = a[k] * a[k], b2[k] = b[k] * b[k];
      f[k] = std::max(a2[k], b2[k]);
    }
  }
  return true;
}

// The same for one literal of the second-order bound (box_bound.hpp).
bool contract_to_literal(double* lo, double* hi, const BoxLiteral& l) {
  // (The squared radii are rounded products: moved by far more than their rounding.)
  switch (l.kind) {
    case BoxLiteral::Kind::InsideBall:
      return contract_to_ball(lo, hi, l.v, l.s * l.s * (1 + 1e-15));
    case BoxLiteral::Kind::OutsideBall:
      return contract_to_outside_balls(lo, hi, &l.v[0], &l.v[1], &l.v[2], 1, l.s * l.s * (1 - 1e-15));
    case BoxLiteral::Kind::BelowPlane:
      return contract_to_halfspace(lo, hi, l.v, l.s);
    case BoxLiteral::Kind::AbovePlane: {
      const double m[3] = {-l.v[0], -l.v[1], -l.v[2]};
      return contract_to_halfspace(lo, hi, m, -l.s);
    }
  }
  return true;
}

// Moves x, a guess at a box's best feasible point, back across each literal it violates
// -- onto the sphere of a ball it leaves or enters, onto a plane it crosses -- staying in
// the box [lo, hi]. A heuristic: the caller checks the result. (The second-order bound's
// programme relaxes "inside a ball" to a halfspace, so its vertex often lies just
// outside the ball, and the optimum of refinement's problems mostly lies on the picking
// region's sphere.)
void pull_inside_literals(double* x, std::span<const BoxLiteral> literals, const double* lo, const double* hi) {
  for (const BoxLiteral& l : literals) {
    if (l.kind == BoxLiteral::Kind::InsideBall || l.kind == BoxLiteral::Kind::OutsideBall) {
      const double d[3] = {x[0] - l.v[0], x[1] - l.v[1], x[2] - l.v[2]};
      const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      const bool into = l.kind == BoxLiteral::Kind::InsideBall;
      if (into ? !(len > l.s) : !(len < l.s && len > 0)) continue;
      const double f = l.s * (into ? 1 - 1e-12 : 1 + 1e-12) / len;
      for (int k = 0; k < 3; ++k) x[k] = std::clamp(l.v[k] + d[k] * f, lo[k], hi[k]);
    } else {
      const double sg = l.kind == BoxLiteral::Kind::BelowPlane ? 1.0 : -1.0;
      const double over = sg * (l.v[0] * x[0] + l.v[1] * x[1] + l.v[2] * x[2] - l.s);
      if (!(over > 0)) continue;
      const double nn = l.v[0] * l.v[0] + l.v[1] * l.v[1] + l.v[2] * l.v[2];
      const double t = over * (1 + 1e-12) / nn + 1e-300;
      for (int k = 0; k < 3; ++k) x[k] = std::clamp(x[k] - sg * t * l.v[k], lo[k], hi[k]);
    }
  }
}

// Open-addressing set of packed active sets (std::unordered_set allocates per insert,
// and a solve inserts every combination it enumerates).
class PackedSet {
 public:
  // Empties the set, keeping a moderate capacity for the next solve. Only the slots in
  // use are reset: one large solve left the table at thousands of slots, and filling
  // them all before each of the small solves after it (a 2,244-slot mean in refining
  // 50,000 points) wrote 36 KB per solve.
  void clear() {
    if (slots_.size() > 4096) slots_ = std::vector<Slot>(256);
    else
      for (std::uint32_t i : used_) slots_[i] = Slot{};
    used_.clear();
  }
  bool insert(std::uint64_t a, std::uint64_t b) {
    if (2 * (used_.size() + 1) > slots_.size()) grow();
    return insert_slot(a, b);
  }

 private:
  struct Slot {
    std::uint64_t a = 0, b = 0;  // a == 0: empty (packed sets have a nonzero first word)
  };
  bool insert_slot(std::uint64_t a, std::uint64_t b) {
    const std::size_t mask = slots_.size() - 1;
    for (std::size_t i = hash(a, b) & mask;; i = (i + 1) & mask) {
      if (slots_[i].a == 0) {
        slots_[i] = {a, b};
        used_.push_back(static_cast<std::uint32_t>(i));
        return true;
      }
      if (slots_[i].a == a && slots_[i].b == b) return false;
    }
  }
  static std::size_t hash(std::uint64_t a, std::uint64_t b) {
    const std::uint64_t h = (a * 0x9E3779B97F4A7C15ull) ^ (b + 0x632BE59BD9B4E019ull + (a << 6));
    return static_cast<std::size_t>(h ^ (h >> 29));
  }
  void grow() {
    std::vector<Slot> old = std::move(slots_);
    slots_.assign(old.empty() ? 256 : 2 * old.size(), Slot{});
    used_.clear();
    for (const Slot& s : old)
      if (s.a != 0) insert_slot(s.a, s.b);
  }
  std::vector<Slot> slots_;
  std::vector<std::uint32_t> used_;  // the occupied slots' indices
};

// What a box's sign test of one primitive reads. Ball: centre v, the thresholds a, b
// the rounded squared-distance range is compared with (r² enclosed, margins included).
// Halfspace: normal v, offset a, |offset| b. Torus (kind 2): tested from the inputs.
struct SignRecord {
  double v[3];
  double a, b;
  int kind;
};

// A heap entry: (upper bound, index) into the stored boxes, so that sifting moves 16
// bytes instead of a whole box.
struct Entry {
  double ub;
  std::uint32_t box;
  bool operator<(const Entry& o) const { return ub < o.ub; }
};

// Memoised conjunct tables (solve_branch_and_bound) by formula shape: membership as a
// function of the sign pattern depends on the shape alone.
struct ShapeTables {
  struct Shape {
    std::array<std::uint8_t, 40> code{};
    std::size_t len = 0;
    bool operator==(const Shape& o) const {
      return len == o.len && std::equal(code.begin(), code.begin() + static_cast<std::ptrdiff_t>(len), o.code.begin());
    }
  };
  struct Hash {
    std::size_t operator()(const Shape& s) const {
      std::uint64_t h = 0xcbf29ce484222325ull;
      for (std::size_t i = 0; i < s.len; ++i) h = (h ^ s.code[i]) * 0x100000001b3ull;
      return static_cast<std::size_t>(h);
    }
  };
  std::unordered_map<Shape, std::uint32_t, Hash> at;
  std::vector<std::int8_t> tables;
  // Beside each membership entry, the literals it implies (implied_literals).
  static constexpr std::uint16_t kNoLiterals = 0xFFFF;
  std::vector<std::uint16_t> implied;
  // The offset of the shape's table of `size` entries, made (all `unset`) when new.
  std::uint32_t table_of(const Shape& shape, std::size_t size, std::int8_t unset) {
    const auto [it, fresh] = at.try_emplace(shape, static_cast<std::uint32_t>(tables.size()));
    if (fresh) {
      tables.resize(tables.size() + size, unset);
      implied.resize(tables.size(), kNoLiterals);
    }
    return it->second;
  }
};

// Lists of ints in one array (list i is items[start[i], start[i + 1])), so that a
// solve's per-conjunct and per-primitive lists cost no allocation of their own.
struct Lists {
  std::vector<std::uint32_t> start{0};
  std::vector<int> items;
  void clear() {
    start.assign(1, 0);
    items.clear();
  }
  void close() { start.push_back(static_cast<std::uint32_t>(items.size())); }  // ends the last list
  std::span<const int> operator[](std::size_t i) const {
    return {items.data() + start[i], items.data() + start[i + 1]};
  }
};

// The containers of one solve, kept per thread between solves: refinement runs
// thousands of small solves, and allocating the pools afresh each time cost about a
// tenth of their time. Containers a huge solve (a torus budget's hundreds of thousands
// of boxes) grew are released afterwards, so a thread keeps at most a few megabytes.
struct Workspace {
  std::vector<int> site_pool, surface_pool, sign_pool, conjunct_pool;
  std::vector<double> site_x, site_y, site_z;
  // The site and sign pools are used up to these counts and keep their size between
  // solves: a box appends its kept sites and its changed signs, and resizing for each
  // was a call and a fill of what is overwritten.
  std::size_t site_used = 0, sign_used = 0;
  void reserve_sites(std::size_t size) {
    if (size <= site_pool.size()) return;
    const std::size_t grown = std::max(size, 2 * site_pool.size());
    site_pool.resize(grown);
    for (auto* v : {&site_x, &site_y, &site_z}) v->resize(grown);
  }
  void reserve_signs(std::size_t size) {
    if (size > sign_pool.size()) sign_pool.resize(std::max(size, 2 * sign_pool.size()));
  }
  std::vector<Entry> queue;
  std::vector<Box> boxes;
  std::vector<std::uint32_t> free_slots;
  std::vector<int> leaf_sites, leaf_surfaces, live_nodes, at_centre, K, M;
  // Per-box scratch, sized once per solve for the worst case (a box's lists are views
  // of their first entries; resizing vectors per box was a call and a fill each).
  std::vector<int> site_scratch, surface_scratch, signed_scratch, conjunct_scratch;
  std::vector<std::uint32_t> pos_scratch;  // the kept sites' positions in the box's site arrays
  std::vector<double> range_lo, range_hi;
  std::vector<std::uint32_t> table_at;
  std::vector<double> radius2_lo, radius2_hi;
  std::vector<SignRecord> records;
  std::vector<int> conjunct_nodes, conjunct_convex, stack;
  Lists conjunct_primitives, primitive_conjuncts;
  std::vector<char> undecided, conjunct_mark;
  PackedSet tried_packed;
  // The second-order box bound's inputs and scratch.
  BoxBounder bounder;
  std::vector<BoxLiteral> literals;
  std::vector<double> bound_x, bound_y, bound_z;
  std::vector<int> completion;  // one sign per primitive: a conjunct's patterns completed

  void clear() {
    for (auto* v : {&surface_pool, &conjunct_pool, &leaf_sites, &leaf_surfaces, &live_nodes, &at_centre, &K, &M})
      v->clear();
    for (auto* v : {&range_lo, &range_hi}) v->clear();
    site_used = sign_used = 0;
    queue.clear();
    boxes.clear();
    free_slots.clear();
    tried_packed.clear();
  }
  void trim() {
    constexpr std::size_t kKeep = 1 << 16;  // elements
    auto release = [](auto& v) {
      if (v.capacity() > kKeep) std::remove_reference_t<decltype(v)>().swap(v);
    };
    for (auto* v : {&surface_pool, &sign_pool, &conjunct_pool}) release(*v);
    if (site_pool.capacity() > kKeep) {  // the four site arrays keep one size
      release(site_pool);
      for (auto* v : {&site_x, &site_y, &site_z}) std::vector<double>().swap(*v);
    }
    release(queue);
    release(boxes);
    release(free_slots);
  }
};

}  // namespace

SolverResult solve_branch_and_bound(const Problem& problem, const SolverOptions& options) {
  if (const auto u = unit_scaled(problem)) return scaled_back(solve_branch_and_bound(u->problem, options), *u);
  const auto start = std::chrono::steady_clock::now();
  const int bound = bounding_ball(problem, problem.root());
  if (objective_count(problem) == 0 || bound < 0) return trivial(problem);
  Enumerator e(problem, options, bound);
  const Inputs<DI>& in = e.inputs();
  const std::size_t n = objective_count(problem), np = problem.primitives().size();
  const Primitive& bb = problem.primitives()[static_cast<std::size_t>(bound)];
  thread_local Workspace ws;
  ws.clear();

  // Score bounds over a box: sites t² = |x - p|² in plain doubles; weighted planes
  // t = |w n.x - w d| through the DoubleInterval inputs (w n and w d are rounded
  // products, and plane objectives are rare and small), which live in the frame centred
  // at e.origin().
  const bool planes = in.planes;
  auto local_box = [&](const double* lo, const double* hi) {
    return e.to_local({DI(lo[0], hi[0]), DI(lo[1], hi[1]), DI(lo[2], hi[2])});
  };
  auto objective_range = [&](std::size_t i, const double* lo, const double* hi, double& mn, double& mx) {
    if (planes) {
      const V3<DI> x = local_box(lo, hi);
      const DI a = dot(in.N[i], x) - in.Nd[i];
      mx = std::max(std::fabs(a.lo()), std::fabs(a.hi()));
      mn = (a.lo() <= 0 && a.hi() >= 0) ? 0.0 : std::min(std::fabs(a.lo()), std::fabs(a.hi()));
      return;
    }
    distance2_range(lo, hi, problem.sites()[i].data(), mn, mx);
    mn = std::max(0.0, widen_down(mn));
    mx = widen_up(mx);
  };
  std::vector<double>&radius2_lo = ws.radius2_lo, &radius2_hi = ws.radius2_hi;  // balls: r² = |c|² - Cterm, enclosed
  radius2_lo.resize(np);
  radius2_hi.resize(np);
  for (std::size_t j = 0; j < np; ++j)
    if (in.ball[j]) {
      const DI r2 = dot(in.C[j], in.C[j]) - in.Cterm[j];
      radius2_lo[j] = r2.lo();
      radius2_hi[j] = r2.hi();
    }
  auto torus_box_sign = [&](std::size_t j, const double* lo, const double* hi) {
    const V3<DI> x = local_box(lo, hi);
    const V3<DI> d = sub(x, in.TM[j]);
    const DI dd = sqr(d[0]) + sqr(d[1]) + sqr(d[2]);
    const auto [E, G] = torus_polynomials(in, j, dd, dot(d, in.TW[j]));
    const Sgn sg = torus_side(sgn(E), sgn(G));
    return sg == Sgn::Neg ? -1 : (sg == Sgn::Pos ? 1 : 0);
  };
  // Each primitive's box test data in one 48-byte record (the Primitive and the ball
  // radii arrays were three loads from three places per test).
  std::vector<SignRecord>& records = ws.records;
  records.resize(np);
  for (std::size_t j = 0; j < np; ++j) {
    const Primitive& q = problem.primitives()[j];
    SignRecord& r = records[j];
    r.v[0] = q.v[0], r.v[1] = q.v[1], r.v[2] = q.v[2];
    r.kind = q.kind == Primitive::Kind::Ball ? 0 : (q.kind == Primitive::Kind::Halfspace ? 1 : 2);
    if (q.kind == Primitive::Kind::Ball) {
      // The margins of widen_down(min) > r²_hi and widen_up(max) < r²_lo, moved onto
      // the thresholds: (1 + 2 kRel) covers 1 / (1 - kRel), and the rounding of these
      // products is far below the margin.
      r.a = (radius2_lo[j] - kAbs) * (1 - 2 * kRel);
      r.b = (radius2_hi[j] + kAbs) * (1 + 2 * kRel);
    } else {
      r.a = q.s;
      r.b = std::fabs(q.s);
    }
  }
  auto primitive_sign = [&](std::size_t j, const double* lo, const double* hi) __attribute__((always_inline)) {
    const SignRecord& q = records[j];
    if (q.kind == 0) {
      // distance2_range, branch-free (a > 0 implies b > 0): ball signs are most of the
      // box work on problems with many forbidden regions, and their branches mispredict.
      double mn = 0, mx = 0;
      for (int k = 0; k < 3; ++k) {
        const double a = lo[k] - q.v[k], b = hi[k] - q.v[k];
        const double a2 = a * a, b2 = b * b;
        mx += a2 > b2 ? a2 : b2;
        mn += (a > 0 ? a2 : 0.0) + (b < 0 ? b2 : 0.0);
      }
      const int out = mn > q.b;
      const int in_ = mx < q.a;
      return out - in_;
    }
    if (q.kind == 2) return torus_box_sign(j, lo, hi);
    return halfspace_box_sign(q.v, q.a, q.b, lo, hi);
  };
  // The region as a conjunction (the root's children when it is an And, else the root):
  // a conjunct certainly satisfied on a box is for all its sub-boxes, and its surfaces
  // cannot be active there -- near the optimum, S is the intersection of the others --
  // so a box tracks its undecided conjuncts, and only their surfaces count.
  std::vector<int>& conjunct_nodes = ws.conjunct_nodes;
  Lists& conjunct_primitives = ws.conjunct_primitives;
  conjunct_nodes.clear();
  conjunct_primitives.clear();
  {
    const int root = problem.root();
    const auto& nodes = problem.nodes();
    if (root >= 0 && nodes[static_cast<std::size_t>(root)].op == Formula::Op::And)
      conjunct_nodes.assign(nodes[static_cast<std::size_t>(root)].children.begin(), nodes[static_cast<std::size_t>(root)].children.end());
    else if (root >= 0)
      conjunct_nodes.push_back(root);
    std::vector<int>& stack = ws.stack;
    std::vector<int>& prims = conjunct_primitives.items;
    for (int c : conjunct_nodes) {
      const std::size_t first = prims.size();
      stack.assign(1, c);
      while (!stack.empty()) {
        const Formula& f = nodes[static_cast<std::size_t>(stack.back())];
        stack.pop_back();
        if (f.op == Formula::Op::Inside || f.op == Formula::Op::Outside) prims.push_back(f.primitive);
        else stack.insert(stack.end(), f.children.begin(), f.children.end());
      }
      const auto from = prims.begin() + static_cast<std::ptrdiff_t>(first);
      std::sort(from, prims.end());
      prims.erase(std::unique(from, prims.end()), prims.end());
      conjunct_primitives.close();
    }
  }
  // Conjuncts that are "inside a ball" or "inside a halfspace": every box shrinks to the
  // bounding box of its intersection with them (the feasible part of a box lies there),
  // which cuts the boxes a solve examines by a third to a half (the bounding ball alone
  // leaves its corners, and the picking ball inside the snow globe all of the globe's).
  std::vector<int>& conjunct_convex = ws.conjunct_convex;
  conjunct_convex.assign(conjunct_nodes.size(), -1);
  for (std::size_t c = 0; c < conjunct_nodes.size(); ++c) {
    const Formula& f = problem.nodes()[static_cast<std::size_t>(conjunct_nodes[c])];
    if (f.op == Formula::Op::Inside && problem.primitives()[static_cast<std::size_t>(f.primitive)].kind != Primitive::Kind::Torus)
      conjunct_convex[c] = f.primitive;
  }
  Lists& primitive_conjuncts = ws.primitive_conjuncts;  // the inverse, by counting sort
  {
    std::vector<std::uint32_t>& at = primitive_conjuncts.start;
    at.assign(np + 1, 0);
    for (int j : conjunct_primitives.items) ++at[static_cast<std::size_t>(j) + 1];
    for (std::size_t j = 0; j < np; ++j) at[j + 1] += at[j];
    primitive_conjuncts.items.resize(conjunct_primitives.items.size());
    std::vector<int>& fill = ws.stack;  // next free position per primitive
    fill.assign(at.begin(), at.end() - 1);
    for (std::size_t c = 0; c < conjunct_nodes.size(); ++c)
      for (int j : conjunct_primitives[c])
        primitive_conjuncts.items[static_cast<std::size_t>(fill[static_cast<std::size_t>(j)]++)] = static_cast<int>(c);
  }
  // Each conjunct's membership as a function of its primitives' signs, memoised: a
  // conjunct tests a handful of primitives (a forbidden region four), so a table of
  // 3^m entries, filled as sign patterns occur, replaces walking its formula tree --
  // which every box did for each of its conjuncts, at its centre too.
  // Conjuncts of one shape -- the same formula over their primitives taken in order, as
  // every forbidden region is -- have the same table, so one per shape is kept per
  // thread across solves (filling them anew in every solve was 2% of a refinement).
  constexpr std::size_t kTablePrimitives = 6;
  constexpr std::int8_t kUnset = -1;
  thread_local ShapeTables shapes;
  if (shapes.tables.size() > (1u << 20)) shapes = ShapeTables{};  // a bound on what a thread keeps
  std::vector<std::int8_t>& tables = shapes.tables;
  std::vector<std::uint32_t>& table_at = ws.table_at;
  table_at.assign(conjunct_nodes.size(), UINT32_MAX);
  ShapeTables::Shape last_shape;
  std::uint32_t last_at = 0;
  bool have_last = false;
  for (std::size_t c = 0; c < conjunct_nodes.size(); ++c) {
    const std::span<const int> prims = conjunct_primitives[c];
    if (prims.size() > kTablePrimitives) continue;
    // The shape: the conjunct's tree in preorder, each node's operation, an And's or
    // Or's child count, a leaf's primitive as its rank among the conjunct's.
    ShapeTables::Shape shape;
    std::vector<int>& stack = ws.stack;
    stack.assign(1, conjunct_nodes[c]);
    bool fits = true;
    while (!stack.empty() && fits) {
      const Formula& f = problem.nodes()[static_cast<std::size_t>(stack.back())];
      stack.pop_back();
      fits = shape.len + 2 <= shape.code.size();
      if (!fits) break;
      shape.code[shape.len++] = static_cast<std::uint8_t>(f.op);
      if (f.op == Formula::Op::Inside || f.op == Formula::Op::Outside) {
        shape.code[shape.len++] = static_cast<std::uint8_t>(std::find(prims.begin(), prims.end(), f.primitive) - prims.begin());
      } else {
        fits = f.children.size() < 256;
        shape.code[shape.len++] = static_cast<std::uint8_t>(f.children.size());
        for (std::size_t k = f.children.size(); k-- > 0;) stack.push_back(f.children.begin()[k]);
      }
    }
    if (!fits) continue;  // an unusually large conjunct: walked, not tabled
    // (Consecutive conjuncts -- the forbidden regions -- mostly share a shape: the
    // previous one's table without hashing.)
    if (have_last && shape == last_shape) {
      table_at[c] = last_at;
      continue;
    }
    std::size_t size = 1;
    for (std::size_t i = 0; i < prims.size(); ++i) size *= 3;
    table_at[c] = last_at = shapes.table_of(shape, size, kUnset);
    last_shape = shape;
    have_last = true;
  }
  auto classify = [&](int c, const int* signs) {
    const std::uint32_t at = table_at[static_cast<std::size_t>(c)];
    if (at == UINT32_MAX) return problem.classify_node(conjunct_nodes[static_cast<std::size_t>(c)], signs);
    std::size_t index = 0;
    for (int j : conjunct_primitives[static_cast<std::size_t>(c)]) index = 3 * index + static_cast<std::size_t>(signs[j] + 1);
    std::int8_t& v = tables[at + index];
    if (v == kUnset) v = static_cast<std::int8_t>(problem.classify_node(conjunct_nodes[static_cast<std::size_t>(c)], signs));
    return static_cast<Problem::Membership>(v);
  };
  // The literals conjunct c implies on a box with these signs: bit t (t < 8) when its
  // t-th primitive is "inside" (sign -1) at every point where c holds, bit 8 + t when
  // "outside" -- read off the completions of the undecided signs (up to four of them)
  // that make c certainly satisfied, and memoised beside the membership table.
  std::vector<int>& completion = ws.completion;
  completion.resize(np);
  auto implied_literals = [&](int c, const int* signs) -> std::uint16_t {
    const std::uint32_t at = table_at[static_cast<std::size_t>(c)];
    if (at == UINT32_MAX) return 0;
    const std::span<const int> prims = conjunct_primitives[static_cast<std::size_t>(c)];
    std::size_t index = 0;
    for (int j : prims) index = 3 * index + static_cast<std::size_t>(signs[j] + 1);
    std::uint16_t& v = shapes.implied[at + index];
    if (v != ShapeTables::kNoLiterals) return v;
    int open[4], n_open = 0;
    for (std::size_t t = 0; t < prims.size(); ++t) {
      completion[static_cast<std::size_t>(prims[t])] = signs[prims[t]];
      if (signs[prims[t]] != 0) continue;
      if (n_open == 4) return v = 0;
      open[n_open++] = static_cast<int>(t);
    }
    unsigned inside_always = (1u << prims.size()) - 1, outside_always = inside_always;
    bool any = false;
    for (int mask = 0; mask < (1 << n_open); ++mask) {
      for (int q = 0; q < n_open; ++q)
        completion[static_cast<std::size_t>(prims[static_cast<std::size_t>(open[q])])] = (mask >> q) & 1 ? 1 : -1;
      if (classify(c, completion.data()) != Problem::Membership::Inside) continue;
      any = true;
      for (int q = 0; q < n_open; ++q) {
        if ((mask >> q) & 1) inside_always &= ~(1u << open[q]);
        else outside_always &= ~(1u << open[q]);
      }
    }
    unsigned open_bits = 0;
    for (int q = 0; q < n_open; ++q) open_bits |= 1u << open[q];
    return v = any ? static_cast<std::uint16_t>((inside_always & open_bits) | ((outside_always & open_bits) << 8)) : 0;
  };
  std::vector<char>& undecided = ws.undecided;  // scratch: the box's undecided conjuncts
  std::vector<char>& conjunct_mark = ws.conjunct_mark;
  undecided.assign(conjunct_nodes.size(), 0);
  conjunct_mark.assign(conjunct_nodes.size(), 0);
  // Torus surfaces have no KKT closed form (kkt_internal.hpp): boxes they cross become
  // leaves like the others, where interval Newton finds the torus active sets' KKT
  // points; a box with more sites and surfaces is split down to torus_leaf, and the ones
  // left, like leaves whose torus active sets stayed undecided, bound the optimum from
  // above.
  const bool has_torus = problem.has_torus();
  const double torus_leaf = options.torus_leaf * bb.s;
  double unresolved_ub = -INFINITY;
  // The best certainly feasible box centre (with a torus, or past a budget, it may be
  // the answer).
  struct CentrePoint {
    bool found = false;
    Vec3 x{};
    double lo = -INFINITY;  // a lower bound on the score at x
  } best_centre;

  // A lower bound on the optimum from feasible box centres (prunes, never answers).
  double point_bound = -INFINITY;
  // Active sets already enumerated, packed: 4 + 4 indices of 16 bits (the problem sizes
  // the solver sees are far below 65535; larger ones fall back to the tree set).
  PackedSet& tried_packed = ws.tried_packed;
  std::set<std::pair<std::vector<int>, std::vector<int>>> tried_wide;
  const bool packable = n < 0xFFFF && np < 0xFFFF;
  auto first_time = [&](const std::vector<int>& k, const std::vector<int>& m) {
    if (!packable) return tried_wide.insert({k, m}).second;
    std::uint64_t a = 0, b = 0;
    for (int i : k) a = (a << 16) | static_cast<std::uint64_t>(i + 1);
    for (int j : m) b = (b << 16) | static_cast<std::uint64_t>(j + 1);
    return tried_packed.insert(a, b);
  };
  std::vector<int>&K = ws.K, &M = ws.M;
  std::vector<int>&site_pool = ws.site_pool, &surface_pool = ws.surface_pool, &sign_pool = ws.sign_pool,
  &conjunct_pool = ws.conjunct_pool;
  // The sites' coordinates beside their indices in the site pool (for weighted planes:
  // unused zeros), so the per-box distance ranges run over contiguous arrays.
  std::vector<double>&site_x = ws.site_x, &site_y = ws.site_y, &site_z = ws.site_z;
  surface_pool.reserve(64 * np);
  // A binary heap of Entry; popped boxes' slots are reused.
  std::vector<Entry>& queue = ws.queue;
  std::vector<Box>& boxes = ws.boxes;
  std::vector<std::uint32_t>& free_slots = ws.free_slots;
  auto push = [&](const Box& b) {
    std::uint32_t slot;
    if (!free_slots.empty()) {
      slot = free_slots.back();
      free_slots.pop_back();
      boxes[slot] = b;
    } else {
      slot = static_cast<std::uint32_t>(boxes.size());
      boxes.push_back(b);
    }
    queue.push_back({b.ub, slot});
    std::push_heap(queue.begin(), queue.end());
  };
  {
    const double R = bb.s;
    Box root{{bb.v[0] - R, bb.v[1] - R, bb.v[2] - R}, {bb.v[0] + R, bb.v[1] + R, bb.v[2] + R}, INFINITY, 0,
             0, static_cast<std::uint32_t>(n), 0, static_cast<std::uint32_t>(np), 0,
             0, static_cast<std::uint32_t>(conjunct_nodes.size())};
    for (std::size_t c = 0; c < conjunct_nodes.size(); ++c) conjunct_pool.push_back(static_cast<int>(c));
    ws.reserve_sites(n);
    for (std::size_t i = 0; i < n; ++i) {
      site_pool[i] = static_cast<int>(i);
      const Vec3 p = planes ? Vec3{0, 0, 0} : problem.sites()[i];
      site_x[i] = p[0];
      site_y[i] = p[1];
      site_z[i] = p[2];
    }
    ws.site_used = n;
    for (std::size_t j = 0; j < np; ++j) surface_pool.push_back(static_cast<int>(j));
    ws.reserve_signs(np);
    std::fill_n(sign_pool.begin(), np, 0);
    ws.sign_used = np;
    push(root);
  }
  const double leaf_size = 1e-3 * bb.s;
  ws.site_scratch.resize(n);
  ws.pos_scratch.resize(n);
  ws.surface_scratch.resize(np);
  ws.signed_scratch.resize(np);
  ws.conjunct_scratch.resize(conjunct_nodes.size());
  std::vector<int>&live_nodes = ws.live_nodes, &at_centre = ws.at_centre;
  at_centre.resize(np);
  // Scratch: objective ranges over the current box, by position.
  std::vector<double>&range_lo = ws.range_lo, &range_hi = ws.range_hi;
  range_lo.resize(n);
  range_hi.resize(n);
  while (!queue.empty()) {
    std::pop_heap(queue.begin(), queue.end());
    Box box = boxes[queue.back().box];
    free_slots.push_back(queue.back().box);
    queue.pop_back();
    if (box.ub < std::max(e.incumbent(), point_bound)) continue;  // cannot beat what is known
    if (e.stats.boxes >= options.box_budget) {
      // Past the budget the boxes left only bound the optimum (SolverOptions::box_budget).
      ++e.stats.unresolved_boxes;
      unresolved_ub = std::max(unresolved_ub, box.ub);
      continue;
    }
    ++e.stats.boxes;
    {
      // A box's halves each meet a convex set the box is the bounding box of, so this
      // rarely empties a box; it shrinks the ones the set's surface crosses.
      bool empty = false;
      for (std::uint32_t c = 0; c < box.n_conjuncts && !empty; ++c) {
        const int j = conjunct_convex[static_cast<std::size_t>(conjunct_pool[box.conjuncts + c])];
        if (j < 0 || sign_pool[box.signs + static_cast<std::size_t>(j)] != 0) continue;
        const Primitive& q = problem.primitives()[static_cast<std::size_t>(j)];
        empty = q.kind == Primitive::Kind::Ball ? !contract_to_ball(box.lo, box.hi, q.v.data(), radius2_hi[static_cast<std::size_t>(j)])
                                                : !contract_to_halfspace(box.lo, box.hi, q.v.data(), q.s);
      }
      if (empty) continue;
    }
    if (!planes) {
      // Only points scoring at least the certain lower bound matter (below it is neither
      // the optimum nor a tie): the box sheds the slabs that one site's ball of that
      // radius covers. Near an optimum every box faces the active sites' balls: this
      // cuts the boxes of a solve by a quarter (refinement problems) to two fifths
      // (the bench's 60 sites).
      const double lb = std::max(e.incumbent(), point_bound);
      if (lb > 0 && !contract_to_outside_balls(box.lo, box.hi, site_x.data() + box.sites, site_y.data() + box.sites,
                                               site_z.data() + box.sites, box.n_sites, lb))
        continue;
    }
    // The score bound first: a box it prunes needs no surface signs.
    double ub = INFINITY;
    const std::uint32_t ns = box.n_sites;
    std::uint32_t q1 = 0, q2 = 0;  // sites: the positions of the two smallest bounds
    const int* box_sites = site_pool.data() + box.sites;
    if (planes) {
      for (std::uint32_t q = 0; q < ns; ++q) {
        objective_range(static_cast<std::size_t>(box_sites[q]), box.lo, box.hi, range_lo[q], range_hi[q]);
        ub = std::min(ub, range_hi[q]);
      }
    } else {
      // distance2_range over contiguous coordinates, branch-free (a > 0 implies b > 0).
      const double* X = site_x.data() + box.sites;
      const double* Y = site_y.data() + box.sites;
      const double* Z = site_z.data() + box.sites;
      for (std::uint32_t q = 0; q < ns; ++q) {
        const double ax = box.lo[0] - X[q], bx = box.hi[0] - X[q];
        const double ay = box.lo[1] - Y[q], by = box.hi[1] - Y[q];
        const double az = box.lo[2] - Z[q], bz = box.hi[2] - Z[q];
        const double ax2 = ax * ax, bx2 = bx * bx, ay2 = ay * ay, by2 = by * by, az2 = az * az, bz2 = bz * bz;
        const double mx = std::max(ax2, bx2) + std::max(ay2, by2) + std::max(az2, bz2);
        const double mn = ((ax > 0 ? ax2 : 0.0) + (bx < 0 ? bx2 : 0.0)) + ((ay > 0 ? ay2 : 0.0) + (by < 0 ? by2 : 0.0)) +
                          ((az > 0 ? az2 : 0.0) + (bz < 0 ? bz2 : 0.0));
        range_lo[q] = mn;  // rounded: the margins go onto ub and keep_limit
        range_hi[q] = mx;
      }
      // The two smallest single-site bounds, without branches (they mispredict).
      double h1 = INFINITY, h2 = INFINITY;
      for (std::uint32_t q = 0; q < ns; ++q) {
        const double h = range_hi[q];
        const bool below1 = h < h1, below2 = h < h2;
        const std::uint32_t q_old1 = q1;
        h2 = below1 ? h1 : (below2 ? h : h2);
        q2 = below1 ? q_old1 : (below2 ? q : q2);
        h1 = below1 ? h : h1;
        q1 = below1 ? q : q1;
      }
      ub = widen_up(h1);
    }
    // (Boxes the second-order bound will see skip it: that bound is tighter, and the two
    // cost as much as the second alone -- measured, 4% fewer instructions on refinement
    // problems, the same on the bench's.)
    const bool second_order = !planes && !has_torus && ns <= kBoundSites && box.depth >= kBoundDepth;
    if (!planes && ns >= 2 && ub >= std::max(e.incumbent(), point_bound) && !second_order) {
      // The nearer of the two sites with the smallest single-site bounds bounds F too,
      // and much more tightly where their cells meet (half the boxes, or fewer).
      const double p1[3] = {site_x[box.sites + q1], site_y[box.sites + q1], site_z[box.sites + q1]};
      const double p2[3] = {site_x[box.sites + q2], site_y[box.sites + q2], site_z[box.sites + q2]};
      ub = std::min(ub, nearer_of_two_bound(box.lo, box.hi, p1, p2, ub));
    }
    if (ub < std::max(e.incumbent(), point_bound)) continue;
    // Surfaces that still cross the box; the others get their certain sign (in a fresh
    // copy of the signs when any changed: the parent's are shared with the sibling).
    std::size_t n_still = 0, n_signed = 0;
    bool changed = false;
    for (std::uint32_t q = 0; q < box.n_surfaces; ++q) {
      const int j = surface_pool[box.surfaces + q];
      const int sg = primitive_sign(static_cast<std::size_t>(j), box.lo, box.hi);
      if (sg == 0) {
        ws.surface_scratch[n_still++] = j;
      } else {
        if (!changed) {
          changed = true;
          // (Grow, then copy by index: inserting a vector's own range into it is undefined.)
          const std::size_t from = box.signs;
          box.signs = static_cast<std::uint32_t>(ws.sign_used);
          ws.sign_used += np;
          ws.reserve_signs(ws.sign_used);
          std::copy_n(sign_pool.begin() + static_cast<std::ptrdiff_t>(from), np, sign_pool.begin() + static_cast<std::ptrdiff_t>(box.signs));
        }
        sign_pool[box.signs + static_cast<std::size_t>(j)] = sg;
        ws.signed_scratch[n_signed++] = j;
      }
    }
    std::span<int> still_surfaces(ws.surface_scratch.data(), n_still);
    const std::span<const int> newly_signed(ws.signed_scratch.data(), n_signed);
    // The undecided conjuncts, when a sign changed (else they stay the parent's): one
    // certainly violated excludes the box, the certainly satisfied ones drop out, and
    // the surfaces that count are those of the rest.
    if (changed) {
      // Only the conjuncts testing a primitive whose sign just became certain can have
      // changed from the parent's Unknown.
      for (int j : newly_signed)
        for (int c : primitive_conjuncts[static_cast<std::size_t>(j)]) conjunct_mark[static_cast<std::size_t>(c)] = 1;
      const int* signs = &sign_pool[box.signs];
      bool outside = false;
      std::size_t n_conj = 0;
      for (std::uint32_t q = 0; q < box.n_conjuncts && !outside; ++q) {
        const int c = conjunct_pool[box.conjuncts + q];
        if (!conjunct_mark[static_cast<std::size_t>(c)]) {
          ws.conjunct_scratch[n_conj++] = c;
          continue;
        }
        const Problem::Membership m = classify(c, signs);
        if (m == Problem::Membership::Outside) outside = true;
        else if (m == Problem::Membership::Unknown) ws.conjunct_scratch[n_conj++] = c;
      }
      for (int j : newly_signed)
        for (int c : primitive_conjuncts[static_cast<std::size_t>(j)]) conjunct_mark[static_cast<std::size_t>(c)] = 0;
      if (outside) continue;
      if (n_conj != box.n_conjuncts) {
        box.conjuncts = static_cast<std::uint32_t>(conjunct_pool.size());
        box.n_conjuncts = static_cast<std::uint32_t>(n_conj);
        conjunct_pool.insert(conjunct_pool.end(), ws.conjunct_scratch.begin(), ws.conjunct_scratch.begin() + static_cast<std::ptrdiff_t>(n_conj));
        // A surface counts if a conjunct testing it is still undecided (a primitive is
        // in one or two conjuncts, a conjunct has several primitives: mark conjuncts).
        for (std::uint32_t q = 0; q < box.n_conjuncts; ++q) undecided[static_cast<std::size_t>(conjunct_pool[box.conjuncts + q])] = 1;
        std::size_t kept = 0;
        for (int j : still_surfaces) {
          bool counts = false;
          for (int c : primitive_conjuncts[static_cast<std::size_t>(j)]) counts |= undecided[static_cast<std::size_t>(c)] != 0;
          if (counts) still_surfaces[kept++] = j;
        }
        still_surfaces = still_surfaces.first(kept);
        for (std::uint32_t q = 0; q < box.n_conjuncts; ++q) undecided[static_cast<std::size_t>(conjunct_pool[box.conjuncts + q])] = 0;
      }
    }
    int* const kept_site = ws.site_scratch.data();
    std::uint32_t* const still_pos = ws.pos_scratch.data();
    std::size_t kept_sites = 0;
    // A site whose distance exceeds ub everywhere in the box is nowhere nearest in it
    // (site ranges are rounded: the margin of widen_down moves onto the limit, 1 + 2 kRel
    // covering 1 / (1 - kRel); plane ranges are enclosures already).
    const double keep_limit = planes ? ub : (ub + kAbs) * (1 + 2 * kRel);
    for (std::uint32_t q = 0; q < ns; ++q) {
      kept_site[kept_sites] = box_sites[q];
      still_pos[kept_sites] = q;
      kept_sites += range_lo[q] <= keep_limit;
    }
    // A point of the box worth testing as a lower bound besides its centre.
    bool have_guess = false;
    double guess[3];
    // The literals the box's undecided conjuncts imply, and then the second-order bound
    // (it costs a small linear programme) -- not with a torus: those solves run to a box
    // budget, the bound changes which boxes it covers and so their approximate answers,
    // and it cost more there than it saved (57% fewer boxes, 4% more instructions: the
    // torus searches dominate). Shrinking to the literals does pay there: 8% fewer
    // instructions, and of 300 torus problems 13 more decided (5 optimal, 8 empty; 1
    // fewer), 21 answers better and 11 worse (2026-12-17).
    if (!planes && kept_sites <= kBoundSites && box.depth >= kBoundDepth) {
      std::vector<BoxLiteral>& literals = ws.literals;
      literals.clear();
      const int* signs = &sign_pool[box.signs];
      for (std::uint32_t q = 0; q < box.n_conjuncts; ++q) {
        const int c = conjunct_pool[box.conjuncts + q];
        const std::uint16_t bits = implied_literals(c, signs);
        if (bits == 0) continue;
        const std::span<const int> prims = conjunct_primitives[static_cast<std::size_t>(c)];
        for (std::size_t t = 0; t < prims.size(); ++t) {
          const bool inside = (bits >> t) & 1, outside = (bits >> (8 + t)) & 1;
          if (!inside && !outside) continue;
          const Primitive& pr = problem.primitives()[static_cast<std::size_t>(prims[t])];
          if (pr.kind == Primitive::Kind::Torus) continue;
          using Kind = BoxLiteral::Kind;
          const Kind kind = pr.kind == Primitive::Kind::Ball ? (inside ? Kind::InsideBall : Kind::OutsideBall)
                                                             : (inside ? Kind::BelowPlane : Kind::AbovePlane);
          literals.push_back({kind, {pr.v[0], pr.v[1], pr.v[2]}, pr.s});
        }
      }
      // Every feasible point of the box satisfies the literals: the box shrinks to them
      // first (a box the forbidden regions' spheres cross is often half outside the
      // ball its signs imply it is in).
      bool gone = false;
      for (std::size_t q = 0; q < literals.size() && !gone; ++q) gone = !contract_to_literal(box.lo, box.hi, literals[q]);
      if (gone) continue;
      if (!has_torus && kept_sites + literals.size() >= 2) {
        ws.bound_x.resize(kept_sites);
        ws.bound_y.resize(kept_sites);
        ws.bound_z.resize(kept_sites);
        for (std::size_t i = 0; i < kept_sites; ++i) {
          const std::size_t at = box.sites + still_pos[i];
          ws.bound_x[i] = site_x[at];
          ws.bound_y[i] = site_y[at];
          ws.bound_z[i] = site_z[at];
        }
        const BoxBound second = ws.bounder.bound(box.lo, box.hi, ws.bound_x.data(), ws.bound_y.data(), ws.bound_z.data(),
                                                 kept_sites, literals);
        if (second.empty || second.ub < std::max(e.incumbent(), point_bound)) continue;
        have_guess = true;
        std::copy_n(second.x, 3, guess);
        pull_inside_literals(guess, literals, box.lo, box.hi);
        if (second.ub < ub) {
          // A tighter bound sheds more sites.
          ub = second.ub;
          const double limit = (ub + kAbs) * (1 + 2 * kRel);
          std::size_t k = 0;
          for (std::size_t i = 0; i < kept_sites; ++i) {
            kept_site[k] = kept_site[i];
            still_pos[k] = still_pos[i];
            k += range_lo[still_pos[i]] <= limit;
          }
          kept_sites = k;
          // No site within the bound anywhere in the box: it holds no feasible point.
          if (kept_sites == 0) continue;
        }
      }
    }
    const std::span<const int> still_sites(kept_site, kept_sites);
    // The centre, and the second-order bound's guess, if certainly feasible, bound the
    // optimum from below (and with it how far boxes shrink: seeded with the optimum, a
    // solve examines two fifths fewer boxes). The score first: the feasibility test is
    // worth its cost only for a point that raises the bound. (The box's sites suffice:
    // any other is farther from the box than ub >= F at its feasible points.)
    auto try_point = [&](const double* c) {
      double value = INFINITY;
      if (planes) {
        for (int i : still_sites) {
          double mn, mx;
          objective_range(static_cast<std::size_t>(i), c, c, mn, mx);
          value = std::min(value, mn);
        }
      } else {
        const double* X = site_x.data() + box.sites;
        const double* Y = site_y.data() + box.sites;
        const double* Z = site_z.data() + box.sites;
        double d2 = INFINITY;
        for (std::uint32_t q = 0; q < ns; ++q) {
          const double a = c[0] - X[q], b = c[1] - Y[q], d = c[2] - Z[q];
          d2 = std::min(d2, a * a + b * b + d * d);
        }
        value = std::max(0.0, widen_down(d2));
      }
      // (A point no better than the incumbent raises no bound; with a torus the best
      // centre may become the answer, so it is tracked anyway.)
      bool certain = value > point_bound && (has_torus || value > e.incumbent());
      if (certain && !still_surfaces.empty()) {
        std::copy_n(sign_pool.begin() + static_cast<std::ptrdiff_t>(box.signs), np, at_centre.begin());
        for (int j : still_surfaces) {
          at_centre[static_cast<std::size_t>(j)] = primitive_sign(static_cast<std::size_t>(j), c, c);
          certain &= at_centre[static_cast<std::size_t>(j)] != 0;
        }
      }
      const int* centre_signs = still_surfaces.empty() ? &sign_pool[box.signs] : at_centre.data();
      for (std::uint32_t q = 0; q < box.n_conjuncts && certain; ++q)
        certain = classify(conjunct_pool[box.conjuncts + q], centre_signs) == Problem::Membership::Inside;
      if (certain) {
        point_bound = value;
        e.raise_floor(point_bound);
        best_centre = {true, {c[0], c[1], c[2]}, value};
      }
    };
    {
      const double c[3] = {0.5 * (box.lo[0] + box.hi[0]), 0.5 * (box.lo[1] + box.hi[1]), 0.5 * (box.lo[2] + box.hi[2])};
      try_point(c);
      if (have_guess) try_point(guess);
    }
    const double size = std::max({box.hi[0] - box.lo[0], box.hi[1] - box.lo[1], box.hi[2] - box.lo[2]});
    bool torus_crossing = false;
    if (has_torus)
      for (int j : still_surfaces) torus_crossing |= in.torus[static_cast<std::size_t>(j)];
    // A box no surface crosses holds only interior points of the region, where the
    // optimum needs four active functions (below): its combinations are the 4-subsets of
    // its sites, few enough to enumerate at once for up to kInteriorLeafSites sites.
    // Otherwise a leaf holds at most four functions and surfaces in all, the size of a
    // generic active set: a box around an optimum where three surfaces meet becomes a
    // leaf as soon as it has shed the other sites (measured: fewer instructions than
    // leaves of up to 3 + 3, on bench and refinement problems alike).
    const std::size_t ks = still_sites.size(), ms = still_surfaces.size();
    const bool small_sets = (ks <= 3 && ms <= 3 && ks + ms <= 4) || (ms == 0 && ks <= kInteriorLeafSites);
    const bool torus_leaf_reached = size < torus_leaf || box.depth >= 80 || e.stats.boxes + e.stats.torus_search_boxes >= options.torus_box_budget;
    // A torus search costs hundreds of boxes of its own: boxes the torus crosses become
    // leaves only once they are small, after the cheap bounds have pruned the rest.
    const bool torus_searchable = small_sets && size < kTorusSearchScale * bb.s;
    if (torus_crossing && !torus_searchable && !torus_leaf_reached) {
      // fall through to the split
    } else if (torus_crossing && !small_sets) {
      // Left unresolved: whatever optimum it holds, on the torus or not, is at most ub.
      ++e.stats.unresolved_boxes;
      unresolved_ub = std::max(unresolved_ub, ub);
      continue;
    } else if (small_sets || size < leaf_size || box.depth >= 40 || torus_crossing) {
      // Every combination of the local functions and surfaces, once per solve -- except
      // those with a torus surface, whose solutions are searched in this leaf only.
      e.take_torus_unresolved();
      live_nodes.clear();
      for (std::uint32_t q = 0; q < box.n_conjuncts; ++q)
        live_nodes.push_back(conjunct_nodes[static_cast<std::size_t>(conjunct_pool[box.conjuncts + q])]);
      std::vector<int>&leaf_sites = ws.leaf_sites, &leaf_surfaces = ws.leaf_surfaces;
      leaf_sites.assign(still_sites.begin(), still_sites.end());
      leaf_surfaces.assign(still_surfaces.begin(), still_surfaces.end());
      const Enumerator::LocalBox local{{box.lo[0], box.lo[1], box.lo[2]}, {box.hi[0], box.hi[1], box.hi[2]},
                                       &leaf_sites, &leaf_surfaces, &sign_pool[box.signs], &live_nodes};
      e.set_local(&local);
      bool over_budget = false;
      for_each_subset(leaf_sites, 4, K, [&](const std::vector<int>& k) {
        if (k.empty()) return;
        for_each_subset(leaf_surfaces, 4 - k.size(), M, [&](const std::vector<int>& m) {
          // No surface and fewer than four functions: the stationary points there are
          // not local maxima in space (a direction off the functions' span raises all of
          // them, or their maxima form a line or plane, which is skipped as degenerate),
          // so they cannot be the optimum. The brute-force oracle still tries them.
          if (m.empty() && k.size() < 4) return;
          if (e.stats.escalated >= options.exact_budget) {
            over_budget = true;
            return;
          }
          bool on_torus = false;
          for (int j : m) on_torus |= in.torus[static_cast<std::size_t>(j)] != 0;
          if (on_torus || first_time(k, m)) e.consider(k, m);
        });
      });
      e.set_local(nullptr);
      if (over_budget) {
        // Combinations left out: whatever optimum they hold here is at most ub.
        e.take_torus_unresolved();
        ++e.stats.unresolved_boxes;
        unresolved_ub = std::max(unresolved_ub, ub);
        continue;
      }
      if (!e.take_torus_unresolved()) continue;
      if (torus_leaf_reached) {
        // Whatever optimum the undecided torus active sets hold here is at most ub.
        ++e.stats.unresolved_boxes;
        unresolved_ub = std::max(unresolved_ub, ub);
        continue;
      }
      // A torus active set undecided here (a nearly singular solution): split, and its
      // children search again at their own scale.
    }
    // Split along the longest axis; the children inherit what can still matter.
    std::size_t axis = 0;
    for (std::size_t k = 1; k < 3; ++k)
      if (box.hi[k] - box.lo[k] > box.hi[axis] - box.lo[axis]) axis = k;
    const double mid = 0.5 * (box.lo[axis] + box.hi[axis]);
    if (still_sites.size() != box.n_sites) {
      // The kept sites' indices and coordinates, copied from the box's own arrays.
      const std::size_t from = box.sites, to = ws.site_used, k = still_sites.size();
      ws.site_used += k;
      ws.reserve_sites(ws.site_used);
      for (std::size_t i = 0; i < k; ++i) {
        const std::size_t src = from + still_pos[i];
        site_pool[to + i] = site_pool[src];
        site_x[to + i] = site_x[src];
        site_y[to + i] = site_y[src];
        site_z[to + i] = site_z[src];
      }
      box.sites = static_cast<std::uint32_t>(to);
      box.n_sites = static_cast<std::uint32_t>(k);
    }
    if (still_surfaces.size() != box.n_surfaces) {
      box.surfaces = static_cast<std::uint32_t>(surface_pool.size());
      box.n_surfaces = static_cast<std::uint32_t>(still_surfaces.size());
      surface_pool.insert(surface_pool.end(), still_surfaces.begin(), still_surfaces.end());
    }
    box.ub = ub;
    ++box.depth;
    Box upper = box;
    box.hi[axis] = mid;
    upper.lo[axis] = mid;
    push(box);
    push(upper);
  }
  ws.trim();
  SolverResult r = e.finish();
  if (unresolved_ub > -INFINITY) {
    // The optimum may sit on a torus surface inside an unresolved box: the enclosure
    // widens to cover those boxes, and the best feasible point known answers.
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
