#pragma once
// The belief MDP of the paper: a "state" is a field belief; a transition samples the hidden values the
// action reads from the belief (or takes them from the true world when planning as an oracle), steps
// the problem to get an observation, updates the belief and scores the step with the problem's
// belief-dependent reward. MCTS-DPW plans on it. Not a plugin.
#include <memory>
#include <vector>

#include "aippms/core/problem_interfaces.hpp"

namespace aippms {

class AIPPMS_API BeliefMDP {
 public:
  // UsageError unless the problem is a BeliefMdpModel.
  explicit BeliefMDP(std::shared_ptr<const FieldProblem> problem);

  struct Transition {
    std::shared_ptr<const FieldBelief> next;
    double reward = 0.0;
  };
  // `world`, if given, is the true state (planner_model = oracle): its field is used instead of a sample.
  // Not thread-safe (scratch buffers); make one BeliefMDP per planner.
  Transition step(const FieldBelief& belief, Action action, Rng& rng, const FieldState* world = nullptr);
  const FieldProblem& problem() const { return *problem_; }
  const BeliefMdpModel& model() const { return *model_; }
  double discount() const { return problem_->discount(); }

 private:
  std::shared_ptr<const FieldProblem> problem_;
  const BeliefMdpModel* model_;
  FieldState scratch_state_;
  FieldObservation scratch_observation_;
  std::vector<int> locations_;
  std::vector<double> values_;
};

}  // namespace aippms
