#pragma once
// The opt-in interfaces of a problem under test (core/problem_interfaces.hpp), for tests that call their
// functions directly: a test fails with the missing capability named rather than dereferencing null.
#include "aippms/core/problem_interfaces.hpp"

namespace aippms {  // not aippms::test: tests of both namespaces use them

inline const BeliefMdpModel& belief_mdp(const Problem& problem) {
  return require_problem_interface<BeliefMdpModel>(problem, "the test");
}
inline const DiscreteField& discrete_field(const Problem& problem) {
  return require_problem_interface<DiscreteField>(problem, "the test");
}
inline const PerfectInformation& perfect_information(const Problem& problem) {
  return require_problem_interface<PerfectInformation>(problem, "the test");
}
inline const GridSweep& grid_sweep(const Problem& problem) {
  return require_problem_interface<GridSweep>(problem, "the test");
}
inline const FigureHints& figure_hints(const Problem& problem) {
  const FigureHints* hints = problem_interface<FigureHints>(problem);
  if (!hints) throw Error("the test: problem '" + problem.name() + "' gives no figure hints");
  return *hints;
}

}  // namespace aippms
