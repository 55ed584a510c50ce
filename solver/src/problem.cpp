#include <snowglobe/solver/problem.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <snowglobe/predicates/expansion.hpp>
#include <snowglobe/predicates/range.hpp>
#include <snowglobe/solver/number.hpp>

namespace snowglobe::solver {

namespace {

namespace ex = predicates::expansion;

// The sign of a ball's or halfspace's g at a double point through floating-point
// expansions -- exact, with no allocation, when every input lies in the predicates'
// admissible range (predicates/range.hpp: no product here underflows or overflows);
// -2 otherwise (the caller evaluates in rationals). g has degree 2, so a ball's value
// is at most 3 squares of 2-component differences plus r²: 26 components.
int expansion_sign(const Primitive& p, const Vec3& x) {
  for (int k = 0; k < 3; ++k)
    if (!predicates::is_admissible(x[k]) || !predicates::is_admissible(p.v[k])) return -2;
  if (!predicates::is_admissible(p.s)) return -2;
  double acc[32], tmp[32], term[8];
  int n = 0;
  if (p.kind == Primitive::Kind::Halfspace) {  // n.x - d
    acc[0] = -p.s;
    n = p.s != 0 ? 1 : 0;
    for (int k = 0; k < 3; ++k) {
      double hi, lo;
      ex::two_product(p.v[k], x[k], hi, lo);
      const double t[2] = {lo, hi};
      const int tl = hi == 0 ? 0 : (lo == 0 ? 1 : 2);  // expansions carry no zero components
      const int m = ex::sum(n, acc, tl, lo == 0 ? t + 1 : t, tmp);
      std::copy(tmp, tmp + m, acc);
      n = m;
    }
    return predicates::to_int(ex::sign(n, acc));
  }
  double hi, lo;  // |x - c|² - r²
  ex::two_product(p.s, p.s, hi, lo);
  if (lo != 0) acc[n++] = -lo;
  if (hi != 0) acc[n++] = -hi;
  for (int k = 0; k < 3; ++k) {
    double d, e;
    ex::two_diff(x[k], p.v[k], d, e);
    if (d == 0) continue;
    const double de[2] = {e, d};
    const int len = e == 0 ? 1 : 2;
    const double* dd = e == 0 ? de + 1 : de;
    const int a = ex::scale(len, dd, d, term), b = e == 0 ? 0 : ex::scale(len, dd, e, term + a);
    double sq[8];
    const int m = ex::sum(a, term, b, term + a, sq);
    const int r = ex::sum(n, acc, m, sq, tmp);
    std::copy(tmp, tmp + r, acc);
    n = r;
  }
  return predicates::to_int(ex::sign(n, acc));
}

}  // namespace

int Problem::add_site(const Vec3& p) {
  sites_.push_back(p);
  return static_cast<int>(sites_.size()) - 1;
}
int Problem::add_weighted_plane(const Vec3& n, double d, double w) {
  if (n[0] == 0 && n[1] == 0 && n[2] == 0) throw std::invalid_argument("weighted plane normal is zero");
  if (!(w > 0)) throw std::invalid_argument("weighted plane weight must be positive");
  planes_.push_back({n, d, w});
  return static_cast<int>(planes_.size()) - 1;
}
std::optional<Problem> Problem::scaled(int k, int kw) const {
  bool exact = true;
  auto scale_by = [&](double x, int by) {
    const double y = std::ldexp(x, by);
    if (!std::isfinite(y) || std::ldexp(y, -by) != x) exact = false;
    return y;
  };
  auto scale = [&](double x) { return scale_by(x, k); };
  auto scale3 = [&](const Vec3& v) { return Vec3{scale(v[0]), scale(v[1]), scale(v[2])}; };
  Problem out = *this;
  for (Vec3& p : out.sites_) p = scale3(p);
  for (WeightedPlane& w : out.planes_) {
    w.d = scale(w.d);
    w.w = scale_by(w.w, kw);
  }
  for (Primitive& q : out.primitives_) {
    switch (q.kind) {
      case Primitive::Kind::Ball: q.v = scale3(q.v); break;
      case Primitive::Kind::Halfspace: break;  // the normal stays
      case Primitive::Kind::Torus:
        q.v = scale3(q.v);
        q.w = scale3(q.w);
        break;
    }
    q.s = scale(q.s);
  }
  if (!exact) return std::nullopt;
  return out;
}

int Problem::add_ball(const Vec3& centre, double radius) {
  if (!(radius > 0)) throw std::invalid_argument("ball radius must be positive");
  primitives_.push_back({Primitive::Kind::Ball, centre, radius});
  return static_cast<int>(primitives_.size()) - 1;
}
int Problem::add_halfspace(const Vec3& normal, double offset) {
  if (normal[0] == 0 && normal[1] == 0 && normal[2] == 0) throw std::invalid_argument("halfspace normal is zero");
  primitives_.push_back({Primitive::Kind::Halfspace, normal, offset});
  return static_cast<int>(primitives_.size()) - 1;
}
int Problem::add_spindle_torus(const Vec3& a, const Vec3& b, double radius) {
  if (a == b) throw std::invalid_argument("spindle torus: the axis ends coincide");
  const char* const too_small = "spindle torus: the generating radius must exceed half the axis length";
  if (!(std::isfinite(radius) && radius > 0)) throw std::invalid_argument(too_small);
  // 4 r² > |b - a|² in doubles when the margin covers the rounding (each side within a
  // few ulps, relative, plus an absolute term for underflow); exactly otherwise.
  double ww_d = 0;
  for (int k = 0; k < 3; ++k) ww_d += (b[k] - a[k]) * (b[k] - a[k]);
  if (!(4 * radius * radius * (1 - 1e-14) > ww_d * (1 + 1e-14) + 1e-290)) {
    Rational ww = 0;
    for (int k = 0; k < 3; ++k) {
      const Rational d = to_rational(b[k]) - to_rational(a[k]);
      ww += d * d;
    }
    if (4 * to_rational(radius) * to_rational(radius) <= ww) throw std::invalid_argument(too_small);
  }
  primitives_.push_back({Primitive::Kind::Torus, a, radius, b});
  return static_cast<int>(primitives_.size()) - 1;
}
bool Problem::has_torus() const noexcept {
  for (const Primitive& p : primitives_)
    if (p.kind == Primitive::Kind::Torus) return true;
  return false;
}

int Problem::primitive_sign(int j, const Vec3& x) const {
  const Primitive& p = primitives_.at(static_cast<std::size_t>(j));
  if (p.kind != Primitive::Kind::Torus)
    if (const int e = expansion_sign(p, x); e != -2) return e;
  const Rational X[3] = {to_rational(x[0]), to_rational(x[1]), to_rational(x[2])};
  auto sgn = [](const Rational& v) { return v.sign() < 0 ? -1 : (v.sign() > 0 ? 1 : 0); };
  if (p.kind == Primitive::Kind::Halfspace) {
    Rational g = -to_rational(p.s);
    for (int k = 0; k < 3; ++k) g += to_rational(p.v[k]) * X[k];
    return sgn(g);
  }
  if (p.kind == Primitive::Kind::Ball) {
    Rational g = -to_rational(p.s) * to_rational(p.s);
    for (int k = 0; k < 3; ++k) {
      const Rational d = X[k] - to_rational(p.v[k]);
      g += d * d;
    }
    return sgn(g);
  }
  Rational ww = 0, dd = 0, dw = 0;
  for (int k = 0; k < 3; ++k) {
    const Rational a = to_rational(p.v[k]), b = to_rational(p.w[k]);
    const Rational w = b - a, d = X[k] - (a + b) / 2;
    ww += w * w, dd += d * d, dw += d * w;
  }
  const Rational E = dd - ww / 4, s2 = to_rational(p.s) * to_rational(p.s) - ww / 4;
  if (E < 0) return -1;
  return sgn(ww * E * E - 4 * s2 * (ww * dd - dw * dw));
}

bool Problem::contains_point(const Vec3& x) const {
  std::vector<int> signs(primitives_.size());
  for (std::size_t j = 0; j < primitives_.size(); ++j) signs[j] = primitive_sign(static_cast<int>(j), x);
  return contains(signs);
}

int Problem::add_node(Formula f) {
  int depth = 1;
  if (f.op == Formula::Op::Inside || f.op == Formula::Op::Outside) {
    if (f.primitive < 0 || static_cast<std::size_t>(f.primitive) >= primitives_.size())
      throw std::invalid_argument("formula: primitive " + std::to_string(f.primitive) + " does not exist");
  } else {
    if (f.op == Formula::Op::Not && f.children.size() != 1) throw std::invalid_argument("formula: not takes one node");
    for (int c : f.children) {
      if (c < 0 || static_cast<std::size_t>(c) >= nodes_.size())
        throw std::invalid_argument("formula: node " + std::to_string(c) + " does not exist yet");
      depth = std::max(depth, depth_[static_cast<std::size_t>(c)] + 1);
    }
  }
  if (depth > kMaxFormulaDepth)
    throw std::invalid_argument("formula: nested deeper than " + std::to_string(kMaxFormulaDepth) + " levels");
  nodes_.push_back(std::move(f));
  depth_.push_back(depth);
  return static_cast<int>(nodes_.size()) - 1;
}
int Problem::inside(int primitive) { return add_node({Formula::Op::Inside, primitive, {}}); }
int Problem::outside(int primitive) { return add_node({Formula::Op::Outside, primitive, {}}); }
int Problem::all_of(const std::vector<int>& nodes) { return add_node({Formula::Op::And, -1, NodeList(nodes)}); }
int Problem::any_of(const std::vector<int>& nodes) { return add_node({Formula::Op::Or, -1, NodeList(nodes)}); }
int Problem::all_of(std::initializer_list<int> nodes) { return add_node({Formula::Op::And, -1, NodeList(nodes)}); }
int Problem::any_of(std::initializer_list<int> nodes) { return add_node({Formula::Op::Or, -1, NodeList(nodes)}); }
int Problem::negation(int node) { return add_node({Formula::Op::Not, -1, {node}}); }
void Problem::set_feasible_region(int root) {
  if (root < -1 || root >= static_cast<int>(nodes_.size()))
    throw std::invalid_argument("set_feasible_region: node " + std::to_string(root) + " does not exist");
  root_ = root;
}

int Problem::forbidden_region(const Vec3& c1, double r1, const Vec3& c2, double r2, const Vec3& n, double d,
                              double half_width) {
  const int b1 = add_ball(c1, r1), b2 = add_ball(c2, r2);
  const int lo = add_halfspace({-n[0], -n[1], -n[2]}, half_width - d);  // n.x >= d - w
  const int hi = add_halfspace(n, d + half_width);                      // n.x <= d + w
  const int x_or = any_of({all_of({inside(b1), outside(b2)}), all_of({outside(b1), inside(b2)})});
  // The slab first: most points are outside it, and a lazy evaluation
  // (Problem::holds) then never needs the two spheres.
  return all_of({inside(lo), inside(hi), x_or});
}

bool Problem::eval(int node, const std::vector<int>& signs) const {
  auto side = [&](int j) { return signs[static_cast<std::size_t>(j)]; };
  return eval_with(node, side);
}

bool Problem::contains(const std::vector<int>& primitive_signs) const {
  if (root_ < 0) return true;
  int zeros[32];
  std::size_t nz = 0;
  for (std::size_t i = 0; i < primitive_signs.size() && nz < 32; ++i)
    if (primitive_signs[i] == 0) zeros[nz++] = static_cast<int>(i);
  if (nz == 0) return eval(root_, primitive_signs);
  // Try each side of every boundary primitive (active surfaces: at most a few).
  std::vector<int> signs = primitive_signs;
  for (std::uint32_t choice = 0; choice < (1u << nz); ++choice) {
    for (std::size_t k = 0; k < nz; ++k) signs[static_cast<std::size_t>(zeros[k])] = (choice >> k) & 1u ? 1 : -1;
    if (eval(root_, signs)) return true;
  }
  return false;
}

bool Problem::all_hold(const std::vector<int>& nodes, std::vector<int>& signs, const std::vector<int>& boundary) const {
  for (std::uint32_t choice = 0; choice < (1u << boundary.size()); ++choice) {
    for (std::size_t k = 0; k < boundary.size(); ++k) signs[static_cast<std::size_t>(boundary[k])] = (choice >> k) & 1u ? 1 : -1;
    bool all = true;
    for (int node : nodes)
      if (!eval(node, signs)) {
        all = false;
        break;
      }
    if (all) return true;
  }
  return false;
}

Problem::Membership Problem::eval3(int node, const int* signs) const {
  using M = Membership;
  const Formula& f = nodes_[static_cast<std::size_t>(node)];
  switch (f.op) {
    case Formula::Op::Inside:
    case Formula::Op::Outside: {
      const int s = signs[static_cast<std::size_t>(f.primitive)];
      if (s == 0) return M::Unknown;
      return (s < 0) == (f.op == Formula::Op::Inside) ? M::Inside : M::Outside;
    }
    case Formula::Op::Not: {
      const M t = eval3(f.children[0], signs);
      return t == M::Unknown ? t : (t == M::Inside ? M::Outside : M::Inside);
    }
    case Formula::Op::And:
    case Formula::Op::Or: {
      // And: one Outside decides; Or: one Inside decides.
      const M decisive = f.op == Formula::Op::And ? M::Outside : M::Inside;
      M r = f.op == Formula::Op::And ? M::Inside : M::Outside;
      for (int c : f.children) {
        const M t = eval3(c, signs);
        if (t == decisive) return t;
        if (t == M::Unknown) r = t;
      }
      return r;
    }
  }
  return M::Unknown;
}

Problem::Membership Problem::classify(const std::vector<int>& primitive_signs) const {
  return classify(primitive_signs.data());
}
Problem::Membership Problem::classify(const int* primitive_signs) const {
  return root_ < 0 ? Membership::Inside : eval3(root_, primitive_signs);
}

}  // namespace snowglobe::solver
