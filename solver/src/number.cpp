#include <snowglobe/solver/number.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace snowglobe::solver {

Rational to_rational(double x) {
  mpq_t q;
  mpq_init(q);
  mpq_set_d(q, x);  // exact for finite doubles
  Rational r(q);
  mpq_clear(q);
  return r;
}

namespace {
double mpq_to_double(const Rational& x, mpfr_rnd_t rnd) {
  mpfr_t f;
  mpfr_init2(f, 53);
  mpfr_set_q(f, x.backend().data(), rnd);
  const double d = mpfr_get_d(f, rnd);
  mpfr_clear(f);
  return d;
}
}  // namespace

double to_double(const Rational& x) { return mpq_to_double(x, MPFR_RNDN); }
double to_double_down(const Rational& x) { return mpq_to_double(x, MPFR_RNDD); }
double to_double_up(const Rational& x) { return mpq_to_double(x, MPFR_RNDU); }
int sign(const Rational& x) { return x.sign(); }
int sign(const Integer& x) { return x.sign(); }

// MpfrInterval ------------------------------------------------------------------------

MpfrInterval::MpfrInterval(mpfr_prec_t precision) {
  mpfr_init2(lo_, precision);
  mpfr_init2(hi_, precision);
  mpfr_set_zero(lo_, 1);
  mpfr_set_zero(hi_, 1);
}
MpfrInterval::MpfrInterval(const Rational& x, mpfr_prec_t precision) {
  mpfr_init2(lo_, precision);
  mpfr_init2(hi_, precision);
  mpfr_set_q(lo_, x.backend().data(), MPFR_RNDD);
  mpfr_set_q(hi_, x.backend().data(), MPFR_RNDU);
}
MpfrInterval::MpfrInterval(double x, mpfr_prec_t precision) {
  mpfr_init2(lo_, precision);
  mpfr_init2(hi_, precision);
  mpfr_set_d(lo_, x, MPFR_RNDD);
  mpfr_set_d(hi_, x, MPFR_RNDU);
}
MpfrInterval::MpfrInterval(const MpfrInterval& o) {
  mpfr_init2(lo_, mpfr_get_prec(o.lo_));
  mpfr_init2(hi_, mpfr_get_prec(o.hi_));
  mpfr_set(lo_, o.lo_, MPFR_RNDD);
  mpfr_set(hi_, o.hi_, MPFR_RNDU);
}
MpfrInterval& MpfrInterval::operator=(const MpfrInterval& o) {
  if (this != &o) {
    mpfr_set_prec(lo_, mpfr_get_prec(o.lo_));
    mpfr_set_prec(hi_, mpfr_get_prec(o.hi_));
    mpfr_set(lo_, o.lo_, MPFR_RNDD);
    mpfr_set(hi_, o.hi_, MPFR_RNDU);
  }
  return *this;
}
MpfrInterval::~MpfrInterval() {
  mpfr_clear(lo_);
  mpfr_clear(hi_);
}
int MpfrInterval::certain_sign() const noexcept {
  if (mpfr_sgn(lo_) > 0) return 1;
  if (mpfr_sgn(hi_) < 0) return -1;
  return 0;
}
double MpfrInterval::lo_double() const { return mpfr_get_d(lo_, MPFR_RNDD); }
double MpfrInterval::hi_double() const { return mpfr_get_d(hi_, MPFR_RNDU); }
bool MpfrInterval::contains(const Rational& x) const {
  return mpfr_cmp_q(lo_, x.backend().data()) <= 0 && mpfr_cmp_q(hi_, x.backend().data()) >= 0;
}

MpfrInterval operator+(const MpfrInterval& a, const MpfrInterval& b) {
  MpfrInterval r(std::max(a.precision(), b.precision()));
  mpfr_add(r.lo_, a.lo_, b.lo_, MPFR_RNDD);
  mpfr_add(r.hi_, a.hi_, b.hi_, MPFR_RNDU);
  return r;
}
MpfrInterval operator-(const MpfrInterval& a, const MpfrInterval& b) {
  MpfrInterval r(std::max(a.precision(), b.precision()));
  mpfr_sub(r.lo_, a.lo_, b.hi_, MPFR_RNDD);
  mpfr_sub(r.hi_, a.hi_, b.lo_, MPFR_RNDU);
  return r;
}
MpfrInterval operator*(const MpfrInterval& a, const MpfrInterval& b) {
  const mpfr_prec_t prec = std::max(a.precision(), b.precision());
  MpfrInterval r(prec);
  mpfr_t t;
  mpfr_init2(t, prec);
  const mpfr_srcptr xs[2] = {a.lo_, a.hi_}, ys[2] = {b.lo_, b.hi_};
  bool first = true;
  for (auto x : xs)
    for (auto y : ys) {
      mpfr_mul(t, x, y, MPFR_RNDD);
      if (first || mpfr_cmp(t, r.lo_) < 0) mpfr_set(r.lo_, t, MPFR_RNDD);
      mpfr_mul(t, x, y, MPFR_RNDU);
      if (first || mpfr_cmp(t, r.hi_) > 0) mpfr_set(r.hi_, t, MPFR_RNDU);
      first = false;
    }
  mpfr_clear(t);
  return r;
}
MpfrInterval sqrt(const MpfrInterval& a) {
  MpfrInterval r(a.precision());
  if (mpfr_sgn(a.lo_) > 0) mpfr_sqrt(r.lo_, a.lo_, MPFR_RNDD);
  else mpfr_set_zero(r.lo_, 1);
  if (mpfr_sgn(a.hi_) > 0) mpfr_sqrt(r.hi_, a.hi_, MPFR_RNDU);
  else mpfr_set_zero(r.hi_, 1);
  return r;
}

}  // namespace snowglobe::solver
