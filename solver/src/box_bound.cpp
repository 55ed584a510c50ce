#include "box_bound.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace snowglobe::solver::detail {

BoxBound BoxBounder::bound(const double lo[3], const double hi[3], const double* X, const double* Y, const double* Z,
                           std::size_t n, std::span<const BoxLiteral> literals) {
  constexpr double u = 1.2e-16;  // unit roundoff, rounded up
  const double c[3] = {0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])};
  // y = x - c ranges over [a, b] (the rounded differences widened to contain the exact ones).
  double a[3], b[3], ymax[3];
  for (int k = 0; k < 3; ++k) {
    const double da = lo[k] - c[k], db = hi[k] - c[k];
    a[k] = da - std::fabs(da) * (2 * u) - 1e-300;
    b[k] = db + std::fabs(db) * (2 * u) + 1e-300;
    ymax[k] = std::max(-a[k], b[k]);
  }
  const double Ymax = std::max(std::max(ymax[0], ymax[1]), ymax[2]);
  // max |y|² over the box, rounded up (outside-ball literals are relaxed by it).
  const double Q = (ymax[0] * ymax[0] + ymax[1] * ymax[1] + ymax[2] * ymax[2]) * (1 + 8 * u);

  // Rows: sites t + 2 d.y <= |d|² (d = p - c: t <= the linearised |x - p|²), then the
  // literals linearised at c (relaxations: valid at every feasible point of the box);
  // the box's six faces are implicit (below).
  if (rows_.size() < n + literals.size()) rows_.resize(n + literals.size());
  std::size_t used = 0;
  auto push = [&](double a0, double a1, double a2, double a3, double rhs) {
    // (The largest coefficient stands in for the norm: it only ranks violations.)
    const double nn = std::max(std::max(std::fabs(a0), std::fabs(a1)), std::max(std::fabs(a2), std::fabs(a3)));
    rows_[used++] = {{a0, a1, a2, a3}, rhs, nn > 0 ? 1.0 / nn : 0.0};
  };
  std::size_t i0 = 0;
  double best_start = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    const double d0 = X[i] - c[0], d1 = Y[i] - c[1], d2 = Z[i] - c[2];
    const double dd = d0 * d0 + d1 * d1 + d2 * d2;
    push(2 * d0, 2 * d1, 2 * d2, 1.0, dd);
    // The linearised distance's maximum over the box: the starting vertex's t.
    // (The box is centred at c: a_k = -b_k up to rounding.)
    const double top = dd + 2 * (std::fabs(d0) * ymax[0] + std::fabs(d1) * ymax[1] + std::fabs(d2) * ymax[2]);
    if (top < best_start) best_start = top, i0 = i;
  }
  for (const BoxLiteral& l : literals) {
    const double e0 = l.v[0] - c[0], e1 = l.v[1] - c[1], e2 = l.v[2] - c[2];
    switch (l.kind) {
      case BoxLiteral::Kind::InsideBall: {  // |e|² - 2 e.y <= r² (|y|² >= 0 dropped)
        const double ee = e0 * e0 + e1 * e1 + e2 * e2;
        push(-2 * e0, -2 * e1, -2 * e2, 0.0, l.s * l.s - ee);
        break;
      }
      case BoxLiteral::Kind::OutsideBall: {  // |e|² - 2 e.y + Q >= r²
        const double ee = e0 * e0 + e1 * e1 + e2 * e2;
        push(2 * e0, 2 * e1, 2 * e2, 0.0, ee + Q - l.s * l.s);
        break;
      }
      case BoxLiteral::Kind::BelowPlane: {
        const double nc = l.v[0] * c[0] + l.v[1] * c[1] + l.v[2] * c[2];
        push(l.v[0], l.v[1], l.v[2], 0.0, l.s - nc);
        break;
      }
      case BoxLiteral::Kind::AbovePlane: {
        const double nc = l.v[0] * c[0] + l.v[1] * c[1] + l.v[2] * c[2];
        push(-l.v[0], -l.v[1], -l.v[2], 0.0, nc - l.s);
        break;
      }
    }
  }
  // The box's faces are rows too, kept implicit: face 2k is y_k <= b_k, 2k + 1 is
  // -y_k <= -a_k; as basis members they are numbered box_rows + face.
  const std::size_t box_rows = used;
  auto rhs = [&](std::size_t r) {
    if (r < box_rows) return rows_[r].b;
    const std::size_t f = r - box_rows;
    return f & 1 ? -a[f >> 1] : b[f >> 1];
  };

  // Dual simplex from the dual-feasible basis {site i0, the box faces where its
  // linearised distance peaks}: its duals (1 and 2|d_k|) combine the rows to (0, 0, 0, 1).
  // G = A_B^-1 (column k belongs to basis slot k): the vertex is z = G b_B, the duals
  // are G's last row, and a pivot updates G by a rank-one correction.
  std::size_t B[4];
  double G[4][4] = {}, bB[4];
  B[0] = i0;
  G[3][0] = 1;
  for (int k = 0; k < 3; ++k) {
    const bool lower = rows_[i0].a[k] > 0;  // d_k > 0: the face y_k = a_k
    B[1 + k] = box_rows + 2 * static_cast<std::size_t>(k) + (lower ? 1 : 0);
    const double sigma = lower ? -1.0 : 1.0;
    G[k][1 + k] = sigma;
    G[3][1 + k] = -rows_[i0].a[k] * sigma;
  }
  for (int k = 0; k < 4; ++k) bB[k] = rhs(B[k]);
  bool infeasible = false;
  std::vector<std::pair<std::size_t, double>>& certificate = certificate_;
  double z[4] = {0, 0, 0, 0};
  for (int pivot = 0; pivot < kMaxPivots; ++pivot) {
    for (int j = 0; j < 4; ++j) z[j] = G[j][0] * bB[0] + G[j][1] * bB[1] + G[j][2] * bB[2] + G[j][3] * bB[3];
    // The most violated row (relative to its largest coefficient); a basis row holds
    // with equality.
    std::size_t r = SIZE_MAX;
    double worst = 1e-12 * Ymax;
    for (std::size_t q = 0; q < box_rows; ++q) {
      const Row& row = rows_[q];
      const double v = (row.a[0] * z[0] + row.a[1] * z[1] + row.a[2] * z[2] + row.a[3] * z[3] - row.b) * row.inv_norm;
      if (v > worst) worst = v, r = q;
    }
    for (std::size_t k = 0; k < 3; ++k) {
      if (z[k] - b[k] > worst) worst = z[k] - b[k], r = box_rows + 2 * k;
      if (a[k] - z[k] > worst) worst = a[k] - z[k], r = box_rows + 2 * k + 1;
    }
    if (r == SIZE_MAX) break;  // optimal
    // A_r = sum_k w_k A_B[k]; the dual ratio test keeps the duals nonnegative.
    double w[4], wmax = 0;
    if (r < box_rows) {
      const double* ar = rows_[r].a;
      for (int k = 0; k < 4; ++k) w[k] = ar[0] * G[0][k] + ar[1] * G[1][k] + ar[2] * G[2][k] + ar[3] * G[3][k];
    } else {
      const std::size_t f = r - box_rows;
      const double sign = f & 1 ? -1.0 : 1.0;
      for (int k = 0; k < 4; ++k) w[k] = sign * G[f >> 1][k];
    }
    for (int k = 0; k < 4; ++k) wmax = std::max(wmax, std::fabs(w[k]));
    int leave = -1;
    double theta = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 4; ++k)
      if (w[k] > 1e-12 * wmax && std::max(0.0, G[3][k]) / w[k] < theta) theta = std::max(0.0, G[3][k]) / w[k], leave = k;
    if (leave < 0) {
      // Dual unbounded: row r minus sum w_k A_B[k] is zero while the right sides give a
      // negative combination -- the (linearised) constraints exclude the box.
      infeasible = true;
      certificate.assign(1, {r, 1.0});
      for (int k = 0; k < 4; ++k)
        if (w[k] < 0) certificate.push_back({B[k], -w[k]});
      break;
    }
    // Row `leave` of A_B becomes A_r: G <- G E^-1 with E = I + e_l (w - e_l)^T.
    const double inv = 1.0 / w[leave];
    for (int j = 0; j < 4; ++j) G[j][leave] *= inv;
    for (int k = 0; k < 4; ++k) {
      if (k == leave || w[k] == 0) continue;
      for (int j = 0; j < 4; ++j) G[j][k] -= G[j][leave] * w[k];
    }
    B[leave] = r;
    bB[leave] = rhs(r);
  }

  // Evaluate max over the box of Phi = sum lambda_i |x - p_i|² - sum mu_j h_j(x) with
  // the exact constraint functions, in the frame y = x - c: Phi = alpha |y|² - 2 W.y + K.
  auto evaluate = [&](const std::pair<std::size_t, double>* terms, std::size_t count, double& s) {
    double alpha = 0, W[3] = {0, 0, 0}, K = 0, mag = 0;
    s = 0;
    for (std::size_t q = 0; q < count; ++q) {
      const std::size_t r = terms[q].first;
      const double wt = terms[q].second;
      if (!(wt > 0) || r >= box_rows) continue;  // box faces: the maximum below covers them
      if (r < n) {
        const double d[3] = {0.5 * rows_[r].a[0], 0.5 * rows_[r].a[1], 0.5 * rows_[r].a[2]};  // exact halves
        const double dd = rows_[r].b;
        s += wt;
        alpha += wt;
        for (int k = 0; k < 3; ++k) W[k] += wt * d[k];
        K += wt * dd;
        mag += wt * (dd + 2 * (std::fabs(d[0]) + std::fabs(d[1]) + std::fabs(d[2])) * Ymax);
        continue;
      }
      const BoxLiteral& l = literals[r - n];
      const double e[3] = {l.v[0] - c[0], l.v[1] - c[1], l.v[2] - c[2]};
      const double e1 = std::fabs(e[0]) + std::fabs(e[1]) + std::fabs(e[2]);
      if (l.kind == BoxLiteral::Kind::InsideBall || l.kind == BoxLiteral::Kind::OutsideBall) {
        const double ee = e[0] * e[0] + e[1] * e[1] + e[2] * e[2], rr = l.s * l.s;
        const double sg = l.kind == BoxLiteral::Kind::InsideBall ? -1.0 : 1.0;  // h = ±(|x - v|² - r²)
        alpha += sg * wt;
        for (int k = 0; k < 3; ++k) W[k] += sg * wt * e[k];
        K += sg * wt * (ee - rr);
        mag += wt * (ee + rr + 2 * e1 * Ymax);
      } else {
        const double nc = l.v[0] * c[0] + l.v[1] * c[1] + l.v[2] * c[2];
        const double sg = l.kind == BoxLiteral::Kind::BelowPlane ? -1.0 : 1.0;  // -mu h = sg mu (n.x - s)
        for (int k = 0; k < 3; ++k) W[k] -= sg * 0.5 * wt * l.v[k];
        K += sg * wt * (nc - l.s);
        const double n1 = std::fabs(l.v[0]) + std::fabs(l.v[1]) + std::fabs(l.v[2]);
        mag += wt * (n1 * (std::fabs(c[0]) + std::fabs(c[1]) + std::fabs(c[2]) + Ymax) + std::fabs(l.s));
      }
    }
    double T = K;
    mag += std::fabs(K);
    for (int k = 0; k < 3; ++k) {
      auto phi = [&](double y) { return alpha * y * y - 2 * W[k] * y; };
      double top = std::max(phi(a[k]), phi(b[k]));
      if (alpha < 0) {
        const double vertex = W[k] / alpha;
        if (vertex >= a[k] && vertex <= b[k]) top = -W[k] * W[k] / alpha;  // the parabola's peak
      }
      T += top;
      mag += std::fabs(alpha) * ymax[k] * ymax[k] + 2 * std::fabs(W[k]) * ymax[k];
    }
    return T + 1e-13 * mag + 1e-300;
  };

  BoxBound out;
  out.ub = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) out.x[k] = std::clamp(c[k] + z[k], lo[k], hi[k]);
  if (infeasible) {
    double s;
    if (evaluate(certificate.data(), certificate.size(), s) < 0) out.empty = true;
    return out;
  }
  std::pair<std::size_t, double> terms[4];
  for (int k = 0; k < 4; ++k) terms[k] = {B[k], std::max(0.0, G[3][k])};
  double s;
  const double top = evaluate(terms, 4, s);
  if (top < 0) {
    out.empty = true;  // Phi >= s F² >= 0 at every feasible point
    return out;
  }
  if (s > 0) out.ub = top / (s * (1 - 1e-14)) * (1 + 4 * u);
  return out;
}

}  // namespace snowglobe::solver::detail
