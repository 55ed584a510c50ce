#pragma once
// Insertion orders with locality: a Hilbert-curve sort, and BRIO (biased randomized
// insertion order, Amenta–Choi–Rote 2003): random rounds of doubling size, each round
// sorted along the Hilbert curve, so that insertion is both randomized (expected
// cavity sizes stay O(1)) and local (the previous vertex is a good walk hint).

#include <cstdint>
#include <span>
#include <vector>

namespace snowglobe::core {

// The Hilbert index of each point on a 2^21 grid over the bounding box (63-bit keys).
std::vector<std::uint64_t> hilbert_keys(std::span<const double> xyz);

// Indices 0..n-1 of the n = xyz.size() / 3 points in BRIO order: a seeded shuffle cut
// into rounds of sizes ..., n/8, n/4, n/2 (the first at least min_round), each sorted by
// Hilbert key; the identity for n <= 64. Deterministic for a given seed. O(n log n).
std::vector<std::uint32_t> brio_order(std::span<const double> xyz, std::uint64_t seed = 0x5eed,
                                      std::size_t min_round = 1000);

}  // namespace snowglobe::core
