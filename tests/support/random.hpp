#pragma once
// Reproducible randomness for tests: every randomised test takes its seed from here,
// prints it, and can be rerun with SNOWGLOBE_SEED=<seed>. SNOWGLOBE_TEST_SCALE (a
// factor, default 1) scales case counts, e.g. down under the sanitizers.

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

namespace snowglobe::testing {

inline std::uint64_t test_seed(std::uint64_t fallback) {
  const char* s = std::getenv("SNOWGLOBE_SEED");
  const std::uint64_t seed = s ? std::strtoull(s, nullptr, 10) : fallback;
  std::printf("[ seed     ] %llu (rerun with SNOWGLOBE_SEED=%llu)\n",
              static_cast<unsigned long long>(seed), static_cast<unsigned long long>(seed));
  return seed;
}

inline long scaled(long n) {
  const char* s = std::getenv("SNOWGLOBE_TEST_SCALE");
  const double f = s ? std::strtod(s, nullptr) : 1.0;
  const long m = static_cast<long>(static_cast<double>(n) * f);
  return m < 1 ? 1 : m;
}

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : gen_(seed) {}
  double uniform(double lo = 0.0, double hi = 1.0) {
    return std::uniform_real_distribution<double>(lo, hi)(gen_);
  }
  long integer(long lo, long hi) { return std::uniform_int_distribution<long>(lo, hi)(gen_); }
  std::mt19937_64& engine() { return gen_; }

 private:
  std::mt19937_64 gen_;
};

}  // namespace snowglobe::testing
