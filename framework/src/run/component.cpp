#include "aippms/run/component.hpp"

#include <fmt/format.h>

#include "aippms/core/error.hpp"

namespace aippms {

const std::string& Component::origin(const std::string& key) const {
  static const std::string fallback = "default";
  const auto it = origins.find(key);
  return it == origins.end() ? fallback : it->second;
}

std::vector<const Component*> RunConfiguration::selected() const {
  std::vector<const Component*> out{&problem, &belief, &solver};
  if (rollout) out.push_back(&*rollout);
  return out;
}

std::string RunConfiguration::label() const {
  std::string s = problem.name() + "+" + belief.name() + "+" + solver.name();
  if (rollout) s += "(" + rollout->name() + ")";
  return s;
}

}  // namespace aippms

namespace aippms {

void rethrow_from_plugin(const std::string& plugin, const char* operation) {
  try {
    throw;
  } catch (const UsageError& e) {
    const std::string what = e.what();
    // Plugins usually name themselves already (parameter errors do); don't say it twice.
    if (what.rfind(plugin + ":", 0) == 0) throw;
    throw UsageError(fmt::format("{}: {}", plugin, what));
  } catch (const PluginError&) {
    throw;
  } catch (const std::exception& e) {
    throw PluginError(fmt::format("plugin '{}' failed in {}: {}", plugin, operation, e.what()));
  } catch (...) {
    throw PluginError(fmt::format("plugin '{}' failed in {}: unknown exception", plugin, operation));
  }
}

namespace {
template <class Factory>
const Factory& factory_of(const Component& c, const Factory& factory, PluginKind kind) {
  if (!factory || c.plugin->descriptor.kind != kind)
    throw PluginError(fmt::format("plugin '{}' declares kind {} but has no {} factory", c.name(),
                                  to_string(c.plugin->descriptor.kind), to_string(kind)));
  return factory;
}
}  // namespace

std::shared_ptr<Problem> make_problem(const Component& c, std::uint64_t instance_seed) {
  const auto& f = factory_of(c, c.plugin->descriptor.create_problem, PluginKind::problem);
  return call_plugin(c.name(), "create", [&] { return f(c.values, instance_seed); });
}
std::shared_ptr<BeliefModel> make_belief_model(const Component& c) {
  const auto& f = factory_of(c, c.plugin->descriptor.create_belief, PluginKind::belief);
  return call_plugin(c.name(), "create", [&] { return f(c.values); });
}
std::shared_ptr<Solver> make_solver(const Component& c) {
  const auto& f = factory_of(c, c.plugin->descriptor.create_solver, PluginKind::solver);
  return call_plugin(c.name(), "create", [&] { return f(c.values); });
}
std::shared_ptr<RolloutPolicy> make_rollout(const Component& c) {
  const auto& f = factory_of(c, c.plugin->descriptor.create_rollout, PluginKind::rollout);
  return call_plugin(c.name(), "create", [&] { return f(c.values); });
}

}  // namespace aippms
