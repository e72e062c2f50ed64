#include "aippms/search/history_search.hpp"

#include "aippms/search/tree_search.hpp"

namespace aippms {

std::vector<std::unique_ptr<Observation>> make_observations(const Problem& problem, int max_depth) {
  std::vector<std::unique_ptr<Observation>> out;
  out.reserve(static_cast<std::size_t>(max_depth) + 1);
  for (int i = 0; i <= max_depth; ++i) out.push_back(problem.make_observation());
  return out;
}

std::vector<ParamSpec> history_search_parameters(const std::string& exploration_help,
                                                 const std::string& rollout_default, const std::string& rollout_help) {
  std::vector<ParamSpec> p;
  p.push_back(ParamSpec::integer("tree_queries", 100, "simulations (queries) per planning step (the primary budget)")
                  .at_least(1));
  p.push_back(ParamSpec::integer("max_depth", 5,
                                 "depth of tree plus rollout: the problem steps one query may take from the root, "
                                 "the rollout from a new node included")
                  .at_least(1));
  p.push_back(ParamSpec::real("exploration", 1.0, exploration_help).at_least(0));
  p.push_back(ParamSpec::text("rollout", rollout_default, rollout_help));
  p.push_back(max_time_parameter("query"));
  for (auto& spec : preferred_action_parameters()) p.push_back(std::move(spec));
  return p;
}

void read_history_search_settings(const ParamValues& values, HistorySearchSettings& out) {
  out.tree_queries = static_cast<long>(values.integer("tree_queries"));
  out.max_depth = static_cast<int>(values.integer("max_depth"));
  out.exploration = values.real("exploration");
  out.max_time_ms = values.real("max_time_ms");
  out.preferred = preferred_action_prior(values);
}

}  // namespace aippms
