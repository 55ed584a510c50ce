#include <snowglobe/predicates/stats.hpp>

namespace snowglobe::predicates {

PredicateStats& predicate_stats() noexcept {
  thread_local PredicateStats stats;
  return stats;
}

}  // namespace snowglobe::predicates
