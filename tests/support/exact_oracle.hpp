#pragma once
// Exact rational oracles (GMP) for the predicates: the independent reference the tests
// compare against. Doubles convert to mpq_class exactly. Slow; tests only.

#include <cstdint>
#include <gmpxx.h>

#include <snowglobe/predicates/sign.hpp>

namespace snowglobe::testing {

using predicates::Sign;

Sign oracle_orient2d(const double* a, const double* b, const double* c);
Sign oracle_orient3d(const double* a, const double* b, const double* c, const double* d);
Sign oracle_incircle(const double* a, const double* b, const double* c, const double* d);
Sign oracle_insphere(const double* a, const double* b, const double* c, const double* d,
                     const double* e);

// The perturbed signs, computed independently of predicates/: the determinant of
// [1 x y z (w)] + E is expanded by the Leibniz formula into a polynomial in the
// infinitesimals (one bit per perturbed entry, numbered as documented in
// perturbation.hpp) and the sign of its most significant nonzero coefficient returned.
Sign oracle_orient3d_sos(const double* const pts[4], const std::uint32_t ids[4]);
Sign oracle_insphere_sos(const double* const pts[5], const std::uint32_t ids[5]);

}  // namespace snowglobe::testing
