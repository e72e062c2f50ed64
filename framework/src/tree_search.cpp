#include "aippms/tree_search.hpp"

#include <iterator>

#include <nlohmann/json.hpp>

#include "aippms/field.hpp"

namespace aippms {

bool Planner::search_tree(SearchTree& /*out*/, int /*depth_limit*/) const { return false; }

PlanningClock::PlanningClock() : wall_start_(std::chrono::steady_clock::now()), cpu_start_ms_(thread_cpu_ms()) {}

double PlanningClock::wall_ms() const {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wall_start_).count();
}

double PlanningClock::cpu_ms() const { return thread_cpu_ms() - cpu_start_ms_; }

bool PlanningClock::must_stop(const PlanningBudget& budget) const {
  if (budget.max_wall_ms > 0.0 && wall_ms() >= budget.max_wall_ms) return true;
  if (budget.max_cpu_ms > 0.0 && cpu_ms() >= budget.max_cpu_ms) return true;
  return stop_requested();  // the simulator then ends the trial as interrupted
}

namespace {
nlohmann::json number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

// A DOT string literal's body.
std::string dot_text(const std::string& text) {
  std::string out;
  for (char ch : text) {
    if (ch == '"' || ch == '\\') out += '\\';
    if (ch == '\n') out += "\\n";
    else if (static_cast<unsigned char>(ch) >= 0x20) out += ch;
  }
  return out;
}
}  // namespace

std::string search_tree_json(const SearchTree& tree) {
  nlohmann::json nodes = nlohmann::json::array();
  for (const SearchTreeNode& n : tree.nodes) {
    nlohmann::json node;
    node["id"] = n.id;
    node["parent"] = n.parent;
    node["depth"] = n.depth;
    node["action"] = n.parent < 0 ? nlohmann::json(nullptr) : nlohmann::json(n.action);
    node["label"] = n.label;
    node["N"] = n.visits;
    node["feasible"] = n.feasible;
    nlohmann::json values = nlohmann::json::object();
    for (const auto& [key, value] : n.values) values[key] = number(value);
    node["values"] = values;
    nlohmann::json actions = nlohmann::json::array();
    for (const SearchTreeAction& a : n.actions)
      actions.push_back({{"action", a.name}, {"N", a.visits}, {"Q", number(a.value)}, {"children", a.children}});
    node["actions"] = actions;
    if (n.cut) node["cut"] = true;
    nodes.push_back(std::move(node));
  }
  nlohmann::json j;
  j["solver"] = tree.solver;
  j["iterations"] = tree.iterations;
  j["depth_limit"] = tree.depth_limit;
  j["tree_nodes"] = tree.tree_nodes;
  j["nodes"] = std::move(nodes);
  return j.dump();
}

std::string search_tree_dot(const SearchTree& tree) {
  std::string out = fmt::format("digraph \"{} tree\" {{\n  node [shape=box, fontsize=10];\n  edge [fontsize=9];\n",
                                dot_text(tree.solver));
  auto emit = std::back_inserter(out);
  for (const SearchTreeNode& n : tree.nodes) {
    const std::string head = n.parent < 0 ? std::string("root") : n.label;
    fmt::format_to(emit, "  n{} [label=\"{}\\nN {}{}\"];\n", n.id, dot_text(head), n.visits, n.cut ? " (cut)" : "");
    for (const SearchTreeAction& a : n.actions)
      for (int child : a.children)
        fmt::format_to(emit, "  n{} -> n{} [label=\"{}\\nN {} Q {:.4g}\"];\n", n.id, child, dot_text(a.name), a.visits,
                       a.value);
  }
  out += "}\n";
  return out;
}

std::string observation_label(const Observation& observation) {
  const auto* field = dynamic_cast<const FieldObservation*>(&observation);
  if (!field) return fmt::format("#{:016x}", static_cast<std::uint64_t>(observation.hash()));
  std::string out = fmt::format("at {}", field->location);
  for (const Measurement& m : field->measurements) fmt::format_to(std::back_inserter(out), "; {}: {:.4g}", m.location(), m.reading);
  return out;
}

std::vector<std::unique_ptr<Observation>> make_observations(const Problem& problem, int max_depth) {
  std::vector<std::unique_ptr<Observation>> out;
  out.reserve(static_cast<std::size_t>(max_depth) + 1);
  for (int i = 0; i <= max_depth; ++i) out.push_back(problem.make_observation());
  return out;
}

ParamSpec max_time_parameter(std::string_view iteration_word) {
  return ParamSpec::real("max_time_ms", 0.0,
                         fmt::format("wall-clock limit per planning step in milliseconds, checked after each {} (at "
                                     "least one runs); 0 = off",
                                     iteration_word))
      .at_least(0);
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

void add_widening_parameters(std::vector<ParamSpec>& out, const std::string& what, double k, double alpha,
                             const std::string& rule) {
  out.push_back(ParamSpec::real("k_" + what, k, what + " widening: " + rule).above(0));
  out.push_back(ParamSpec::real("alpha_" + what, alpha, what + " widening exponent").at_least(0).at_most(1));
}

void read_widening(const ParamValues& values, const std::string& what, double& k, double& alpha) {
  k = values.real("k_" + what);
  alpha = values.real("alpha_" + what);
}

void require_problem_and_rollout(std::string_view solver, const Problem* problem, const RolloutPolicy* rollout) {
  if (!problem) throw UsageError(fmt::format("{}: no problem given", solver));
  if (!rollout) throw UsageError(fmt::format("{} needs a rollout policy (parameter 'rollout')", solver));
}

}  // namespace aippms
