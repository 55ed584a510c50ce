#include <snowglobe/solver/root_isolation.hpp>

#include <stdexcept>

namespace snowglobe::solver {

namespace {

// A power of two above every |root| (Cauchy: 1 + max |a_i / a_n|).
Rational root_bound(const UPoly& p) {
  const int n = p.degree();
  Rational m = 0;
  for (int i = 0; i < n; ++i) m = std::max(m, Rational(abs(p.coefficient(i))) / abs(p.coefficient(n)));
  Rational b = 1;
  while (b <= m + 1) b *= 2;
  return b;
}

// A split point of (a, b) that is not a root of q: the midpoint, or failing that a
// nearby fraction (q has at most deg q roots, so few tries suffice).
Rational split_point(const UPoly& q, const Rational& a, const Rational& b) {
  const Rational w = b - a;
  for (int k = 0;; ++k) {
    // 1/2, 1/2 + 1/64, 1/2 - 1/64, 1/2 + 2/64, ...
    const int step = (k + 1) / 2 * (k % 2 ? 1 : -1);
    const Rational m = a + w * (Rational(1, 2) + Rational(step, 64));
    if (q.sign_at(m) != 0) return m;
  }
}

// Bisection on (a, b), whose endpoints are not roots of the square-free q.
void isolate(const UPoly& q, const Rational& a, const Rational& b, std::vector<RootInterval>& out) {
  const int v = descartes_bound(q, a, b);
  if (v == 0) return;
  if (v == 1) {
    out.push_back({a, b});
    return;
  }
  const Rational m = split_point(q, a, b);
  isolate(q, a, m, out);
  isolate(q, m, b, out);
}

}  // namespace

std::vector<RootInterval> isolate_real_roots(const UPoly& p) {
  if (p.is_zero()) throw std::invalid_argument("isolate_real_roots: the zero polynomial has every number as a root");
  std::vector<RootInterval> out;
  if (p.degree() == 0) return out;
  const UPoly q = square_free_part(p);
  const Rational b = root_bound(q);
  if (q.sign_at(-b) == 0 || q.sign_at(b) == 0) throw std::logic_error("root bound is a root");
  isolate(q, -b, b, out);  // in increasing order
  return out;
}

// Bisection by the sign of the square-free part, which changes sign at every root
// (p itself does not at roots of even multiplicity).
void refine_root(const UPoly& p, RootInterval& r, int bits) {
  if (r.is_exact()) return;
  const UPoly q = square_free_part(p);
  Rational eps = 1;
  for (int i = 0; i < bits; ++i) eps /= 2;
  const int slo = q.sign_at(r.lo);
  while (r.width() > eps) {
    const Rational m = (r.lo + r.hi) / 2;
    const int s = q.sign_at(m);
    if (s == 0) {
      r.lo = r.hi = m;
      return;
    }
    (s == slo ? r.lo : r.hi) = m;
  }
}

int sign_at_root(const UPoly& p, RootInterval& r, const UPoly& g) {
  if (r.is_exact()) return g.sign_at(r.lo);
  // g(alpha) == 0 iff alpha is a root of h = gcd(p, g); h divides the square-free part
  // of p near alpha, so alpha is then h's only root in (lo, hi) and h changes sign.
  const UPoly q = square_free_part(p);
  const UPoly h = gcd(q, g);
  if (h.degree() > 0 && h.sign_at(r.lo) * h.sign_at(r.hi) < 0) return 0;
  const int slo = q.sign_at(r.lo);
  while (descartes_bound(g, r.lo, r.hi) != 0) {
    const Rational m = (r.lo + r.hi) / 2;
    const int s = q.sign_at(m);
    if (s == 0) {
      r.lo = r.hi = m;
      return g.sign_at(m);
    }
    (s == slo ? r.lo : r.hi) = m;
  }
  return g.sign_at((r.lo + r.hi) / 2);
}

}  // namespace snowglobe::solver
