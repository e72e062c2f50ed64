#include "aippms/configuration.hpp"

#include <fmt/format.h>

#include "aippms/error.hpp"

namespace aippms {

Setting parse_setting(const std::string& text, const std::string& origin) {
  const auto equals = text.find('=');
  if (equals == std::string::npos || equals == 0)
    throw UsageError(fmt::format("{} '{}': expected key=value or component.key=value", origin, text));
  std::string key = text.substr(0, equals);
  Setting setting;
  setting.value = text.substr(equals + 1);
  setting.origin = origin;
  if (const auto dot = key.find('.'); dot != std::string::npos) {
    setting.component = key.substr(0, dot);
    key = key.substr(dot + 1);
    if (setting.component.empty() || key.empty())
      throw UsageError(fmt::format("{} '{}': expected key=value or component.key=value", origin, text));
  }
  setting.key = key;
  return setting;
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

namespace {

const ParamSpec* find_spec(const Component& component, const std::string& key) {
  for (const auto& spec : component.plugin->descriptor.parameters)
    if (spec.name == key) return &spec;
  return nullptr;
}

void apply(Component& component, const ParamSpec& spec, const Setting& setting) {
  const std::string& name = component.name();
  try {
    ParamValue value = setting.from_text ? spec.parse(name, std::get<std::string>(setting.value))
                                         : spec.check(name, setting.value);
    component.values.set(spec.name, std::move(value));
  } catch (const UsageError& e) {
    // A value from a file says where it came from; one from the command line needs no such prefix.
    if (setting.origin.find(':') == std::string::npos) throw;
    throw UsageError(fmt::format("{}: {}", setting.origin, e.what()));
  }
}

Component select(const Registry& registry, const std::string& name, PluginKind kind) {
  const PluginRecord& record = registry.require(name, kind);
  return Component{&record, ParamValues(record.descriptor.parameters)};
}

void check_requirements(const RunConfiguration& config) {
  const auto& needs = config.solver.plugin->descriptor.requirements;
  const auto& has = config.problem.plugin->descriptor.capabilities;
  const std::string& solver = config.solver.name();
  const std::string& problem = config.problem.name();
  auto refuse = [&](const char* why) {
    throw UsageError(fmt::format("solver '{}' cannot run on problem '{}': {}", solver, problem, why));
  };
  if (needs.field_problem && !has.field) refuse("it needs a field problem (location graph + hidden field)");
  if (needs.belief_reward && !has.belief_reward) refuse("the problem defines no belief-dependent reward");
  if (needs.observation_likelihood && !has.observation_likelihood) refuse("the problem defines no observation likelihood");
  if (needs.sweep && !has.sweep)
    refuse("it sweeps a grid from the bottom-left to a goal at the top-right, and this problem has no such sweep");
}

}  // namespace

RunConfiguration resolve_configuration(const Registry& registry, const std::string& problem,
                                       const std::string& belief, const std::string& solver,
                                       const std::vector<Setting>& settings) {
  RunConfiguration config{select(registry, problem, PluginKind::problem), select(registry, belief, PluginKind::belief),
                          select(registry, solver, PluginKind::solver), std::nullopt};
  check_requirements(config);

  // The solver's `rollout` parameter names a plugin, so apply it first: it decides which rollout is selected.
  std::vector<bool> applied(settings.size(), false);
  if (const ParamSpec* rollout_spec = find_spec(config.solver, "rollout")) {
    for (std::size_t i = 0; i < settings.size(); ++i) {
      const auto& s = settings[i];
      if (s.key == "rollout" && (s.component.empty() || s.component == solver)) {
        apply(config.solver, *rollout_spec, s);
        applied[i] = true;
      }
    }
    config.rollout = select(registry, config.solver.values.text("rollout"), PluginKind::rollout);
  }

  for (std::size_t i = 0; i < settings.size(); ++i) {
    if (applied[i]) continue;
    const auto& s = settings[i];
    std::vector<Component*> components{&config.problem, &config.belief, &config.solver};
    if (config.rollout) components.push_back(&*config.rollout);
    std::vector<std::string> names;
    for (auto* c : components) names.push_back(c->name());
    if (!s.component.empty()) {
      Component* target = nullptr;
      for (auto* c : components)
        if (c->name() == s.component) target = c;
      if (!target)
        throw UsageError(fmt::format("{}: '{}.{}' names component '{}', which is not selected (selected: {})", s.origin,
                                     s.component, s.key, s.component, fmt::join(names, ", ")));
      const ParamSpec* spec = find_spec(*target, s.key);
      if (!spec) {
        std::vector<std::string> keys;
        for (const auto& p : target->plugin->descriptor.parameters) keys.push_back(p.name);
        throw UsageError(fmt::format("{}: {} has no parameter '{}' (it has: {})", s.origin, s.component, s.key,
                                     keys.empty() ? std::string("none") : fmt::format("{}", fmt::join(keys, ", "))));
      }
      apply(*target, *spec, s);
      continue;
    }
    std::vector<std::pair<Component*, const ParamSpec*>> owners;
    for (auto* c : components)
      if (const ParamSpec* spec = find_spec(*c, s.key)) owners.emplace_back(c, spec);
    if (owners.empty())
      throw UsageError(fmt::format("{}: unknown parameter '{}': no selected component ({}) declares it", s.origin, s.key,
                                   fmt::join(names, ", ")));
    if (owners.size() > 1)
      throw UsageError(fmt::format("{}: parameter '{}' is declared by both {} and {}; write {}.{} or {}.{}", s.origin,
                                   s.key, owners[0].first->name(), owners[1].first->name(), owners[0].first->name(),
                                   s.key, owners[1].first->name(), s.key));
    apply(*owners[0].first, *owners[0].second, s);
  }
  return config;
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
