#include "exact_oracle.hpp"

#include <algorithm>
#include <map>
#include <numeric>
#include <vector>

namespace snowglobe::testing {

namespace {
Sign sign_q(const mpq_class& x) {
  const int s = ::sgn(x);
  return s > 0 ? Sign::Positive : (s < 0 ? Sign::Negative : Sign::Zero);
}
mpq_class q(double x) { return mpq_class(x); }

mpq_class det3(const mpq_class m[3][3]) {
  return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
         m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
         m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
}

mpq_class det4(const mpq_class m[4][4]) {
  mpq_class total = 0;
  for (int j = 0; j < 4; ++j) {
    mpq_class sub[3][3];
    for (int i = 1; i < 4; ++i)
      for (int k = 0, kk = 0; k < 4; ++k)
        if (k != j) sub[i - 1][kk++] = m[i][k];
    const mpq_class t = m[0][j] * det3(sub);
    total += (j % 2 == 0) ? t : mpq_class(-t);
  }
  return total;
}

// Leibniz expansion of det(M + E) where entry (r, c) carries infinitesimal bit code[r][c]
// (or none when code < 0): returns mask -> coefficient.
std::map<std::uint32_t, mpq_class> perturbed_polynomial(const std::vector<std::vector<mpq_class>>& m,
                                                        const std::vector<std::vector<int>>& code) {
  const int n = static_cast<int>(m.size());
  std::vector<int> perm(n);
  std::iota(perm.begin(), perm.end(), 0);
  std::map<std::uint32_t, mpq_class> poly;
  do {
    int inv = 0;
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j) inv += perm[i] > perm[j];
    // Product over rows of (m[r][perm r] + eps[code]): choose per row value or eps.
    for (std::uint32_t choose = 0; choose < (1u << n); ++choose) {
      mpq_class coef = (inv % 2 == 0) ? 1 : -1;
      std::uint32_t mask = 0;
      bool ok = true;
      for (int r = 0; r < n && ok; ++r) {
        if (choose & (1u << r)) {
          const int c = code[r][perm[r]];
          if (c < 0) ok = false;
          else mask |= 1u << c;
        } else {
          coef *= m[r][perm[r]];
        }
      }
      if (ok && coef != 0) poly[mask] += coef;
    }
  } while (std::next_permutation(perm.begin(), perm.end()));
  return poly;
}

Sign leading_sign(const std::map<std::uint32_t, mpq_class>& poly) {
  for (const auto& [mask, c] : poly)  // std::map iterates by increasing mask
    if (c != 0) return sign_q(c);
  return Sign::Zero;
}

template <int N>
Sign oracle_sos(const double* const pts[N], const std::uint32_t ids[N]) {
  std::vector<int> order(N);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return ids[a] > ids[b]; });
  std::vector<std::vector<mpq_class>> m(N, std::vector<mpq_class>(N));
  std::vector<std::vector<int>> code(N, std::vector<int>(N, -1));
  // Rows in the caller's order; codes from each row's rank by decreasing index.
  for (int r = 0; r < N; ++r) {
    const int rank = static_cast<int>(std::find(order.begin(), order.end(), r) - order.begin());
    const double* p = pts[r];
    m[r][0] = 1;
    for (int c = 1; c <= 3; ++c) {
      m[r][c] = q(p[c - 1]);
      code[r][c] = (N == 5 ? 5 : 0) + 3 * rank + (c - 1);
    }
    if (N == 5) {
      m[r][4] = q(p[0]) * q(p[0]) + q(p[1]) * q(p[1]) + q(p[2]) * q(p[2]);
      code[r][4] = rank;
    }
  }
  return leading_sign(perturbed_polynomial(m, code));
}
}  // namespace

Sign oracle_orient2d(const double* a, const double* b, const double* c) {
  return sign_q((q(b[0]) - q(a[0])) * (q(c[1]) - q(a[1])) - (q(b[1]) - q(a[1])) * (q(c[0]) - q(a[0])));
}

Sign oracle_orient3d(const double* a, const double* b, const double* c, const double* d) {
  mpq_class m[3][3];
  const double* rows[3] = {b, c, d};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m[i][j] = q(rows[i][j]) - q(a[j]);
  return sign_q(det3(m));
}

Sign oracle_incircle(const double* a, const double* b, const double* c, const double* d) {
  mpq_class m[3][3];
  const double* rows[3] = {a, b, c};
  for (int i = 0; i < 3; ++i) {
    const mpq_class x = q(rows[i][0]) - q(d[0]), y = q(rows[i][1]) - q(d[1]);
    m[i][0] = x;
    m[i][1] = y;
    m[i][2] = x * x + y * y;
  }
  return sign_q(det3(m));
}

Sign oracle_insphere(const double* a, const double* b, const double* c, const double* d,
                     const double* e) {
  mpq_class m[4][4];
  const double* rows[4] = {a, b, c, d};
  for (int i = 0; i < 4; ++i) {
    mpq_class lift = 0;
    for (int j = 0; j < 3; ++j) {
      m[i][j] = q(rows[i][j]) - q(e[j]);
      lift += m[i][j] * m[i][j];
    }
    m[i][3] = lift;
  }
  return sign_q(mpq_class(-det4(m)));
}

Sign oracle_orient3d_sos(const double* const pts[4], const std::uint32_t ids[4]) {
  return oracle_sos<4>(pts, ids);
}

Sign oracle_insphere_sos(const double* const pts[5], const std::uint32_t ids[5]) {
  const Sign s = oracle_sos<5>(pts, ids);
  return s == Sign::Positive ? Sign::Negative : (s == Sign::Negative ? Sign::Positive : Sign::Zero);
}

}  // namespace snowglobe::testing
