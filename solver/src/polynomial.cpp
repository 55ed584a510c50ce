#include <snowglobe/solver/polynomial.hpp>

#include <sstream>
#include <utility>

namespace snowglobe::solver {

namespace {
using RPoly = std::vector<Rational>;  // dense, coefficient i of x^i

void trim(RPoly& p) {
  while (!p.empty() && p.back() == 0) p.pop_back();
}

RPoly to_rpoly(const UPoly& p) {
  RPoly r;
  for (const Integer& c : p.coefficients()) r.emplace_back(c);
  return r;
}

// Remainder of a by b over Q (b != 0).
RPoly remainder(RPoly a, const RPoly& b) {
  trim(a);
  const std::size_t n = b.size() - 1;
  while (a.size() >= b.size()) {
    const Rational f = a.back() / b.back();
    const std::size_t shift = a.size() - 1 - n;
    for (std::size_t i = 0; i <= n; ++i) a[shift + i] -= f * b[i];
    a.pop_back();
    trim(a);
  }
  return a;
}

// Quotient of a by b over Q (b != 0); the remainder is dropped.
RPoly quotient(RPoly a, const RPoly& b) {
  trim(a);
  if (a.size() < b.size()) return {};
  const std::size_t n = b.size() - 1;
  RPoly q(a.size() - n);
  while (a.size() >= b.size()) {
    const Rational f = a.back() / b.back();
    const std::size_t shift = a.size() - 1 - n;
    q[shift] = f;
    for (std::size_t i = 0; i <= n; ++i) a[shift + i] -= f * b[i];
    a.pop_back();
  }
  return q;
}

// p(x + s), Taylor shift by Horner's scheme, O(n^2).
RPoly shift(RPoly p, const Rational& s) {
  const std::size_t n = p.size();
  for (std::size_t i = 0; i + 1 < n; ++i)
    for (std::size_t j = n - 1; j > i; --j) p[j - 1] += s * p[j];
  return p;
}
}  // namespace

UPoly::UPoly(std::vector<Integer> coefficients) : c_(std::move(coefficients)) { trim(); }

void UPoly::trim() {
  while (!c_.empty() && c_.back() == 0) c_.pop_back();
}

UPoly UPoly::from_rationals(const std::vector<Rational>& q) {
  Integer l = 1;
  for (const Rational& x : q) l = boost::multiprecision::lcm(l, denominator(x));
  std::vector<Integer> c;
  for (const Rational& x : q) c.push_back(numerator(x) * (l / denominator(x)));
  return UPoly(std::move(c)).primitive();
}

UPoly UPoly::from_roots(const std::vector<Rational>& roots) {
  UPoly p(std::vector<Integer>{1});
  for (const Rational& r : roots)
    p = p * UPoly(std::vector<Integer>{-numerator(r), denominator(r)});
  return p.primitive();
}

Rational UPoly::eval(const Rational& x) const {
  Rational r = 0;
  for (std::size_t i = c_.size(); i-- > 0;) r = r * x + c_[i];
  return r;
}

UPoly UPoly::derivative() const {
  std::vector<Integer> d;
  for (std::size_t i = 1; i < c_.size(); ++i) d.push_back(c_[i] * static_cast<long>(i));
  return UPoly(std::move(d));
}

UPoly UPoly::primitive() const {
  if (c_.empty()) return *this;
  Integer g = 0;
  for (const Integer& c : c_) g = boost::multiprecision::gcd(g, c);
  std::vector<Integer> d;
  for (const Integer& c : c_) d.push_back(c / g);
  if (d.back() < 0)
    for (Integer& c : d) c = -c;
  return UPoly(std::move(d));
}

std::string UPoly::str() const {
  std::ostringstream s;
  for (std::size_t i = c_.size(); i-- > 0;) {
    if (c_[i] == 0) continue;
    s << (c_[i] < 0 ? " - " : (i + 1 == c_.size() ? "" : " + ")) << abs(c_[i]);
    if (i > 0) s << "x";
    if (i > 1) s << '^' << i;
  }
  return c_.empty() ? "0" : s.str();
}

UPoly operator*(const UPoly& a, const UPoly& b) {
  if (a.is_zero() || b.is_zero()) return {};
  std::vector<Integer> c(a.c_.size() + b.c_.size() - 1, 0);
  for (std::size_t i = 0; i < a.c_.size(); ++i)
    for (std::size_t j = 0; j < b.c_.size(); ++j) c[i + j] += a.c_[i] * b.c_[j];
  return UPoly(std::move(c));
}

UPoly gcd(const UPoly& a, const UPoly& b) {
  RPoly x = to_rpoly(a), y = to_rpoly(b);
  while (!y.empty()) {
    RPoly r = remainder(x, y);
    x = std::move(y);
    y = std::move(r);
  }
  return UPoly::from_rationals(x);
}

UPoly exact_quotient(const UPoly& a, const UPoly& b) { return UPoly::from_rationals(quotient(to_rpoly(a), to_rpoly(b))); }

UPoly square_free_part(const UPoly& p) {
  if (p.degree() <= 0) return p.primitive();
  return exact_quotient(p, gcd(p, p.derivative()));
}

namespace {
template <class Number>
int variations(const std::vector<Number>& c) {
  int v = 0, last = 0;
  for (const Number& x : c) {
    const int s = x.sign();
    if (s == 0) continue;
    if (last != 0 && s != last) ++v;
    last = s;
  }
  return v;
}
}  // namespace

int sign_variations(const std::vector<Integer>& c) { return variations(c); }

int descartes_bound(const UPoly& p, const Rational& a, const Rational& b) {
  // f(y) = p(a + (b - a) y) on (0, 1); then (x + 1)^n f(1 / (x + 1)) on (0, inf).
  RPoly f = shift(to_rpoly(p), a);
  Rational scale = 1;
  const Rational w = b - a;
  for (Rational& c : f) {
    c *= scale;
    scale *= w;
  }
  RPoly rev(f.rbegin(), f.rend());
  return variations(shift(std::move(rev), Rational(1)));
}

}  // namespace snowglobe::solver
