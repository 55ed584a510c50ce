#pragma once
// The coordinate range in which every predicate of this module is exact.
//
// A coordinate is admissible when it is finite and either 0 or of magnitude in
// [2^kMinExponent, 2^kMaxExponent] = [2^-140, 2^180] (about 7.2e-43 to 1.5e54).
// Why these ends: every admissible double is an integer multiple of q = 2^-192, so a
// nonzero product of k differences of admissible coordinates, and every component of
// the exact expansions built from them, is a multiple of q^k with magnitude >= q^k.
// insphere has degree 5 (q^5 = 2^-960), so nothing underflows and every rounding is
// relative, as the error bounds assume; at the top, degree-5 terms stay below 2^930,
// so nothing overflows. Outside this range a predicate may return a wrong sign, which
// is why input readers call validate_point().

#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>

namespace snowglobe::predicates {

inline constexpr int kMinExponent = -140;
inline constexpr int kMaxExponent = 180;
inline const double kMinMagnitude = std::ldexp(1.0, kMinExponent);
inline const double kMaxMagnitude = std::ldexp(1.0, kMaxExponent);

// True when x is finite and 0 or inside [kMinMagnitude, kMaxMagnitude] in magnitude.
inline bool is_admissible(double x) noexcept {
  if (x == 0.0) return true;
  const double a = std::fabs(x);
  return a >= kMinMagnitude && a <= kMaxMagnitude;  // false for NaN and infinities
}

// Thrown for a coordinate the predicates cannot decide exactly. The message names the
// value, the point index and the coordinate axis.
class CoordinateOutOfRange : public std::domain_error {
 public:
  CoordinateOutOfRange(double value, std::size_t point_index, int axis);
  double value() const noexcept { return value_; }
  std::size_t point_index() const noexcept { return point_index_; }
  int axis() const noexcept { return axis_; }

 private:
  double value_;
  std::size_t point_index_;
  int axis_;
};

// Throws CoordinateOutOfRange unless all three coordinates of p are admissible.
// point_index only labels the message. O(1).
void validate_point(const double* p, std::size_t point_index);

}  // namespace snowglobe::predicates
