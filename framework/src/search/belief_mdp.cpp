#include "aippms/search/belief_mdp.hpp"

#include <limits>

namespace aippms {

BeliefMDP::BeliefMDP(std::shared_ptr<const FieldProblem> problem)
    : problem_(std::move(problem)), model_(&require_problem_interface<BeliefMdpModel>(*problem_, "the belief MDP")) {
  scratch_state_.field.assign(problem_->graph().size(), std::numeric_limits<double>::quiet_NaN());
}

BeliefMDP::Transition BeliefMDP::step(const FieldBelief& belief, Action action, Rng& rng, const FieldState* world) {
  const AgentState& agent = belief.agent();
  model_->observed_locations(agent, action, locations_);
  // Only the values this action reads are drawn: a joint draw over the whole field would cost a
  // factorisation of the full posterior covariance per transition.
  auto& field = scratch_state_.field;
  if (world) {
    for (int v : locations_) field[v] = world->field[v];
  } else {
    values_.resize(locations_.size());
    belief.sample_field(locations_, rng, values_);
    problem_->field_from_sample(locations_, values_);
    for (std::size_t i = 0; i < locations_.size(); ++i) field[locations_[i]] = values_[i];
  }
  scratch_state_.agent = agent;
  problem_->step(scratch_state_, action, rng, scratch_observation_);
  for (int v : locations_) field[v] = std::numeric_limits<double>::quiet_NaN();
  auto next = belief.conditioned(scratch_state_.agent, scratch_observation_.measurements);
  const double reward = model_->belief_reward(belief, action, *next);
  return {std::move(next), reward};
}

}  // namespace aippms
