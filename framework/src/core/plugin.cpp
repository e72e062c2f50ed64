#include "aippms/core/plugin.hpp"

namespace aippms {

const char* to_string(PluginKind kind) {
  switch (kind) {
    case PluginKind::problem: return "problem";
    case PluginKind::belief: return "belief";
    case PluginKind::solver: return "solver";
    case PluginKind::rollout: return "rollout";
  }
  return "?";
}

}  // namespace aippms
