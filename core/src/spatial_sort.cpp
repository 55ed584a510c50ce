#include <snowglobe/core/spatial_sort.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

namespace snowglobe::core {

namespace {
constexpr int kBits = 21;

// Skilling's transform ("Programming the Hilbert curve", 2004): grid coordinates to the
// transposed Hilbert index, whose interleaved bits are the curve position.
std::uint64_t hilbert_index(std::uint32_t x[3]) {
  for (std::uint32_t q = 1u << (kBits - 1); q > 1; q >>= 1) {
    const std::uint32_t p = q - 1;
    for (int i = 0; i < 3; ++i) {
      if (x[i] & q) {
        x[0] ^= p;
      } else {
        const std::uint32_t t = (x[0] ^ x[i]) & p;
        x[0] ^= t;
        x[i] ^= t;
      }
    }
  }
  for (int i = 1; i < 3; ++i) x[i] ^= x[i - 1];
  std::uint32_t t = 0;
  for (std::uint32_t q = 1u << (kBits - 1); q > 1; q >>= 1)
    if (x[2] & q) t ^= q - 1;
  for (int i = 0; i < 3; ++i) x[i] ^= t;
  std::uint64_t key = 0;
  for (int b = kBits - 1; b >= 0; --b)
    for (int i = 0; i < 3; ++i) key = (key << 1) | ((x[i] >> b) & 1u);
  return key;
}
}  // namespace

std::vector<std::uint64_t> hilbert_keys(std::span<const double> xyz) {
  const std::size_t n = xyz.size() / 3;
  std::vector<std::uint64_t> keys(n);
  if (n == 0) return keys;
  double lo[3], hi[3];
  for (int k = 0; k < 3; ++k) lo[k] = hi[k] = xyz[k];
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], xyz[3 * i + k]);
      hi[k] = std::max(hi[k], xyz[3 * i + k]);
    }
  // One scale for all axes keeps the curve's cells cubes.
  const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
  const double cells = static_cast<double>((1u << kBits) - 1);
  const double scale = extent > 0 ? cells / extent : 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    std::uint32_t g[3];
    for (int k = 0; k < 3; ++k) {
      const double c = std::floor((xyz[3 * i + k] - lo[k]) * scale);
      g[k] = static_cast<std::uint32_t>(std::clamp(c, 0.0, cells));
    }
    keys[i] = hilbert_index(g);
  }
  return keys;
}

std::vector<std::uint32_t> brio_order(std::span<const double> xyz, std::uint64_t seed,
                                      std::size_t min_round) {
  const std::size_t n = xyz.size() / 3;
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  // A handful of points (a removal's link) gains nothing from sorting.
  if (n <= 64) return order;
  std::mt19937_64 rng(seed);
  std::shuffle(order.begin(), order.end(), rng);
  const std::vector<std::uint64_t> keys = hilbert_keys(xyz);
  auto by_key = [&](std::uint32_t a, std::uint32_t b) {
    return keys[a] != keys[b] ? keys[a] < keys[b] : a < b;
  };
  // Rounds from the back: the last half, the quarter before it, ...
  std::size_t end = n;
  while (end > 0) {
    const std::size_t begin = end <= min_round ? 0 : end - end / 2;
    std::sort(order.begin() + static_cast<std::ptrdiff_t>(begin),
              order.begin() + static_cast<std::ptrdiff_t>(end), by_key);
    end = begin;
  }
  return order;
}

}  // namespace snowglobe::core
