#pragma once
// Sturm sequences over Q (gmpxx), written independently of solver/: the root-counting
// oracle for the root isolation tests.

#include <vector>

#include <gmpxx.h>

namespace snowglobe::testing {

// Number of distinct real roots of sum c[i] x^i in the half-open interval (a, b].
long sturm_count(const std::vector<mpq_class>& c, const mpq_class& a, const mpq_class& b);
// Number of distinct real roots.
long sturm_count_all(const std::vector<mpq_class>& c);

}  // namespace snowglobe::testing
