#include <snowglobe/solver/kkt_enumerator.hpp>

#include <algorithm>
#include <chrono>
#include <functional>
#include <optional>

#include <snowglobe/solver/number.hpp>

namespace snowglobe::solver {

namespace {

using Q3 = std::array<Rational, 3>;

Q3 q3(const Vec3& v) { return {to_rational(v[0]), to_rational(v[1]), to_rational(v[2])}; }
Rational dot(const Q3& a, const Q3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Q3 sub(const Q3& a, const Q3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Q3 cross(const Q3& a, const Q3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
bool is_zero(const Q3& a) { return a[0] == 0 && a[1] == 0 && a[2] == 0; }

// Sign of u + v sqrt(D), D >= 0, exactly.
int sign_with_root(const Rational& u, const Rational& v, const Rational& D) {
  const int su = u.sign(), sv = (D == 0) ? 0 : v.sign();
  if (sv == 0) return su;
  if (su == 0) return sv;
  if (su == sv) return su;
  const Rational uu = u * u, vv = v * v * D;  // |u| against |v| sqrt(D)
  const int c = uu.compare(vv);
  return c > 0 ? su : (c < 0 ? sv : 0);
}

// A candidate point X + Y sqrt(D) (Y = 0 and D = 0 for rational points).
struct Candidate {
  Q3 X, Y;
  Rational D;
};

// g(x) = alpha |x|² + beta . x + gamma at a candidate, as u + v sqrt(D).
std::pair<Rational, Rational> quadratic_at(const Candidate& c, const Rational& alpha, const Q3& beta,
                                           const Rational& gamma) {
  const Rational u = alpha * (dot(c.X, c.X) + c.D * dot(c.Y, c.Y)) + dot(beta, c.X) + gamma;
  const Rational v = 2 * alpha * dot(c.X, c.Y) + dot(beta, c.Y);
  return {u, v};
}

// Sign of A + B sqrt(D1) + C sqrt(D2), exactly: compare A + B sqrt(D1) with -C sqrt(D2)
// by squaring once, which leaves one radical.
int sign_two_roots(const Rational& A, const Rational& B, const Rational& D1, const Rational& C, const Rational& D2) {
  const int sw = sign_with_root(A, B, D1);
  const int sc = (D2 == 0) ? 0 : C.sign();
  if (sc == 0) return sw;
  if (sw == 0) return sc;
  if (sw == sc) return sw;
  // Opposite signs: compare (A + B sqrt D1)² = A² + B² D1 + 2 A B sqrt D1 with C² D2.
  const int c = sign_with_root(A * A + B * B * D1 - C * C * D2, 2 * A * B, D1);
  return c > 0 ? sw : (c < 0 ? sc : 0);
}

// Solves the linear rows a_i . x = b_i (2 or 3 of them) exactly: a unique point
// (dimension 0), a line x0 + s d (dimension 1), or nothing usable.
struct LinearSolution {
  int dimension = -1;  // -1: inconsistent or degenerate
  Q3 x0, d;
};

LinearSolution solve_rows(std::vector<Q3> a, std::vector<Rational> b) {
  LinearSolution sol;
  const std::size_t r = a.size();
  // Gaussian elimination with exact pivots.
  std::vector<int> pivot_col;
  std::size_t row = 0;
  for (int col = 0; col < 3 && row < r; ++col) {
    std::size_t p = row;
    while (p < r && a[p][static_cast<std::size_t>(col)] == 0) ++p;
    if (p == r) continue;
    std::swap(a[p], a[row]);
    std::swap(b[p], b[row]);
    for (std::size_t i = 0; i < r; ++i) {
      if (i == row || a[i][static_cast<std::size_t>(col)] == 0) continue;
      const Rational f = a[i][static_cast<std::size_t>(col)] / a[row][static_cast<std::size_t>(col)];
      for (int k = 0; k < 3; ++k) a[i][static_cast<std::size_t>(k)] -= f * a[row][static_cast<std::size_t>(k)];
      b[i] -= f * b[row];
    }
    pivot_col.push_back(col);
    ++row;
  }
  for (std::size_t i = row; i < r; ++i)
    if (b[i] != 0) return sol;  // inconsistent
  if (row != r) return sol;    // dependent equations: not the generic count
  sol.x0 = {0, 0, 0};
  for (std::size_t i = 0; i < row; ++i) {
    const auto c = static_cast<std::size_t>(pivot_col[i]);
    sol.x0[c] = b[i] / a[i][c];
  }
  if (row == 3) {
    sol.dimension = 0;
    return sol;
  }
  // One free column f: d has d[f] = 1 and solves the homogeneous system.
  int free_col = 0;
  while (std::find(pivot_col.begin(), pivot_col.end(), free_col) != pivot_col.end()) ++free_col;
  sol.d = {0, 0, 0};
  sol.d[static_cast<std::size_t>(free_col)] = 1;
  for (std::size_t i = 0; i < row; ++i) {
    const auto c = static_cast<std::size_t>(pivot_col[i]);
    sol.d[c] = -a[i][static_cast<std::size_t>(free_col)] / a[i][c];
  }
  sol.dimension = 1;
  return sol;
}

// A basis of the orthogonal complement of span(vectors), exactly; nullopt when the
// vectors do not span the expected dimension.
std::optional<std::vector<Q3>> orthogonal_complement(const std::vector<Q3>& vectors, std::size_t expected_dim) {
  std::vector<Q3> basis;
  for (const Q3& v : vectors) {
    if (is_zero(v)) return std::nullopt;
    if (basis.size() == 1 && is_zero(cross(basis[0], v))) return std::nullopt;
    if (basis.size() == 2 && dot(cross(basis[0], basis[1]), v) == 0) return std::nullopt;
    basis.push_back(v);
  }
  if (basis.size() != expected_dim) return std::nullopt;
  if (basis.empty()) return std::vector<Q3>{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  if (basis.size() == 1) {
    const Q3 axes[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    Q3 w1{0, 0, 0};
    for (const Q3& e : axes)
      if (!is_zero(w1 = cross(basis[0], e))) break;
    return std::vector<Q3>{w1, cross(basis[0], w1)};
  }
  if (basis.size() == 2) return std::vector<Q3>{cross(basis[0], basis[1])};
  return std::vector<Q3>{};
}

struct Best {
  bool found = false;
  Candidate point;
  Rational t2u, t2v;  // objective t² = t2u + t2v sqrt(D)
  std::vector<int> sites, prims;
  bool tie = false;
};

double to_double_root(const Rational& X, const Rational& Y, const Rational& D) {
  if (Y == 0 || D == 0) return to_double(X);
  const MpfrInterval v = MpfrInterval(X, 256) + MpfrInterval(Y, 256) * sqrt(MpfrInterval(D, 256));
  return 0.5 * v.lo_double() + 0.5 * v.hi_double();
}

// Whether the formula confines x to a ball (an Inside(ball) leaf under a chain of Ands).
bool bounded(const Problem& p, int node) {
  if (node < 0) return false;
  const Formula& f = p.nodes()[static_cast<std::size_t>(node)];
  if (f.op == Formula::Op::Inside) return p.primitives()[static_cast<std::size_t>(f.primitive)].kind == Primitive::Kind::Ball;
  if (f.op == Formula::Op::And)
    for (int c : f.children)
      if (bounded(p, c)) return true;
  return false;
}

}  // namespace

SolverResult solve_brute_force(const Problem& problem) {
  const auto start = std::chrono::steady_clock::now();
  SolverResult result;
  if (!bounded(problem, problem.root()) || problem.sites().empty()) {
    result.status = problem.sites().empty() ? SolverResult::Status::Infeasible : SolverResult::Status::Unbounded;
    return result;
  }
  const std::size_t n = problem.sites().size(), np = problem.primitives().size();
  std::vector<Q3> P(n), C(np);
  std::vector<Rational> S(np);  // ball: r²; halfspace: d
  for (std::size_t i = 0; i < n; ++i) P[i] = q3(problem.sites()[i]);
  for (std::size_t j = 0; j < np; ++j) {
    const Primitive& pr = problem.primitives()[j];
    C[j] = q3(pr.v);
    const Rational s = to_rational(pr.s);
    S[j] = pr.kind == Primitive::Kind::Ball ? s * s : s;
  }
  auto is_ball = [&](int j) { return problem.primitives()[static_cast<std::size_t>(j)].kind == Primitive::Kind::Ball; };
  // g_j(x) = alpha |x|² + beta.x + gamma: ball |x - c|² - r², halfspace n.x - d.
  auto coefficients = [&](int j, Rational& alpha, Q3& beta, Rational& gamma) {
    const auto J = static_cast<std::size_t>(j);
    if (is_ball(j)) {
      alpha = 1;
      beta = {-2 * C[J][0], -2 * C[J][1], -2 * C[J][2]};
      gamma = dot(C[J], C[J]) - S[J];
    } else {
      alpha = 0;
      beta = C[J];
      gamma = -S[J];
    }
  };

  Best best;
  std::vector<int> K, M;
  auto evaluate = [&](const Candidate& cand) {
    ++result.stats.candidates;
    // Feasibility, exactly, in the closure of the formula.
    std::vector<int> signs(np);
    for (std::size_t j = 0; j < np; ++j) {
      Rational alpha, gamma;
      Q3 beta;
      coefficients(static_cast<int>(j), alpha, beta, gamma);
      const auto [u, v] = quadratic_at(cand, alpha, beta, gamma);
      signs[j] = sign_with_root(u, v, cand.D);
    }
    if (!problem.contains(signs)) return;
    // The active distance is the minimum: |x - p_j|² - |x - p_K0|² >= 0 (linear in x).
    const Q3& p0 = P[static_cast<std::size_t>(K[0])];
    for (std::size_t j = 0; j < n; ++j) {
      const Q3 beta = {2 * (p0[0] - P[j][0]), 2 * (p0[1] - P[j][1]), 2 * (p0[2] - P[j][2])};
      const auto [u, v] = quadratic_at(cand, 0, beta, dot(P[j], P[j]) - dot(p0, p0));
      if (sign_with_root(u, v, cand.D) < 0) return;
    }
    ++result.stats.feasible;
    const Q3 beta = {-2 * p0[0], -2 * p0[1], -2 * p0[2]};
    const auto [tu, tv] = quadratic_at(cand, 1, beta, dot(p0, p0));
    int cmp = 1;
    if (best.found) {
      cmp = sign_two_roots(tu - best.t2u, tv, cand.D, -best.t2v, best.point.D);
      ++result.stats.exact_comparisons;
    }
    if (cmp == 0) {
      // Same value: a tie unless it is the same point.
      bool same = true;
      for (int k = 0; k < 3 && same; ++k) {
        const int s = sign_two_roots(cand.X[static_cast<std::size_t>(k)] - best.point.X[static_cast<std::size_t>(k)],
                                     cand.Y[static_cast<std::size_t>(k)], cand.D,
                                     -best.point.Y[static_cast<std::size_t>(k)], best.point.D);
        same = s == 0;
      }
      if (!same) best.tie = true;
      return;  // deterministic: the first combination found keeps the optimum
    }
    if (cmp > 0) {
      best.found = true;
      best.point = cand;
      best.t2u = tu;
      best.t2v = tv;
      best.sites = K;
      best.prims = M;
      best.tie = false;
    }
  };

  auto try_combination = [&]() {
    ++result.stats.combinations;
    std::vector<Q3> rows;
    std::vector<Rational> rhs;
    const Q3& p0 = P[static_cast<std::size_t>(K[0])];
    for (std::size_t i = 1; i < K.size(); ++i) {  // bisector planes
      const Q3& pi = P[static_cast<std::size_t>(K[i])];
      rows.push_back({2 * (pi[0] - p0[0]), 2 * (pi[1] - p0[1]), 2 * (pi[2] - p0[2])});
      rhs.push_back(dot(pi, pi) - dot(p0, p0));
    }
    int quadric = -1;
    for (int j : M) {
      const auto J = static_cast<std::size_t>(j);
      if (!is_ball(j)) {
        rows.push_back(C[J]);
        rhs.push_back(S[J]);
      } else if (quadric < 0) {
        quadric = j;
      } else {  // radical plane of two spheres
        const auto Q = static_cast<std::size_t>(quadric);
        rows.push_back({2 * (C[J][0] - C[Q][0]), 2 * (C[J][1] - C[Q][1]), 2 * (C[J][2] - C[Q][2])});
        rhs.push_back((dot(C[J], C[J]) - S[J]) - (dot(C[Q], C[Q]) - S[Q]));
      }
    }
    if (K.size() + M.size() < 4) {
      // Stationarity: x in p0 + span(p_i - p0, ball centres - p0, halfspace normals).
      std::vector<Q3> span;
      for (std::size_t i = 1; i < K.size(); ++i) span.push_back(sub(P[static_cast<std::size_t>(K[i])], p0));
      for (int j : M) span.push_back(is_ball(j) ? sub(C[static_cast<std::size_t>(j)], p0) : C[static_cast<std::size_t>(j)]);
      const auto complement = orthogonal_complement(span, K.size() + M.size() - 1);
      if (!complement) {
        ++result.stats.degenerate;
        return;
      }
      for (const Q3& w : *complement) {
        rows.push_back(w);
        rhs.push_back(dot(w, p0));
      }
    }
    const LinearSolution lin = solve_rows(rows, rhs);
    if (lin.dimension < 0 || (lin.dimension == 0) != (quadric < 0)) {
      ++result.stats.degenerate;
      return;
    }
    if (lin.dimension == 0) {
      evaluate({lin.x0, {0, 0, 0}, 0});
      return;
    }
    // The line x0 + s d meets the sphere: A s² + B s + Cc = 0.
    const auto Q = static_cast<std::size_t>(quadric);
    const Q3 w = sub(lin.x0, C[Q]);
    const Rational A = dot(lin.d, lin.d), B = 2 * dot(lin.d, w), Cc = dot(w, w) - S[Q];
    const Rational D = B * B - 4 * A * Cc;
    if (D < 0) return;
    Candidate base;
    for (std::size_t k = 0; k < 3; ++k) {
      base.X[k] = lin.x0[k] - lin.d[k] * B / (2 * A);
      base.Y[k] = lin.d[k] / (2 * A);
    }
    base.D = D;
    if (D == 0) {
      base.Y = {0, 0, 0};
      evaluate(base);
      return;
    }
    evaluate(base);
    for (auto& y : base.Y) y = -y;
    evaluate(base);
  };

  // Every k-subset of sites with every m-subset of primitives, k >= 1, k + m <= 4.
  std::function<void(std::size_t, std::size_t)> choose_prims = [&](std::size_t from, std::size_t left) {
    try_combination();
    if (left == 0) return;
    for (std::size_t j = from; j < np; ++j) {
      M.push_back(static_cast<int>(j));
      choose_prims(j + 1, left - 1);
      M.pop_back();
    }
  };
  std::function<void(std::size_t)> choose_sites = [&](std::size_t from) {
    if (!K.empty()) choose_prims(0, 4 - K.size());
    if (K.size() == 4) return;
    for (std::size_t i = from; i < n; ++i) {
      K.push_back(static_cast<int>(i));
      choose_sites(i + 1);
      K.pop_back();
    }
  };
  choose_sites(0);

  if (best.found) {
    result.status = SolverResult::Status::Optimal;
    for (std::size_t k = 0; k < 3; ++k) result.point[k] = to_double_root(best.point.X[k], best.point.Y[k], best.point.D);
    const MpfrInterval t2 = MpfrInterval(best.t2u, 256) + MpfrInterval(best.t2v, 256) * sqrt(MpfrInterval(best.point.D, 256));
    const MpfrInterval t = sqrt(t2);
    result.value_lo = t.lo_double();
    result.value_hi = t.hi_double();
    result.active_sites = best.sites;
    result.active_primitives = best.prims;
    result.tie = best.tie;
  }
  result.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace snowglobe::solver
