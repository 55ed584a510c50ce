#pragma once
// A Steiner-placement problem as the solver sees it — points, balls, halfspaces and a
// Boolean formula over them, never a mesh (DESIGN.md section 4):
//
//     maximise  F(x) = min_i |x - p_i|   subject to  x in closure(S),
//
// or, for angle maximisation (the paper's Appendix B), F(x) = min_i w_i |n_i.x - d_i|
// over weighted planes instead of sites (one kind of objective per problem),
//
// where S is given by a formula over primitives g_j(x) <= 0 (inside a ball:
// |x - c|² - r² <= 0; inside a halfspace: n.x - d <= 0; inside a spindle torus, a
// quartic), combined with and / or / not.
// The snow globe, the picking region and "outside each forbidden region"
// ((B+ xor B-) and slab) are all such formulas. Coordinates are doubles, hence exact
// rationals; every decision the solver makes about them is exact.

#include <algorithm>
#include <array>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string>
#include <vector>

namespace snowglobe::solver {

using Vec3 = std::array<double, 3>;

struct Primitive {
  enum class Kind : std::uint8_t { Ball, Halfspace, Torus };
  Kind kind;
  Vec3 v;    // ball: centre; halfspace: normal; torus: axis end a
  double s;  // ball: radius; halfspace: offset d in n.x <= d; torus: generating radius r
  Vec3 w{};  // torus: axis end b
};

// The children of a formula node: up to three inline (a forbidden region's nodes have
// at most three), more on the heap. Read-only once built.
class NodeList {
 public:
  NodeList() = default;
  NodeList(std::initializer_list<int> nodes) { assign(nodes.begin(), nodes.end()); }
  NodeList(const std::vector<int>& nodes) { assign(nodes.data(), nodes.data() + nodes.size()); }
  NodeList(const NodeList&) = default;
  NodeList& operator=(const NodeList&) = default;
  // A moved-from list is empty (its heap part went with the move).
  NodeList(NodeList&& o) noexcept : size_(o.size_), heap_(std::move(o.heap_)) {
    std::copy(o.inline_, o.inline_ + kInline, inline_);
    o.size_ = 0;
  }
  NodeList& operator=(NodeList&& o) noexcept {
    std::copy(o.inline_, o.inline_ + kInline, inline_);
    size_ = o.size_;
    heap_ = std::move(o.heap_);
    o.size_ = 0;
    return *this;
  }
  const int* begin() const noexcept { return size_ <= kInline ? inline_ : heap_.data(); }
  const int* end() const noexcept { return begin() + size_; }
  std::size_t size() const noexcept { return size_; }
  bool empty() const noexcept { return size_ == 0; }
  int operator[](std::size_t i) const noexcept { return begin()[i]; }

 private:
  static constexpr std::size_t kInline = 3;
  void assign(const int* from, const int* to) {
    size_ = static_cast<std::size_t>(to - from);
    if (size_ <= kInline) std::copy(from, to, inline_);
    else heap_.assign(from, to);
  }
  int inline_[kInline] = {};
  std::size_t size_ = 0;
  std::vector<int> heap_;
};

// A node of the constraint formula. Leaves test one primitive.
struct Formula {
  enum class Op : std::uint8_t { Inside, Outside, And, Or, Not };
  Op op;
  int primitive = -1;  // leaves
  NodeList children;   // indices of nodes (And, Or: any number; Not: one)
};

class Problem {
 public:
  // Distance functions.
  int add_site(const Vec3& p);
  // Weighted plane distances w |n.x - d| (w > 0; n need not be unit).
  int add_weighted_plane(const Vec3& n, double d, double w);
  // Primitives (their boundary surfaces are what constraints can make active). Each
  // call adds one, even an exact copy of an earlier one: reuse the index instead -- a
  // repeated surface changes no answer, but every candidate on it becomes a tie that
  // only rational arithmetic decides (refinement's placement problems avoid them).
  int add_ball(const Vec3& centre, double radius);
  int add_halfspace(const Vec3& normal, double offset);
  // The solid spindle torus of the segment ab (DESIGN.md section 3, the no-snow-globe
  // case): the union of all balls of radius r whose spheres pass through a and b — the
  // points from which ab subtends an angle above asin(|ab| / 2r), so the triangle
  // (a, b, x) has circumradius below r. With m the midpoint, w = b - a, d = x - m,
  // E = |d|² - |w|²/4 and s² = r² - |w|²/4, inside means E < 2 s dist(x, axis), i.e.
  // E < 0 or |w|² E² - 4 s² (|w|² |d|² - (d.w)²) < 0. Requires a != b and r > |ab| / 2
  // (exactly); throws std::invalid_argument otherwise. The KKT systems with the torus
  // active have no closed form: interval Newton encloses their solutions, and boxes
  // where it cannot decide bound the optimum (SolverResult::approximate). The pruned
  // enumerator hands torus problems to branch and bound.
  int add_spindle_torus(const Vec3& a, const Vec3& b, double radius);
  bool has_torus() const noexcept;
  // Formula nodes; set_feasible_region names the root (default: no constraint). Each
  // names primitives and earlier nodes only (so a formula is acyclic), and nests at most
  // kMaxFormulaDepth deep: its evaluation recurses that deep. Throws
  // std::invalid_argument otherwise. O(children).
  static constexpr int kMaxFormulaDepth = 1000;
  int inside(int primitive);
  int outside(int primitive);
  int all_of(const std::vector<int>& nodes);
  int any_of(const std::vector<int>& nodes);
  int all_of(std::initializer_list<int> nodes);
  int any_of(std::initializer_list<int> nodes);
  int negation(int node);
  // (B1 xor B2) and slab |n.x - d| < w: the forbidden region of DESIGN.md section 3.
  int forbidden_region(const Vec3& c1, double r1, const Vec3& c2, double r2, const Vec3& n, double d,
                       double half_width);
  void set_feasible_region(int root);  // -1: no constraint
  // Room for this many sites, primitives and formula nodes (a caller building many
  // problems saves the vectors' regrowth; a forbidden region is 4 primitives, 10 nodes).
  void reserve(std::size_t sites, std::size_t primitives, std::size_t nodes) {
    sites_.reserve(sites);
    primitives_.reserve(primitives);
    nodes_.reserve(nodes);
    depth_.reserve(nodes);
  }

  // Delaunay simplices among the sites (edges, triangles, tets as site indices), which
  // the caller usually has (its mesh). The pruned enumerator uses them: a set of sites
  // can be the active distances only where its Voronoi face exists. Precondition: the
  // simplices given cover every Delaunay tet of the sites (faces are implied);
  // an incomplete list makes the pruned answer unreliable.
  void add_delaunay_simplex(std::vector<int> sites) { simplices_.push_back(std::move(sites)); }
  const std::vector<std::vector<int>>& delaunay_simplices() const noexcept { return simplices_; }

  // The same problem with every length multiplied by 2^k: sites, ball centres and radii,
  // halfspace and plane offsets, torus ends and radius (normals stay), and every plane
  // weight by 2^kw, so F scales by 2^(k + kw). Nothing when that is not exact (a value
  // would overflow, or lose bits as a subnormal). O(size of the problem).
  std::optional<Problem> scaled(int k, int kw = 0) const;

  const std::vector<Vec3>& sites() const noexcept { return sites_; }
  struct WeightedPlane {
    Vec3 n;
    double d, w;
  };
  const std::vector<WeightedPlane>& weighted_planes() const noexcept { return planes_; }
  const std::vector<Primitive>& primitives() const noexcept { return primitives_; }
  const std::vector<Formula>& nodes() const noexcept { return nodes_; }
  int root() const noexcept { return root_; }

  // Evaluates the formula given each primitive's side: -1 inside, +1 outside, 0 on the
  // boundary. A boundary primitive may be taken on either side (the closure of S):
  // true when some choice of sides for the zero entries satisfies the formula.
  bool contains(const std::vector<int>& primitive_signs) const;
  // The same with the signs asked on demand: sign(j) returns primitive j's side (-1, 0
  // or +1, 0 again meaning either side). The formula is evaluated with short circuits,
  // so only the primitives it needs are asked -- a point outside a forbidden region's
  // slab never asks for the region's two spheres. sign may be called more than once for
  // a primitive (once per choice of sides for the zeros met); memoize it if it is costly.
  // Beyond 8 zeros met, every sign is asked and contains() decides.
  template <class Sign>
  bool holds(Sign&& sign) const;
  // Whether every one of the given nodes holds for some choice of sides of the
  // primitives listed in boundary (their entries of signs are overwritten; the others
  // must be nonzero for the primitives the nodes test). 2^|boundary| evaluations.
  bool all_hold(const std::vector<int>& nodes, std::vector<int>& signs, const std::vector<int>& boundary) const;

  // Three-valued evaluation for a region of space (a box) given each primitive's sign
  // there (0: unknown, its surface may cross): certainly inside S, certainly outside,
  // or unknown. Conservative: Unknown when the signs cannot decide.
  enum class Membership { Outside, Inside, Unknown };
  Membership classify(const std::vector<int>& primitive_signs) const;
  // The same on a plain array of primitives().size() signs, and for one node's subformula.
  Membership classify(const int* primitive_signs) const;
  Membership classify_node(int node, const int* primitive_signs) const { return eval3(node, primitive_signs); }

  // The exact side of primitive j at a point: -1 inside, 0 on its surface, +1 outside.
  // Rational arithmetic: for tests and for checking answers, not for inner loops.
  int primitive_sign(int j, const Vec3& x) const;
  // Whether x lies in closure(S), exactly.
  bool contains_point(const Vec3& x) const;

 private:
  bool eval(int node, const std::vector<int>& signs) const;
  template <class Side>
  bool eval_with(int node, Side& side) const;
  Membership eval3(int node, const int* signs) const;
  std::vector<Vec3> sites_;
  std::vector<WeightedPlane> planes_;
  std::vector<Primitive> primitives_;
  std::vector<Formula> nodes_;
  std::vector<int> depth_;  // per node: 1 for a leaf
  int add_node(Formula f);  // checks f's references and depth (kMaxFormulaDepth)
  std::vector<std::vector<int>> simplices_;
  int root_ = -1;
};

template <class Side>
bool Problem::eval_with(int node, Side& side) const {
  const Formula& f = nodes_[static_cast<std::size_t>(node)];
  switch (f.op) {
    case Formula::Op::Inside: return side(f.primitive) < 0;
    case Formula::Op::Outside: return side(f.primitive) > 0;
    case Formula::Op::Not: return !eval_with(f.children[0], side);
    case Formula::Op::And:
      for (int c : f.children)
        if (!eval_with(c, side)) return false;
      return true;
    case Formula::Op::Or:
      for (int c : f.children)
        if (eval_with(c, side)) return true;
      return false;
  }
  return false;
}

template <class Sign>
bool Problem::holds(Sign&& sign) const {
  if (root_ < 0) return true;
  // Zeros get sides from the bits of choice, in the order they are met. When an
  // evaluation meets a new zero, the enumeration restarts over the larger set; the last
  // round meets no new one, so it has tried every combination of sides of every zero
  // that can matter (the others leave the evaluation unchanged).
  int zeros[8];
  unsigned nz = 0, choice = 0;
  bool overflow = false;
  auto side = [&](int j) {
    const int s = sign(j);
    if (s != 0) return s;
    unsigned k = 0;
    while (k < nz && zeros[k] != j) ++k;
    if (k == nz) {
      if (nz == 8) {
        overflow = true;
        return -1;
      }
      zeros[nz++] = j;
    }
    return (choice >> k) & 1u ? 1 : -1;
  };
  for (;;) {
    const unsigned before = nz;
    const bool value = eval_with(root_, side);
    if (overflow) {
      std::vector<int> all(primitives_.size());
      for (std::size_t j = 0; j < all.size(); ++j) all[j] = sign(static_cast<int>(j));
      return contains(all);
    }
    if (value) return true;
    if (nz != before) choice = 0;
    else if (++choice >= (1u << nz)) return false;
  }
}

}  // namespace snowglobe::solver
