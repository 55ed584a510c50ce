#include <snowglobe/predicates/expansion.hpp>

#include <cfloat>
#include <algorithm>
#include <cstdlib>

static_assert(FLT_EVAL_METHOD == 0, "expansion arithmetic needs double evaluation without excess precision");

namespace snowglobe::predicates::expansion {

int two_products_diff(double a, double b, double c, double d, double* h) noexcept {
  double p1, p0, q1, q0;
  two_product(a, b, p1, p0);
  two_product(c, d, q1, q0);
  const double e[2] = {p0, p1};
  const double f[2] = {-q0, -q1};
  int elen = 0, flen = 0;
  double ez[2], fz[2];
  for (int i = 0; i < 2; ++i) {
    if (e[i] != 0.0) ez[elen++] = e[i];
    if (f[i] != 0.0) fz[flen++] = f[i];
  }
  return sum(elen, ez, flen, fz, h);
}

// Merge e and f by increasing magnitude, then run a Two-Sum chain through the merged
// sequence (Shewchuk's Fast-Expansion-Sum with Two-Sum in place of the first
// Fast-Two-Sum, which computes the same values). Nonoverlapping output under
// round-to-even; zero components are dropped. Written without data-dependent
// branches (selects and conditional increments): the merge order and the zero tests
// are unpredictable, and mispredictions used to dominate the exact stages.
int sum(int elen, const double* e, int flen, const double* f, double* h) noexcept {
  if (elen == 0) {
    std::copy(f, f + flen, h);
    return flen;
  }
  if (flen == 0) {
    std::copy(e, e + elen, h);
    return elen;
  }
  int i = 0, j = 0, out = 0;
  double q;
  {
    const bool take_e = std::fabs(e[0]) < std::fabs(f[0]);
    q = take_e ? e[0] : f[0];
    i += take_e;
    j += !take_e;
  }
  auto absorb = [&](double g) {  // Two-Sum g into q, keeping a nonzero roundoff
    double qn, hh;
    two_sum(q, g, qn, hh);
    h[out] = hh;
    out += hh != 0.0;
    q = qn;
  };
  while (i < elen && j < flen) {
    const double a = e[i], b = f[j];
    const bool take_e = std::fabs(a) < std::fabs(b);
    i += take_e;
    j += !take_e;
    absorb(take_e ? a : b);
  }
  for (; i < elen; ++i) absorb(e[i]);
  for (; j < flen; ++j) absorb(f[j]);
  h[out] = q;
  return out + (q != 0.0);
}

// Shewchuk's Scale-Expansion with zero elimination (branch-free, as sum()).
int scale(int elen, const double* e, double b, double* h) noexcept {
  if (elen == 0 || b == 0.0) return 0;
  int out = 0;
  double q, hh;
  two_product(e[0], b, q, hh);
  h[out] = hh;
  out += hh != 0.0;
  for (int i = 1; i < elen; ++i) {
    double p1, p0, s;
    two_product(e[i], b, p1, p0);
    two_sum(q, p0, s, hh);
    h[out] = hh;
    out += hh != 0.0;
    fast_two_sum(p1, s, q, hh);
    h[out] = hh;
    out += hh != 0.0;
  }
  h[out] = q;
  return out + (q != 0.0);
}

int compress(int elen, double* e) noexcept {
  if (elen <= 1) return elen;
  // Top-down pass: accumulate from the largest component, keep what cannot merge.
  int bottom = elen - 1;
  double q = e[bottom];
  for (int i = elen - 2; i >= 0; --i) {
    double qn, small;
    fast_two_sum(q, e[i], qn, small);
    const bool keep = small != 0.0;
    e[bottom] = qn;
    bottom -= keep;
    q = keep ? small : qn;
  }
  e[bottom] = q;
  // Bottom-up pass: push roundoff down, emitting components from the smallest.
  int top = 0;
  for (int i = bottom + 1; i < elen; ++i) {
    double qn, small;
    fast_two_sum(e[i], q, qn, small);
    e[top] = small;
    top += small != 0.0;
    q = qn;
  }
  e[top] = q;
  return top + (q != 0.0);
}

double estimate(int elen, const double* e) noexcept {
  double s = 0.0;
  for (int i = 0; i < elen; ++i) s += e[i];
  return s;
}

Expansion Expansion::difference(double a, double b) {
  Expansion r;
  double x, y;
  two_diff(a, b, x, y);
  if (y != 0.0) r.c_.push_back(y);
  if (x != 0.0) r.c_.push_back(x);
  return r;
}

Expansion operator+(const Expansion& a, const Expansion& b) {
  Expansion r;
  r.c_.resize(a.c_.size() + b.c_.size());
  r.c_.resize(sum(a.size(), a.c_.data(), b.size(), b.c_.data(), r.c_.data()));
  return r;
}

Expansion operator-(const Expansion& a, const Expansion& b) { return a + (-b); }

Expansion operator*(const Expansion& a, const Expansion& b) {
  Expansion acc;
  for (double bj : b.c_) {
    Expansion term;
    term.c_.assign(2 * a.c_.size(), 0.0);
    term.c_.resize(scale(a.size(), a.c_.data(), bj, term.c_.data()));
    acc = acc + term;
  }
  return acc;
}

}  // namespace snowglobe::predicates::expansion
