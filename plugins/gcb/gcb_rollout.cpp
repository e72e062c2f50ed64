// `gcb`: the generalised cost-benefit rollout policy (Choudhury et al. 2020), used by POMCP-GCB and
// POMCPOW. What it computes is described in gcb_policy.hpp.
#include <memory>

#include "aippms/core/descriptors.hpp"
#include "aippms/core/plugin.hpp"
#include "gcb_policy.hpp"

namespace {

aippms::PluginDescriptor describe() {
  return aippms::rollout_descriptor(
      "gcb",
      "rollout policy: generalised cost-benefit, a feasible action drawn with probability proportional to "
      "exp(utility / cost) (expected reward or information gain under the belief carried along the rollout)",
      {
          aippms::ParamSpec::real("lambda", 1.0,
                                  "weight of expected reward against information gain; the paper uses 1.0 on ISRS "
                                  "and 0.5 on the rover")
              .at_least(0.0),
      },
      aippms::Requirements{.field_problem = true, .field_belief = true},
      [](const aippms::ParamValues& values) { return std::make_shared<aippms::gcb::GcbPolicy>(values.real("lambda")); });
}

}  // namespace

AIPPMS_PLUGIN(describe)
