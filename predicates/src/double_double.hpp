#pragma once
// Double-double values (hi + lo, about 106 bits) for the intermediate filter stages of
// orient3d and insphere. Errors per operation for normalised inputs (|lo| <= eps |hi|,
// which every result here satisfies after its final Two-Sum):
//   add: <= 4 eps² (|a| + |b|);  times a double: <= 3 eps² |a||b|;
//   times a double-double: <= 8 eps² |a||b| (the neglected lo * lo included).
// An evaluator also records whether every operand had lo == 0. Then every operation
// was exact (each error-free transform returned a zero error), so the result is the
// exact value: for integer grids and other exactly representable configurations the
// sign is known without expansions.
#include <snowglobe/predicates/expansion.hpp>

#include <cmath>
#include <initializer_list>

namespace snowglobe::predicates::detail {

struct DD {
  double hi, lo;
};

class DDEval {
 public:
  bool exact() const noexcept { return exact_; }

  DD product(double a, double b) noexcept {
    DD r;
    expansion::two_product(a, b, r.hi, r.lo);
    return r;
  }
  DD add(DD a, DD b) noexcept {
    exact_ &= (a.lo == 0.0) & (b.lo == 0.0);
    double s, e;
    expansion::two_sum(a.hi, b.hi, s, e);
    e += a.lo;
    e += b.lo;
    return normalize(s, e);
  }
  DD sub(DD a, DD b) noexcept { return add(a, {-b.hi, -b.lo}); }
  DD mul(DD a, double b) noexcept {
    exact_ &= a.lo == 0.0;
    double p, e;
    expansion::two_product(a.hi, b, p, e);
    e += a.lo * b;
    return normalize(p, e);
  }
  DD mul(DD a, DD b) noexcept {
    exact_ &= (a.lo == 0.0) & (b.lo == 0.0);
    double p, e;
    expansion::two_product(a.hi, b.hi, p, e);
    e += a.hi * b.lo + a.lo * b.hi;
    return normalize(p, e);
  }

 private:
  static DD normalize(double hi, double lo) noexcept {
    DD r;
    expansion::two_sum(hi, lo, r.hi, r.lo);
    return r;
  }
  bool exact_ = true;
};

// Whether every value is an integer of magnitude at most 2^9. For such differences every
// product and partial sum in the stage-A evaluation of orient3d (degree 3) and insphere
// (degree 5, at most 24 terms: below 24 * 2^45 < 2^53) is an integer below 2^53, hence
// exact: the stage-A determinant is the exact value. Integer grids take this path.
inline bool small_integers(std::initializer_list<double> values) noexcept {
  bool ok = true;
  for (double v : values) ok &= (std::fabs(v) <= 512.0) & (v == std::nearbyint(v));
  return ok;
}

// The sign of a normalised double-double.
inline Sign dd_sign(DD x) noexcept {
  return x.hi != 0.0 ? predicates::sign_of(x.hi) : predicates::sign_of(x.lo);
}

}  // namespace snowglobe::predicates::detail
