#include "sturm.hpp"

namespace snowglobe::testing {

namespace {
using Poly = std::vector<mpq_class>;

void trim(Poly& p) {
  while (!p.empty() && p.back() == 0) p.pop_back();
}

Poly rem(Poly a, const Poly& b) {
  trim(a);
  while (a.size() >= b.size()) {
    const mpq_class f = a.back() / b.back();
    const std::size_t s = a.size() - b.size();
    for (std::size_t i = 0; i < b.size(); ++i) a[s + i] -= f * b[i];
    a.pop_back();
    trim(a);
  }
  return a;
}

std::vector<Poly> sequence(Poly p) {
  trim(p);
  std::vector<Poly> s{p};
  Poly d;
  for (std::size_t i = 1; i < p.size(); ++i) d.push_back(p[i] * static_cast<long>(i));
  trim(d);
  if (d.empty()) return s;
  s.push_back(d);
  for (;;) {
    Poly r = rem(s[s.size() - 2], s.back());
    if (r.empty()) break;
    for (mpq_class& x : r) x = -x;
    s.push_back(r);
  }
  return s;
}

int sign_at(const Poly& p, const mpq_class& x) {
  mpq_class v = 0;
  for (std::size_t i = p.size(); i-- > 0;) v = v * x + p[i];
  return sgn(v);
}

long variations(const std::vector<int>& signs) {
  long v = 0;
  int last = 0;
  for (int s : signs) {
    if (s == 0) continue;
    if (last != 0 && s != last) ++v;
    last = s;
  }
  return v;
}
}  // namespace

long sturm_count(const std::vector<mpq_class>& c, const mpq_class& a, const mpq_class& b) {
  // With multiple roots the sequence ends in g = gcd(p, p'); dividing every member by
  // g multiplies all signs at x by sign g(x), which leaves the variation count alone, so
  // distinct roots are counted as long as a and b are not multiple roots.
  const auto s = sequence(c);
  std::vector<int> sa, sb;
  for (const Poly& p : s) {
    sa.push_back(sign_at(p, a));
    sb.push_back(sign_at(p, b));
  }
  return variations(sa) - variations(sb);
}

long sturm_count_all(const std::vector<mpq_class>& c) {
  const auto s = sequence(c);
  std::vector<int> lo, hi;
  for (const Poly& p : s) {
    const int lead = sgn(p.back());
    hi.push_back(lead);
    lo.push_back((p.size() - 1) % 2 == 0 ? lead : -lead);
  }
  return variations(lo) - variations(hi);
}

}  // namespace snowglobe::testing
