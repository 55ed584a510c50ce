#pragma once
// Per-thread counters of how often the predicates left their fast filter. Only the
// slow paths increment them, so the filters stay free; callers count their own calls
// to get shares. Reset with reset_predicate_stats() before a measured section.

#include <cstdint>

namespace snowglobe::predicates {

struct PredicateStats {
  std::uint64_t orient2d_adaptive = 0;  // left stage A
  std::uint64_t orient3d_adaptive = 0;
  std::uint64_t incircle_adaptive = 0;
  std::uint64_t insphere_adaptive = 0;
  std::uint64_t exact_stage = 0;        // reached stage D (full exact expansion)
  std::uint64_t perturbed = 0;          // the unperturbed sign was 0: SoS decided
};

// This thread's counters.
PredicateStats& predicate_stats() noexcept;
inline void reset_predicate_stats() noexcept { predicate_stats() = PredicateStats{}; }

}  // namespace snowglobe::predicates
