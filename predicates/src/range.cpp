#include <snowglobe/predicates/range.hpp>

#include <cstdio>

namespace snowglobe::predicates {

namespace {
std::string describe(double value, std::size_t point_index, int axis) {
  char buf[200];
  std::snprintf(buf, sizeof buf,
                "coordinate %c of point %zu is %.17g: the exact predicates need finite "
                "coordinates that are 0 or of magnitude in [2^%d, 2^%d]",
                "xyz"[axis < 0 || axis > 2 ? 0 : axis], point_index, value, kMinExponent,
                kMaxExponent);
  return buf;
}
}  // namespace

CoordinateOutOfRange::CoordinateOutOfRange(double value, std::size_t point_index, int axis)
    : std::domain_error(describe(value, point_index, axis)),
      value_(value), point_index_(point_index), axis_(axis) {}

void validate_point(const double* p, std::size_t point_index) {
  for (int axis = 0; axis < 3; ++axis)
    if (!is_admissible(p[axis])) throw CoordinateOutOfRange(p[axis], point_index, axis);
}

}  // namespace snowglobe::predicates
