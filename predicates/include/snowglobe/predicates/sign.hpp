#pragma once
// The result type of every predicate: a sign, never a magnitude. Predicates answer
// "which side", exactly; anything that needs a number is a construction and lives
// elsewhere (refine/ geometry), named as approximate.

namespace snowglobe::predicates {

enum class Sign : int { Negative = -1, Zero = 0, Positive = 1 };

constexpr Sign operator-(Sign s) noexcept { return static_cast<Sign>(-static_cast<int>(s)); }
constexpr Sign operator*(Sign a, Sign b) noexcept {
  return static_cast<Sign>(static_cast<int>(a) * static_cast<int>(b));
}
constexpr int to_int(Sign s) noexcept { return static_cast<int>(s); }

// Branch-free: signs of random inputs are unpredictable, and a mispredicted branch
// costs more than the whole filtered predicate.
constexpr Sign sign_of(double x) noexcept {
  return static_cast<Sign>(static_cast<int>(x > 0.0) - static_cast<int>(x < 0.0));
}

}  // namespace snowglobe::predicates
