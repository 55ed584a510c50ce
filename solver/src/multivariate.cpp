#include <snowglobe/solver/multivariate.hpp>

#include <algorithm>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

namespace snowglobe::solver {

void MPoly::add_term(const Exponents& e, const Rational& c) {
  if (c == 0) return;
  auto [it, inserted] = terms_.emplace(e, c);
  if (inserted) return;
  it->second += c;
  if (it->second == 0) terms_.erase(it);
}

MPoly MPoly::constant(const Rational& c) {
  MPoly p;
  p.add_term({0, 0, 0, 0}, c);
  return p;
}

MPoly MPoly::variable(int var) {
  if (var < 0 || var >= kVars) throw std::invalid_argument("MPoly::variable: index out of range");
  MPoly p;
  Exponents e{0, 0, 0, 0};
  e[static_cast<std::size_t>(var)] = 1;
  p.add_term(e, 1);
  return p;
}

int MPoly::degree(int var) const noexcept {
  int d = -1;
  for (const auto& [e, c] : terms_) d = std::max(d, static_cast<int>(e[static_cast<std::size_t>(var)]));
  return d;
}

int MPoly::total_degree() const noexcept {
  int d = -1;
  for (const auto& [e, c] : terms_) d = std::max(d, e[0] + e[1] + e[2] + e[3]);
  return d;
}

MPoly operator+(const MPoly& a, const MPoly& b) {
  MPoly r = a;
  for (const auto& [e, c] : b.terms_) r.add_term(e, c);
  return r;
}
MPoly operator-(const MPoly& a) {
  MPoly r;
  for (const auto& [e, c] : a.terms_) r.terms_.emplace(e, -c);
  return r;
}
MPoly operator-(const MPoly& a, const MPoly& b) { return a + (-b); }
MPoly operator*(const Rational& k, const MPoly& a) {
  MPoly r;
  if (k == 0) return r;
  for (const auto& [e, c] : a.terms_) r.terms_.emplace(e, k * c);
  return r;
}
MPoly operator*(const MPoly& a, const MPoly& b) {
  MPoly r;
  for (const auto& [ea, ca] : a.terms_)
    for (const auto& [eb, cb] : b.terms_) {
      MPoly::Exponents e;
      for (std::size_t i = 0; i < e.size(); ++i) {
        const int s = ea[i] + eb[i];
        if (s > 255) throw std::overflow_error("MPoly: degree above 255");
        e[i] = static_cast<std::uint8_t>(s);
      }
      r.add_term(e, ca * cb);
    }
  return r;
}

MPoly MPoly::pow(unsigned k) const {
  MPoly r = constant(1), base = *this;
  for (; k; k >>= 1) {
    if (k & 1u) r = r * base;
    if (k > 1) base = base * base;
  }
  return r;
}

Rational MPoly::evaluate(const std::array<Rational, kVars>& x) const {
  Rational sum = 0;
  for (const auto& [e, c] : terms_) {
    Rational t = c;
    for (std::size_t i = 0; i < e.size(); ++i)
      for (int k = 0; k < e[i]; ++k) t *= x[i];
    sum += t;
  }
  return sum;
}

MPoly MPoly::substitute(int var, const MPoly& q) const {
  const std::vector<MPoly> cs = coefficients(var);
  // Horner in x_var: ((c_n q + c_{n-1}) q + ...) + c_0.
  MPoly r;
  for (std::size_t k = cs.size(); k-- > 0;) r = r * q + cs[k];
  return r;
}

std::vector<MPoly> MPoly::coefficients(int var) const {
  const auto v = static_cast<std::size_t>(var);
  std::vector<MPoly> cs(static_cast<std::size_t>(std::max(0, degree(var) + 1)));
  for (const auto& [e, c] : terms_) {
    Exponents rest = e;
    rest[v] = 0;
    cs[e[v]].add_term(rest, c);
  }
  return cs;
}

UPoly MPoly::to_univariate(int var) const {
  std::vector<Rational> q(static_cast<std::size_t>(std::max(0, degree(var) + 1)), Rational(0));
  for (const auto& [e, c] : terms_) {
    for (int i = 0; i < kVars; ++i)
      if (i != var && e[static_cast<std::size_t>(i)] != 0)
        throw std::invalid_argument("MPoly::to_univariate: another variable occurs");
    q[e[static_cast<std::size_t>(var)]] += c;
  }
  return UPoly::from_rationals(q);
}

std::string MPoly::str() const {
  if (terms_.empty()) return "0";
  std::ostringstream os;
  bool first = true;
  for (auto it = terms_.rbegin(); it != terms_.rend(); ++it) {
    if (!first) os << " + ";
    first = false;
    os << it->second;
    for (int i = 0; i < kVars; ++i)
      if (it->first[static_cast<std::size_t>(i)]) os << "*x" << i << "^" << int(it->first[static_cast<std::size_t>(i)]);
  }
  return os.str();
}

MPoly resultant(const MPoly& f, const MPoly& g, int var) {
  const int m = f.degree(var), n = g.degree(var);
  if (m < 1 || n < 1) throw std::invalid_argument("resultant: both polynomials need positive degree in the variable");
  const std::vector<MPoly> a = f.coefficients(var), b = g.coefficients(var);
  const int size = m + n;
  // Sylvester matrix: n rows of f's coefficients (highest first), m rows of g's.
  std::vector<std::vector<const MPoly*>> S(static_cast<std::size_t>(size), std::vector<const MPoly*>(static_cast<std::size_t>(size), nullptr));
  for (int r = 0; r < n; ++r)
    for (int k = 0; k <= m; ++k) S[static_cast<std::size_t>(r)][static_cast<std::size_t>(r + k)] = &a[static_cast<std::size_t>(m - k)];
  for (int r = 0; r < m; ++r)
    for (int k = 0; k <= n; ++k) S[static_cast<std::size_t>(n + r)][static_cast<std::size_t>(r + k)] = &b[static_cast<std::size_t>(n - k)];
  // det by expansion along columns from the left: minor(rows, col) = det of the rows in
  // the mask against columns col..size-1. Memoised on the row mask (col = size - |mask|).
  std::unordered_map<std::uint32_t, MPoly> memo;
  auto minor = [&](auto&& self, std::uint32_t rows, int col) -> MPoly {
    if (col == size) return MPoly::constant(1);
    if (auto it = memo.find(rows); it != memo.end()) return it->second;
    MPoly sum;
    int sign_index = 0;
    for (int r = 0; r < size; ++r) {
      if (!(rows & (1u << r))) continue;
      const MPoly* e = S[static_cast<std::size_t>(r)][static_cast<std::size_t>(col)];
      if (e && !e->is_zero()) {
        const MPoly sub = self(self, rows & ~(1u << r), col + 1);
        if (!sub.is_zero()) sum = (sign_index % 2 == 0) ? sum + *e * sub : sum - *e * sub;
      }
      ++sign_index;
    }
    memo.emplace(rows, sum);
    return sum;
  };
  return minor(minor, (size == 32 ? ~0u : (1u << size) - 1u), 0);
}

}  // namespace snowglobe::solver
