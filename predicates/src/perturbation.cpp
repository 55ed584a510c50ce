// One mechanism serves both perturbed predicates: the perturbed determinant is a
// polynomial in the infinitesimals, and its sign is the sign of the first nonzero
// coefficient in the order of the monomials. The coefficient of the monomial of a set S
// of perturbed matrix entries (distinct rows, distinct columns) is the determinant of
// the matrix whose rows in S are replaced by unit vectors — a signed minor. The valid
// sets are enumerated once, sorted by significance, and cut after the first set that
// covers every perturbable column (its minor is the constant 1).
#include <snowglobe/predicates/expansion.hpp>
#include <snowglobe/predicates/insphere.hpp>
#include <snowglobe/predicates/orient.hpp>
#include <snowglobe/predicates/perturbation.hpp>
#include <snowglobe/predicates/stats.hpp>

#include <algorithm>
#include <array>
#include <cassert>
#include <vector>

namespace snowglobe::predicates {

namespace {
using expansion::Expansion;

// Matrix columns: 0 is the constant 1, 1..3 are x, y, z, 4 is the lift w.
constexpr int kLift = 4;

struct Entry {
  int row, col;
};
struct Monomial {
  std::uint32_t mask = 0;  // bit k set: the k-th infinitesimal (0 = most significant)
  std::vector<Entry> entries;
};

// Significance code of a perturbed entry: lifts first, then coordinates, rows (sorted by
// decreasing index) before columns. Smaller code = larger infinitesimal.
int code(int rows, int row, int col) {
  if (rows == 5) return col == kLift ? row : 5 + 3 * row + (col - 1);
  return 3 * row + (col - 1);
}

std::vector<Monomial> build_monomials(int rows) {
  const int perturbable = rows - 1;  // columns 1..rows-1
  std::vector<Monomial> all;
  Monomial cur;
  // Choose, for each perturbable column, no row or an unused row.
  auto rec = [&](auto&& self, int col, std::uint32_t used_rows) -> void {
    if (col > perturbable) {
      if (!cur.entries.empty()) all.push_back(cur);
      return;
    }
    self(self, col + 1, used_rows);
    for (int r = 0; r < rows; ++r) {
      if (used_rows & (1u << r)) continue;
      cur.entries.push_back({r, col});
      cur.mask |= 1u << code(rows, r, col);
      self(self, col + 1, used_rows | (1u << r));
      cur.mask &= ~(1u << code(rows, r, col));
      cur.entries.pop_back();
    }
  };
  rec(rec, 1, 0);
  std::sort(all.begin(), all.end(),
            [](const Monomial& a, const Monomial& b) { return a.mask < b.mask; });
  const auto full = std::find_if(all.begin(), all.end(), [&](const Monomial& m) {
    return static_cast<int>(m.entries.size()) == perturbable;
  });
  all.erase(full + 1, all.end());
  return all;
}

const std::vector<Monomial>& monomials(int rows) {
  static const std::vector<Monomial> four = build_monomials(4);
  static const std::vector<Monomial> five = build_monomials(5);
  return rows == 4 ? four : five;
}

int inversions(const std::vector<int>& v) {
  int n = 0;
  for (std::size_t i = 0; i < v.size(); ++i)
    for (std::size_t j = i + 1; j < v.size(); ++j) n += v[i] > v[j];
  return n;
}

Expansion entry_value(const double* p, int col) {
  if (col == 0) return Expansion(1.0);
  if (col < kLift) return Expansion(p[col - 1]);
  return Expansion(p[0]) * Expansion(p[0]) + Expansion(p[1]) * Expansion(p[1]) +
         Expansion(p[2]) * Expansion(p[2]);
}

Expansion det(const std::vector<std::vector<Expansion>>& m) {
  const std::size_t n = m.size();
  if (n == 1) return m[0][0];
  Expansion total;
  for (std::size_t j = 0; j < n; ++j) {
    if (m[0][j].sign() == Sign::Zero) continue;
    std::vector<std::vector<Expansion>> sub;
    for (std::size_t i = 1; i < n; ++i) {
      std::vector<Expansion> row;
      for (std::size_t k = 0; k < n; ++k)
        if (k != j) row.push_back(m[i][k]);
      sub.push_back(std::move(row));
    }
    const Expansion term = m[0][j] * det(sub);
    total = (j % 2 == 0) ? total + term : total - term;
  }
  return total;
}

// Exact sign of det(M[rows, cols]); cols[0] == 0 is the column of ones.
Sign minor_sign(const double* const* pts, const std::vector<int>& rows, const std::vector<int>& cols) {
  const std::size_t k = rows.size();
  if (k == 1) return Sign::Positive;
  if (k == 4 && cols[1] == 1 && cols[2] == 2 && cols[3] == 3)  // det[1 x y z] = orient3d
    return orient3d(pts[rows[0]], pts[rows[1]], pts[rows[2]], pts[rows[3]]);
  if (k == 3 && cols[2] < kLift) {  // det[1 u v] = orient2d of the (u, v) projection
    double q[3][2];
    for (int i = 0; i < 3; ++i) {
      q[i][0] = pts[rows[i]][cols[1] - 1];
      q[i][1] = pts[rows[i]][cols[2] - 1];
    }
    return orient2d(q[0], q[1], q[2]);
  }
  // Subtract the last row: det = (-1)^(k-1) det(differences).
  std::vector<std::vector<Expansion>> d(k - 1);
  for (std::size_t i = 0; i + 1 < k; ++i)
    for (std::size_t j = 1; j < k; ++j)
      d[i].push_back(entry_value(pts[rows[i]], cols[j]) - entry_value(pts[rows[k - 1]], cols[j]));
  const Sign s = det(d).sign();
  return (k - 1) % 2 == 0 ? s : -s;
}

// Sign of the perturbed det[1 x y z (w)] over the given points.
template <int N>
Sign perturbed_det(std::array<const double*, N> pts, std::array<std::uint32_t, N> ids) {
  ++predicate_stats().perturbed;
  // Sort rows by decreasing index, tracking the parity of the permutation.
  std::array<int, N> order;
  for (int i = 0; i < N; ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](int a, int b) { return ids[a] > ids[b]; });
  assert(std::adjacent_find(order.begin(), order.end(),
                            [&](int a, int b) { return ids[a] == ids[b]; }) == order.end());
  const int parity = inversions(std::vector<int>(order.begin(), order.end())) % 2;
  const double* sorted[N];
  for (int i = 0; i < N; ++i) sorted[i] = pts[order[i]];

  for (const Monomial& mono : monomials(N)) {
    std::vector<int> row_perm, col_perm, rest_rows, rest_cols{0};
    std::uint32_t used_rows = 0, used_cols = 0;
    for (const Entry& e : mono.entries) {
      row_perm.push_back(e.row);
      col_perm.push_back(e.col);
      used_rows |= 1u << e.row;
      used_cols |= 1u << e.col;
    }
    for (int r = 0; r < N; ++r)
      if (!(used_rows & (1u << r))) rest_rows.push_back(r);
    for (int c = 1; c < N; ++c)
      if (!(used_cols & (1u << c))) rest_cols.push_back(c);
    const Sign m = minor_sign(sorted, rest_rows, rest_cols);
    if (m == Sign::Zero) continue;
    row_perm.insert(row_perm.end(), rest_rows.begin(), rest_rows.end());
    col_perm.insert(col_perm.end(), rest_cols.begin(), rest_cols.end());
    const int flips = parity + inversions(row_perm) + inversions(col_perm);
    return flips % 2 == 0 ? m : -m;
  }
  assert(false && "the last monomial's minor is the constant 1");
  return Sign::Zero;
}
}  // namespace

Sign orient3d_sos(const double* a, const double* b, const double* c, const double* d,
                  std::uint32_t ia, std::uint32_t ib, std::uint32_t ic, std::uint32_t id) {
  const Sign s = orient3d(a, b, c, d);
  if (s != Sign::Zero) return s;
  return perturbed_det<4>({a, b, c, d}, {ia, ib, ic, id});  // det[1 x y z] = orient3d
}

Sign insphere_sos(const double* a, const double* b, const double* c, const double* d,
                  const double* e, std::uint32_t ia, std::uint32_t ib, std::uint32_t ic,
                  std::uint32_t id, std::uint32_t ie) {
  const Sign s = insphere(a, b, c, d, e);
  if (s != Sign::Zero) return s;
  // The five most significant monomials are the lifts, in decreasing index order; the
  // coefficient of row r's lift is (-1)^r orient3d of the other rows. Evaluating them
  // here, without the general machinery, keeps cospherical inputs (grids) cheap.
  const double* pts[5] = {a, b, c, d, e};
  std::uint32_t ids[5] = {ia, ib, ic, id, ie};
  int parity = 0;
  for (int i = 1; i < 5; ++i)  // insertion sort by decreasing index
    for (int j = i; j > 0 && ids[j] > ids[j - 1]; --j) {
      std::swap(ids[j], ids[j - 1]);
      std::swap(pts[j], pts[j - 1]);
      parity ^= 1;
    }
  for (int r = 0; r < 5; ++r) {
    const double* o[4];
    for (int i = 0, k = 0; i < 5; ++i)
      if (i != r) o[k++] = pts[i];
    const Sign m = orient3d(o[0], o[1], o[2], o[3]);
    if (m == Sign::Zero) continue;
    ++predicate_stats().perturbed;
    // insphere = -det[1 x y z w]; undo the sort's parity; (-1)^r from the cofactor.
    return ((parity + r + 1) % 2 == 0) ? m : -m;
  }
  return -perturbed_det<5>({a, b, c, d, e}, {ia, ib, ic, id, ie});  // all five coplanar
}

}  // namespace snowglobe::predicates
