#pragma once
// What a belief model keeps per problem instance (the discrete belief's layout, the GP belief's prior): the
// value made for the last problem it was asked about. The model is made once per trial and asked for one
// initial belief, but a solver may ask again (a root re-initialised per planning step, say).
#include <memory>
#include <mutex>

namespace aippms {

template <class Problem, class Value>
class LastProblemCache {
 public:
  // The value for `problem`: the kept one if it was made for this problem, else make(*problem), kept.
  // Problems are compared by owner, not by address: a freed problem's address may be reused by a new one.
  template <class Make>
  std::shared_ptr<const Value> get(const std::shared_ptr<const Problem>& problem, Make&& make) {
    {
      std::lock_guard lock(mutex_);
      if (!problem_.expired() && !problem_.owner_before(problem) && !problem.owner_before(problem_)) return value_;
    }
    std::shared_ptr<const Value> value = make(*problem);
    std::lock_guard lock(mutex_);
    problem_ = problem;
    value_ = value;
    return value;
  }

 private:
  std::mutex mutex_;
  std::weak_ptr<const Problem> problem_;
  std::shared_ptr<const Value> value_;
};

}  // namespace aippms
