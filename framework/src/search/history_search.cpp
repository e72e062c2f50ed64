#include "aippms/search/history_search.hpp"

#include "aippms/search/tree_search.hpp"

namespace aippms {

std::vector<std::unique_ptr<Observation>> make_observations(const Problem& problem, int max_depth) {
  std::vector<std::unique_ptr<Observation>> out;
  out.reserve(static_cast<std::size_t>(max_depth) + 1);
  for (int i = 0; i <= max_depth; ++i) out.push_back(problem.make_observation());
  return out;
}

}  // namespace aippms
