// The `survey` problem plugin, through the registry and the public interfaces (docs/survey.md).
// Most tests use a five-node graph whose numbers are worked out by hand:
//
//   3 (1,1) --- 4 (2,1)        edges in file order: 0-1, 1-2, 1-3, 2-4, 3-4, all of cost 1;
//   |           |              neighbours: 0: [1]; 1: [0, 2, 3]; 2: [1, 4]; 3: [1, 4]; 4: [2, 3].
//   0 (0,0) --- 1 (1,0) --- 2 (2,0)
//
// so max_degree = 3 and the actions are move_0, move_1, move_2, sense_wide (3), sense_point (4).
// Start 0 ("first"), goal 4 ("last"), dist(0, 4) = 3.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numbers>
#include <set>
#include <string>
#include <vector>

#include <unistd.h>

#include "support/interfaces.hpp"
#include "aippms/host/configuration.hpp"
#include "aippms/core/error.hpp"
#include "aippms/core/field.hpp"
#include "support/command.hpp"
#include "support/plugins.hpp"

namespace aippms {
namespace {

constexpr double sqrt2 = std::numbers::sqrt2;

const char* const five_nodes =
    "# the five-node test graph\n"
    "nodes\n"
    "id,x,y\n"
    "0,0,0\n"
    "1,1,0\n"
    "2,2,0\n"
    "3,1,1\n"
    "4,2,1\n"
    "edges\n"
    "a,b\n"
    "0,1\n"
    "1,2\n"
    "1,3\n"
    "2,4\n"
    "3,4\n";

// A folder for this process's graph files, removed when the tests end.
struct TemporaryFolder {
  std::filesystem::path path;
  TemporaryFolder()
      : path(std::filesystem::temp_directory_path() / ("aippms_survey_" + std::to_string(::getpid()))) {
    std::filesystem::create_directories(path);
  }
  ~TemporaryFolder() {
    std::error_code ignored;
    std::filesystem::remove_all(path, ignored);
  }
};

// Writes `text` to a fresh subfolder as `graph.csv` and returns its path.
std::string graph_file(const std::string& text) {
  static TemporaryFolder folder;
  static int counter = 0;
  const auto subfolder = folder.path / std::to_string(counter++);
  std::filesystem::create_directories(subfolder);
  const auto path = subfolder / "graph.csv";
  std::ofstream(path) << text;
  return path.string();
}

std::shared_ptr<const FieldProblem> survey(const std::vector<std::string>& settings, std::uint64_t instance_seed = 1) {
  auto problem = test::make_field_problem("survey", settings, instance_seed);
  EXPECT_TRUE(problem);
  return problem;
}

std::shared_ptr<const FieldProblem> five_node_survey(std::vector<std::string> settings = {}) {
  settings.push_back("graph=" + graph_file(five_nodes));
  return survey(settings);
}

std::string shipped_graph() { return std::string(AIPPMS_SOURCE_DIR) + "/experiments/graphs/survey_area.csv"; }

std::string creation_error(const std::vector<std::string>& settings) { return test::problem_creation_error("survey", settings); }

std::string file_error(const std::string& text, std::vector<std::string> settings = {}) {
  const std::string path = graph_file(text);
  settings.push_back("graph=" + path);
  std::string message = creation_error(settings);
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  // The tests below compare the rest of the message; the file is always named as given.
  const std::string prefix = "survey: " + path + ":";
  if (message.rfind(prefix, 0) != 0) return "not naming the file: " + message;
  return message.substr(prefix.size());
}

using test::action_named;
using test::feasible_names;

AgentState agent_at(int location, double spent = 0.0) {
  AgentState agent;
  agent.location = location;
  agent.spent = spent;
  return agent;
}

FieldState world_at(const FieldProblem& problem, int location, std::vector<double> field) {
  FieldState state;
  state.agent = agent_at(location);
  state.field = std::move(field);
  EXPECT_EQ(static_cast<int>(state.field.size()), problem.graph().size());
  return state;
}

double distance(const FieldProblem& problem, int a, int b) {
  const Point2 p = problem.graph().coordinates(a), q = problem.graph().coordinates(b);
  return std::hypot(p.x - q.x, p.y - q.y);
}

// ---- Descriptor, instance shape ----

// The field's GP (its draw, the reference GP, the suggested prior) needs a length scale and a variance
// field_sigma^2 whose squares are normal doubles; past them it is refused by the parameter, not as NaN.
TEST(SurveyProblem, RefusesGpParametersWhoseSquaresUnderflowOrOverflow) {
  EXPECT_EQ(creation_error({"length_scale=1e-300"}),
            "survey: parameter 'length_scale' = '1e-300' is not allowed: expected a number in [1e-150, 1e+150]");
  EXPECT_EQ(creation_error({"field_sigma=1e-100"}),
            "survey: parameter 'field_sigma' = '1e-100' is not allowed: expected a number in [1e-74, 1e+74]");
  EXPECT_NE(creation_error({"field_sigma=1e80"}), "");
  EXPECT_EQ(creation_error({"length_scale=1e-150", "field_sigma=1e-74"}), "");
}

TEST(SurveyProblem, FiveNodeInstance) {
  const auto problem = five_node_survey({"length_scale=1.5"});
  EXPECT_EQ(problem->name(), "survey");
  ASSERT_EQ(problem->graph().size(), 5);
  EXPECT_FALSE(problem->graph().is_grid());
  test::expect_route_and_budget(*problem, 0, 4, BudgetRule::inclusive, 40.0);
  EXPECT_DOUBLE_EQ(problem->distance_to_goal(0), 3.0);
  EXPECT_EQ(problem->graph().coordinates(3), (Point2{1.0, 1.0}));
  test::expect_action_names(*problem, {"move_0", "move_1", "move_2", "sense_wide", "sense_point"});
  test::expect_suggested_gp_prior(*problem, "squared_exponential", 1.5, 0.5);
  const auto support = discrete_field(*problem).value_support(2);
  ASSERT_EQ(support.size(), 11u);
  for (int k = 0; k < 11; ++k) EXPECT_EQ(support[k], k / 10.0);
  EXPECT_EQ(discrete_field(*survey({"graph=" + graph_file(five_nodes), "levels=3"})).value_support(0).size(), 3u);

  const FieldState world = world_at(*problem, 0, std::vector<double>(5, 0.5));
  const auto marks = figure_hints(*problem).landmarks(world);
  ASSERT_EQ(marks.size(), 2u);
  EXPECT_EQ(marks[0], (std::pair<int, std::string>{0, "start"}));
  EXPECT_EQ(marks[1], (std::pair<int, std::string>{4, "goal"}));
  EXPECT_EQ(figure_hints(*problem).action_mark(action_named(*problem, "sense_point")), "point reading");
  EXPECT_FALSE(figure_hints(*problem).action_mark(action_named(*problem, "sense_wide")));
  EXPECT_FALSE(figure_hints(*problem).action_mark(0));
  EXPECT_TRUE(figure_hints(*problem).figure_shows_mean());
  EXPECT_EQ(problem_interface<GridSweep>(*problem), nullptr);
}

// ---- The graph file ----

TEST(SurveyGraphFile, ReadsCommentsHeadersIdsAndCosts) {
  // Ids need not be contiguous nor sorted: vertices are numbered by ascending id (5, 10, 20). Spaces,
  // a '+' sign, Windows line ends and a missing header are fine; the second edge has its own cost.
  const auto problem = survey({"graph=" + graph_file("# survey area\n"
                                                     "\n"
                                                     "NODES   # section markers ignore case\n"
                                                     "20, 3, 4\r\n"
                                                     "5 ,0,+0\n"
                                                     "10,3,0\n"
                                                     "edges\n"
                                                     "5,10\n"
                                                     "10 , 20 , 7.5\n"
                                                     "5,20\n"),
                               "start=5", "goal=10"});
  ASSERT_EQ(problem->graph().size(), 3);
  EXPECT_EQ(problem->graph().coordinates(0), (Point2{0.0, 0.0}));
  EXPECT_EQ(problem->graph().coordinates(1), (Point2{3.0, 0.0}));
  EXPECT_EQ(problem->graph().coordinates(2), (Point2{3.0, 4.0}));
  EXPECT_EQ(problem->start(), 0);
  EXPECT_EQ(problem->goal(), 1);
  EXPECT_DOUBLE_EQ(problem->graph().edge_cost(0, 1), 3.0);  // Euclidean
  EXPECT_DOUBLE_EQ(problem->graph().edge_cost(1, 2), 7.5);  // given
  EXPECT_DOUBLE_EQ(problem->graph().edge_cost(0, 2), 5.0);  // Euclidean, 3-4-5
  // Neighbours in the order of the file's edges: vertex 0 (id 5) has 10, then 20.
  const auto& edges = problem->graph().neighbours(0);
  ASSERT_EQ(edges.size(), 2u);
  EXPECT_EQ(edges[0].to, 1);
  EXPECT_EQ(edges[1].to, 2);
}

TEST(SurveyGraphFile, TheShippedGraphLoads) {
  const auto problem = survey({"graph=" + shipped_graph()});
  EXPECT_GE(problem->graph().size(), 40);
  EXPECT_LE(problem->graph().size(), 60);
  EXPECT_EQ(problem->start(), 0);
  EXPECT_EQ(problem->goal(), problem->graph().size() - 1);
  for (int v = 0; v < problem->graph().size(); ++v) EXPECT_TRUE(std::isfinite(problem->distance_to_goal(v))) << v;
  EXPECT_LT(problem->distance_to_goal(problem->start()), problem->budget());
}

TEST(SurveyGraphFile, EachDefectIsOneLineNamingTheFileAndTheLine) {
  const std::string nodes = "nodes\n0,0,0\n1,1,0\n";  // lines 1-3
  // Bad edges (the edge is on line 5).
  EXPECT_EQ(file_error(nodes + "edges\n1,7\n"), "5: edge 1,7: there is no node with id 7");
  EXPECT_EQ(file_error(nodes + "edges\n0,1,-2\n"),
            "5: edge 0,1: cost '-2' is not allowed: a cost must be a finite number > 0");
  EXPECT_EQ(file_error(nodes + "edges\n0,1,nan\n"),
            "5: edge 0,1: cost 'nan' is not allowed: a cost must be a finite number > 0");
  EXPECT_EQ(file_error(nodes + "edges\n0,1,0\n"),
            "5: edge 0,1: cost '0' is not allowed: a cost must be a finite number > 0");
  EXPECT_EQ(file_error(nodes + "edges\n0,1,cheap\n"),
            "5: edge 0,1: cost 'cheap' is not allowed: a cost must be a finite number > 0");
  EXPECT_EQ(file_error(nodes + "edges\n1,1\n"), "5: edge 1,1 joins a node to itself");
  EXPECT_EQ(file_error(nodes + "edges\n0,1\n1,0\n"), "6: edge 1,0 is listed twice (first on line 5)");
  EXPECT_EQ(file_error(nodes + "edges\n0\n"), "5: an edge line is a,b or a,b,cost; this one has 1 fields");
  EXPECT_EQ(file_error(nodes + "edges\nx,1\n"), "5: edge end 'x' is not a node id (an integer >= 0)");
  EXPECT_EQ(file_error("nodes\n0,1,1\n1,1,1\nedges\n0,1\n"),
            "5: edge 0,1: the nodes share their coordinates, so the Euclidean cost is 0; give a cost > 0");
  // Bad nodes.
  EXPECT_EQ(file_error("nodes\n0,0,0\n1,1,0\n1,2,0\n"), "4: node id 1 is defined twice (first on line 3)");
  EXPECT_EQ(file_error("nodes\nid,x,y\n0,abc,0\n"), "3: the x coordinate 'abc' of node 0 is not a finite number");
  EXPECT_EQ(file_error("nodes\n0,0,NaN\n"), "2: the y coordinate 'NaN' of node 0 is not a finite number");
  EXPECT_EQ(file_error("nodes\n0,0,inf\n"), "2: the y coordinate 'inf' of node 0 is not a finite number");
  EXPECT_EQ(file_error("nodes\n-1,0,0\n"), "2: node id '-1' is not an integer >= 0");
  EXPECT_EQ(file_error("nodes\n2.5,0,0\n"), "2: node id '2.5' is not an integer >= 0");
  EXPECT_EQ(file_error("nodes\n0,0\n"), "2: a node line is id,x,y (3 fields); this one has 2");
  EXPECT_EQ(file_error("nodes\n0,0,0\nid,x,y\n"), "3: node id 'id' is not an integer >= 0");  // a header comes first
  // Sections.
  EXPECT_EQ(file_error("0,0,0\n"), "1: expected the line 'nodes' before any data");
  EXPECT_EQ(file_error("edges\n"), "1: the 'edges' section must follow the 'nodes' section");
  EXPECT_EQ(file_error(nodes + "edges\nedges\n"), "5: a second 'edges' section (there is only one)");
  EXPECT_EQ(file_error(nodes + "nodes\n"), "4: the 'nodes' section must come first, and only once");
  // Empty graphs: the line is the last one read (at least 1).
  EXPECT_EQ(file_error(""), "1: the graph has no nodes (the file needs a 'nodes' line followed by id,x,y lines)");
  EXPECT_EQ(file_error("# nothing yet\nnodes\nid,x,y\n"),
            "3: the graph has no nodes (the file needs a 'nodes' line followed by id,x,y lines)");
  // A goal the start cannot reach: the goal's line.
  EXPECT_EQ(file_error("nodes\n0,0,0\n1,1,0\n2,5,5\nedges\n0,1\n"),
            "4: the goal, node 2, cannot be reached from the start, node 0");
  EXPECT_EQ(file_error("nodes\n0,0,0\n1,1,0\n2,5,5\nedges\n0,1\n", {"goal=1", "start=2"}),
            "3: the goal, node 1, cannot be reached from the start, node 2");
}

TEST(SurveyGraphFile, OtherCreationErrors) {
  const std::string path = graph_file(five_nodes);
  EXPECT_EQ(creation_error({"graph=" + path, "goal=9"}), "survey: " + path + ": goal = 9: there is no node with that id");
  EXPECT_EQ(creation_error({"graph=/nonexistent/graph.csv"}),
            "survey: /nonexistent/graph.csv: the graph file cannot be opened");
  EXPECT_EQ(creation_error({"graph=" + path, "budget=2.5"}),
            "survey: budget 2.5 cannot reach the goal (the shortest path costs 3)");
  EXPECT_EQ(creation_error({"graph=" + path, "budget=3"}), "");  // inclusive: the shortest path itself fits
  EXPECT_EQ(creation_error({"nodes=10", "start=12"}), "survey: start = 12: the random graph's nodes are 0..9");
  const std::string radius = creation_error({"graph=" + path, "footprint_radius=-0.5"});
  EXPECT_NE(radius.find("footprint_radius"), std::string::npos) << radius;
  EXPECT_EQ(radius.find('\n'), std::string::npos);
}

TEST(SurveyGraphFile, TheCommandLineRefusesABadFileBeforeAnyTrial) {
  const std::string path = graph_file("nodes\n0,0,0\n1,1,0\nedges\n0,1\n1,7\n");
  const auto r = test::run_cli("run --problem survey --set graph=" + path + " --trials 1");
  test::expect_one_line_error(r, 2, "survey: " + path + ":6: edge 1,7: there is no node with id 7");
}

// ---- Random graphs ----

TEST(SurveyRandomGraph, ConnectedNumberedAlongTheDiagonalAndDeterministic) {
  // A radius so small that the random edges leave many parts: the joining step must connect them all.
  for (const std::string radius : {"radius=0.3", "radius=2"}) {
    const auto problem = survey({"nodes=40", "area=8", radius}, 17);
    const LocationGraph& g = problem->graph();
    ASSERT_EQ(g.size(), 40);
    EXPECT_EQ(problem->start(), 0);
    EXPECT_EQ(problem->goal(), 39);
    for (int v = 0; v < g.size(); ++v) {
      EXPECT_TRUE(std::isfinite(problem->distance_to_goal(v))) << radius << " node " << v;
      const Point2 p = g.coordinates(v);
      EXPECT_GE(p.x, 0.0);
      EXPECT_LE(p.x, 8.0);
      EXPECT_GE(p.y, 0.0);
      EXPECT_LE(p.y, 8.0);
      if (v > 0) {
        EXPECT_LE(g.coordinates(v - 1).x + g.coordinates(v - 1).y, p.x + p.y);
      }
      for (const auto& e : g.neighbours(v)) EXPECT_DOUBLE_EQ(e.cost, distance(*problem, v, e.to));
    }
  }
  // The instance seed alone decides the graph.
  const auto a = survey({}, 5), b = survey({}, 5), c = survey({}, 6);
  ASSERT_EQ(a->graph().size(), b->graph().size());
  bool same_as_b = true, same_as_c = true;
  for (int v = 0; v < a->graph().size(); ++v) {
    same_as_b &= a->graph().coordinates(v) == b->graph().coordinates(v) &&
                 a->graph().neighbours(v).size() == b->graph().neighbours(v).size();
    same_as_c &= a->graph().coordinates(v) == c->graph().coordinates(v);
  }
  EXPECT_TRUE(same_as_b);
  EXPECT_FALSE(same_as_c);
  EXPECT_EQ(a->action_count(), b->action_count());
}

// ---- The hidden field ----

TEST(SurveyProblem, HiddenFieldIsOnTheLevelsAndDeterministicForASeed) {
  const auto problem = survey({"graph=" + shipped_graph()});
  const auto support = discrete_field(*problem).value_support(0);
  Rng first(9), second(9), other(10);
  const auto a = problem->initial_state(first), b = problem->initial_state(second), c = problem->initial_state(other);
  const auto& fa = as_field_state(*a).field;
  ASSERT_EQ(static_cast<int>(fa.size()), problem->graph().size());
  EXPECT_EQ(fa, as_field_state(*b).field);
  EXPECT_NE(fa, as_field_state(*c).field);
  for (double v : fa) EXPECT_NE(std::find(support.begin(), support.end(), v), support.end()) << v;
  // A GP draw, not a constant: several levels occur, and over a few worlds neighbours differ less
  // than nodes taken at random.
  EXPECT_GE(std::set<double>(fa.begin(), fa.end()).size(), 3u);
  const int n = problem->graph().size();
  double along_edges = 0.0, between_all = 0.0;
  int edge_count = 0, pair_count = 0;
  for (int seed = 0; seed < 5; ++seed) {
    Rng rng(100 + seed);
    const auto f = as_field_state(*problem->initial_state(rng)).field;
    for (int v = 0; v < n; ++v) {
      for (const auto& e : problem->graph().neighbours(v)) along_edges += (f[v] - f[e.to]) * (f[v] - f[e.to]), ++edge_count;
      for (int w = 0; w < n; ++w) between_all += (f[v] - f[w]) * (f[v] - f[w]), ++pair_count;
    }
  }
  EXPECT_LT(along_edges / edge_count, 0.75 * between_all / pair_count);
  EXPECT_EQ(as_field_state(*a).agent.location, problem->start());
  EXPECT_EQ(as_field_state(*a).agent.spent, 0.0);
}

// ---- Sensing ----

TEST(SurveyProblem, WideFootprintIsTheNodesWithinTheRadiusWithEqualWeights) {
  // Five-node graph, radius 1: node 1 sees 0, 1, 2 and 3 (distance 1), not 4 (sqrt 2).
  {
    const auto problem = five_node_survey({"footprint_radius=1", "sigma_wide=0"});
    FieldState world = world_at(*problem, 1, {0.1, 0.2, 0.3, 0.4, 0.9});
    Rng rng(1);
    auto obs = problem->make_observation();
    problem->step(world, action_named(*problem, "sense_wide"), rng, *obs);
    const auto& o = as_field_observation(*obs);
    ASSERT_EQ(o.measurements.size(), 1u);
    const Measurement& m = o.measurements[0];
    EXPECT_EQ(m.terms, (MeasurementTerms{{0, 0.25}, {1, 0.25}, {2, 0.25}, {3, 0.25}}));
    EXPECT_EQ(m.noise, SensorNoise::exact());  // sigma_wide = 0: the average is exact
    EXPECT_DOUBLE_EQ(m.reading, 0.25);         // (0.1 + 0.2 + 0.3 + 0.4) / 4
    std::vector<int> observed;
    belief_mdp(*problem).observed_locations(agent_at(1), action_named(*problem, "sense_wide"), observed);
    EXPECT_EQ(observed, (std::vector<int>{0, 1, 2, 3}));
    // Radius 0: the node alone.
    const auto narrow = five_node_survey({"footprint_radius=0"});
    belief_mdp(*narrow).observed_locations(agent_at(1), action_named(*narrow, "sense_wide"), observed);
    EXPECT_EQ(observed, (std::vector<int>{1}));
  }
  // Every node of the shipped graph, against distances computed here.
  const auto problem = survey({"graph=" + shipped_graph(), "footprint_radius=1.5", "sigma_wide=0.2"});
  const int n = problem->graph().size();
  const Action wide = action_named(*problem, "sense_wide");
  Rng rng(4);
  auto obs = problem->make_observation();
  for (int v = 0; v < n; ++v) {
    FieldState world = world_at(*problem, v, std::vector<double>(n, 0.5));
    problem->step(world, wide, rng, *obs);
    const auto& o = as_field_observation(*obs);
    ASSERT_EQ(o.measurements.size(), 1u);
    const Measurement& m = o.measurements[0];
    EXPECT_EQ(o.location, v);
    EXPECT_EQ(m.sensor, 0);
    EXPECT_EQ(m.noise, SensorNoise::gaussian(0.2 * 0.2));
    std::vector<int> expected, got;
    for (int w = 0; w < n; ++w)
      if (distance(*problem, v, w) <= 1.5) expected.push_back(w);
    double weights = 0.0;
    for (const auto& t : m.terms) {
      got.push_back(t.location);
      weights += t.weight;
      EXPECT_DOUBLE_EQ(t.weight, 1.0 / static_cast<double>(expected.size()));
    }
    EXPECT_EQ(got, expected) << "node " << v;
    EXPECT_NEAR(weights, 1.0, 1e-12);
    std::vector<int> observed;
    belief_mdp(*problem).observed_locations(agent_at(v), wide, observed);
    EXPECT_EQ(observed, expected);
  }
}

TEST(SurveyProblem, WideNoiseHasTheGivenSpreadAndPointReadingsAreExact) {
  const auto problem = five_node_survey({"footprint_radius=1", "sigma_wide=0.3", "budget=1000000"});
  const std::vector<double> field{0.1, 0.2, 0.3, 0.4, 0.9};
  FieldState world = world_at(*problem, 1, field);
  Rng rng(7);
  auto obs = problem->make_observation();
  const int count = 20000;
  double sum = 0.0, sum2 = 0.0;
  for (int i = 0; i < count; ++i) {
    problem->step(world, action_named(*problem, "sense_wide"), rng, *obs);
    const double error = as_field_observation(*obs).measurements.at(0).reading - 0.25;
    sum += error;
    sum2 += error * error;
  }
  EXPECT_NEAR(sum / count, 0.0, 0.01);
  EXPECT_NEAR(std::sqrt(sum2 / count), 0.3, 0.01);

  problem->step(world, action_named(*problem, "sense_point"), rng, *obs);
  const auto& o = as_field_observation(*obs);
  ASSERT_EQ(o.measurements.size(), 1u);
  EXPECT_EQ(o.measurements[0], Measurement::point(1, 0.2, SensorNoise::exact(), 1));
  std::vector<int> observed;
  belief_mdp(*problem).observed_locations(agent_at(1), action_named(*problem, "sense_point"), observed);
  EXPECT_EQ(observed, (std::vector<int>{1}));
}

// ---- Costs, moves, feasibility ----

TEST(SurveyProblem, CostsMovesAndSpent) {
  const auto problem = survey({"graph=" + graph_file("nodes\n0,0,0\n1,3,4\n2,3,0\nedges\n0,1\n0,2,1.25\n1,2\n"),
                               "sense_wide_cost=0.75", "sense_point_cost=2.5"});
  // Node 0's neighbours: 1 (Euclidean 5), then 2 (given 1.25).
  const AgentState at0 = agent_at(0);
  EXPECT_DOUBLE_EQ(problem->action_cost(at0, action_named(*problem, "move_0")), 5.0);
  EXPECT_DOUBLE_EQ(problem->action_cost(at0, action_named(*problem, "move_1")), 1.25);
  EXPECT_DOUBLE_EQ(problem->action_cost(at0, action_named(*problem, "sense_wide")), 0.75);
  EXPECT_DOUBLE_EQ(problem->action_cost(at0, action_named(*problem, "sense_point")), 2.5);
  FieldState world = world_at(*problem, 0, {0.0, 0.5, 1.0});
  Rng rng(2);
  auto obs = problem->make_observation();
  EXPECT_EQ(problem->step(world, action_named(*problem, "move_1"), rng, *obs), 0.0);  // moving does not sense
  EXPECT_EQ(world.agent.location, 2);
  EXPECT_EQ(as_field_observation(*obs).location, 2);
  EXPECT_TRUE(as_field_observation(*obs).measurements.empty());
  std::vector<int> observed{7};
  belief_mdp(*problem).observed_locations(at0, action_named(*problem, "move_1"), observed);
  EXPECT_TRUE(observed.empty());
  problem->step(world, action_named(*problem, "sense_wide"), rng, *obs);
  problem->step(world, action_named(*problem, "sense_point"), rng, *obs);
  EXPECT_EQ(world.agent.location, 2);
  EXPECT_DOUBLE_EQ(world.agent.spent, 1.25 + 0.75 + 2.5);
  EXPECT_EQ(world.agent.steps, 3);
  // Node 2's neighbours: 0 (1.25), then 1 (4).
  EXPECT_DOUBLE_EQ(problem->action_cost(world.agent, action_named(*problem, "move_1")), 4.0);
}

TEST(SurveyProblem, FeasibilityPrunesMovesAndSensingWithTheInclusiveRule) {
  const auto problem = five_node_survey({"budget=4"});
  using V = std::vector<std::string>;
  // At 0: move_0 to 1 costs 1 + dist(1, 4) 2 = 3 <= 4; sense_wide 0.5 + 3 <= 4; sense_point 2 + 3 > 4.
  EXPECT_EQ(feasible_names(*problem, agent_at(0)), (V{"move_0", "sense_wide"}));
  EXPECT_EQ(feasible_names(*problem, agent_at(0, 0.5)), (V{"move_0", "sense_wide"}));  // 0.5 + 0.5 + 3 = 4
  EXPECT_EQ(feasible_names(*problem, agent_at(0, 0.6)), (V{"move_0"}));
  // At 1 with 1 spent: back to 0 is 1 + 1 + 3 > 4; to 2 and 3 are 1 + 1 + 1 = 3; sense_point 1 + 2 + 2 = 5.
  EXPECT_EQ(feasible_names(*problem, agent_at(1, 1.0)), (V{"move_1", "move_2", "sense_wide"}));
  // At the goal: 3.5 + 0.5 = 4 is still feasible (inclusive), 3.6 + 0.5 is not, and then nothing is.
  EXPECT_EQ(feasible_names(*problem, agent_at(4, 3.5)), (V{"sense_wide"}));
  EXPECT_FALSE(problem->is_terminal(agent_at(4, 3.5)));
  EXPECT_TRUE(feasible_names(*problem, agent_at(4, 3.6)).empty());
  EXPECT_TRUE(problem->is_terminal(agent_at(4, 3.6)));
  // Through the Problem interface too: at the goal with 2.1 spent, going there and back (2) and
  // sense_point (2) no longer fit.
  FieldState world = world_at(*problem, 4, std::vector<double>(5, 0.0));
  world.agent.spent = 2.1;
  std::vector<Action> actions;
  problem->actions(world, actions);
  EXPECT_EQ(actions, (std::vector<Action>{action_named(*problem, "sense_wide")}));
  EXPECT_THROW(problem->action_cost(agent_at(0), action_named(*problem, "move_1")), Error);  // 0 has one neighbour
}

// ---- Transitions and rewards ----

TEST(SurveyProblem, StepMovesTheAgentExactlyAsAdvanceDoes) {
  const auto problem = five_node_survey({"footprint_radius=1"});
  FieldState world = world_at(*problem, 0, {0.1, 0.2, 0.3, 0.4, 0.9});
  AgentState mirror = world.agent;
  Rng rng(5);
  auto obs = problem->make_observation();
  const std::vector<std::string> plan{"sense_wide", "move_0", "sense_point", "move_1", "sense_wide", "move_1"};
  for (const std::string& name : plan) {
    const Action action = action_named(*problem, name);
    problem->step(world, action, rng, *obs);
    problem->advance(mirror, action, as_field_observation(*obs));
    EXPECT_EQ(mirror.location, world.agent.location) << name;
    EXPECT_EQ(mirror.spent, world.agent.spent) << name;
    EXPECT_EQ(mirror.steps, world.agent.steps) << name;
    // The bookkeeping agrees too: the next reading would be worth the same to both.
    FieldState a = world, b = world;
    b.agent = mirror;
    Rng ra(1), rb(1);
    const Action point = action_named(*problem, "sense_point");
    EXPECT_DOUBLE_EQ(problem->step(a, point, ra, *problem->make_observation()),
                     problem->step(b, point, rb, *problem->make_observation()))
        << name;
  }
  EXPECT_EQ(world.agent.location, 4);
  EXPECT_DOUBLE_EQ(world.agent.spent, 0.5 + 1 + 2 + 1 + 0.5 + 1);
  // A sensing observation without its measurement is a programming error, not a silent no-op.
  FieldObservation empty;
  empty.location = 0;
  AgentState agent = agent_at(0);
  EXPECT_THROW(problem->advance(agent, action_named(*problem, "sense_point"), empty), Error);
}

// TrSigma of a GP at the points after noisy linear measurements W f + e, e ~ N(0, diag(noise)):
// tr(K) - tr(K W^T (W K W^T + diag(noise))^-1 W K), the batch formula.
double batch_trace(const Eigen::MatrixXd& k, const std::vector<Eigen::VectorXd>& rows, const std::vector<double>& noise) {
  if (rows.empty()) return k.trace();
  Eigen::MatrixXd w(static_cast<Eigen::Index>(rows.size()), k.rows());
  for (std::size_t i = 0; i < rows.size(); ++i) w.row(static_cast<Eigen::Index>(i)) = rows[i].transpose();
  Eigen::MatrixXd s = w * k * w.transpose();
  for (std::size_t i = 0; i < noise.size(); ++i) s(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(i)) += noise[i];
  const Eigen::MatrixXd kw = k * w.transpose();
  return k.trace() - (kw * s.ldlt().solve(kw.transpose())).trace();
}

TEST(SurveyProblem, RewardIsTheTraceReductionOfTheReferenceGp) {
  const double length_scale = 1.3, sigma_wide = 0.2, info_weight = 0.5;
  const auto problem = five_node_survey({"footprint_radius=1", "length_scale=1.3", "sigma_wide=0.2", "info_weight=0.5"});
  const int n = problem->graph().size();
  Eigen::MatrixXd k(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double d = distance(*problem, i, j);
      k(i, j) = std::exp(-d * d / (2.0 * length_scale * length_scale));
    }
  FieldState world = world_at(*problem, 0, {0.1, 0.2, 0.3, 0.4, 0.9});
  Rng rng(8);
  auto obs = problem->make_observation();
  std::vector<Eigen::VectorXd> rows;
  std::vector<double> noise;
  double previous = batch_trace(k, rows, noise);
  EXPECT_DOUBLE_EQ(previous, 5.0);
  // Footprints at radius 1: node 0 sees {0, 1}, node 1 sees {0, 1, 2, 3}. A repeated point reading
  // adds (almost) nothing.
  const std::vector<std::string> plan{"sense_wide", "move_0", "sense_point", "sense_wide", "sense_point",
                                      "move_1", "move_1", "sense_point"};
  for (const std::string& name : plan) {
    const int here = world.agent.location;
    const double reward = problem->step(world, action_named(*problem, name), rng, *obs);
    if (name == "sense_wide") {
      Eigen::VectorXd row = Eigen::VectorXd::Zero(n);
      std::vector<int> seen;
      for (int w = 0; w < n; ++w)
        if (distance(*problem, here, w) <= 1.0) seen.push_back(w);
      for (int w : seen) row[w] = 1.0 / static_cast<double>(seen.size());
      rows.push_back(row);
      noise.push_back(sigma_wide * sigma_wide);
    } else if (name == "sense_point") {
      rows.push_back(Eigen::VectorXd::Unit(n, here));
      noise.push_back(exact_noise_variance);
    }
    const double trace = batch_trace(k, rows, noise);
    EXPECT_NEAR(reward, info_weight * (previous - trace), 1e-7) << name << " at " << here;
    if (name.rfind("move", 0) == 0) {
      EXPECT_EQ(reward, 0.0);
    }
    previous = trace;
  }
  EXPECT_EQ(world.agent.location, 4);
  EXPECT_EQ(rows.size(), 5u);
}

TEST(SurveyProblem, TheGpBeliefFollowsTheWorldAndItsTraceMatchesTheReward) {
  // The gp belief takes the problem's suggested prior, which is the reference GP: its TrSigma drop is the
  // reward divided by info_weight, and its belief reward is the true reward.
  const auto problem = survey({"graph=" + shipped_graph(), "info_weight=2"});
  auto model = make_belief_model(test::component("gp"));
  Rng world_rng(3), belief_rng(4);
  auto world = problem->initial_state(world_rng);
  std::shared_ptr<const Belief> belief = model->initial_belief(problem, belief_rng);
  EXPECT_NEAR(as_field_belief(*belief).total_variance(), problem->graph().size(), 1e-9);
  auto obs = problem->make_observation();
  std::vector<Action> feasible;
  for (int t = 0; t < 12; ++t) {
    problem->actions(*world, feasible);
    ASSERT_FALSE(feasible.empty());
    // Alternate sensing with moves along a shortest path, so both kinds are exercised.
    Action action = feasible.back();
    if (t % 3 == 2) {
      for (Action a : feasible)
        if (problem->action_name(a).rfind("move", 0) == 0 &&
            problem->distance_to_goal(problem->graph().neighbours(as_field_state(*world).agent.location)[a].to) <
                problem->distance_to_goal(as_field_state(*world).agent.location))
          action = a;
    } else if (t % 3 == 1) {
      action = action_named(*problem, "sense_wide");
    }
    const double reward = problem->step(*world, action, world_rng, *obs);
    auto next = belief->update(action, *obs, belief_rng);
    const auto& before = as_field_belief(*belief);
    const auto& after = as_field_belief(*next);
    EXPECT_NEAR(belief_mdp(*problem).belief_reward(before, action, after), reward, 1e-9) << t;
    EXPECT_EQ(after.agent().location, as_field_state(*world).agent.location);
    EXPECT_EQ(after.agent().spent, as_field_state(*world).agent.spent);
    belief = next;
  }
}

// A belief of a given TrSigma, for the belief reward.
class TraceBelief final : public FieldBelief {
 public:
  TraceBelief(std::shared_ptr<const FieldProblem> problem, double trace)
      : FieldBelief(std::move(problem), AgentState{}), trace_(trace) {}
  double mean(int) const override { return 0.5; }
  double variance(int) const override { return trace_ / problem().graph().size(); }
  double total_variance() const override { return trace_; }
  void sample_field(std::span<const int>, Rng&, std::span<double> out) const override {
    std::fill(out.begin(), out.end(), 0.5);
  }
  std::shared_ptr<const FieldBelief> conditioned(AgentState, std::span<const Measurement>) const override {
    return std::make_shared<TraceBelief>(problem_pointer(), trace_);
  }

 private:
  double trace_;
};

TEST(SurveyProblem, BeliefRewardIsTheWeightedDropOfTheBeliefsTrace) {
  const auto problem = five_node_survey({"info_weight=0.25"});
  const TraceBelief before(problem, 4.0), after(problem, 2.5);
  for (Action a = 0; a < problem->action_count(); ++a)
    EXPECT_DOUBLE_EQ(belief_mdp(*problem).belief_reward(before, a, after), 0.25 * 1.5);
  EXPECT_FALSE(belief_mdp(*problem).expected_reward(before, action_named(*problem, "sense_point")));
}

TEST(SurveyProblem, ObservationLikelihoodIsConsistentWithStep) {
  const double sigma = 0.2;
  const auto problem = five_node_survey({"footprint_radius=1", "sigma_wide=0.2"});
  const std::vector<double> field{0.1, 0.2, 0.3, 0.4, 0.9};
  const FieldState before = world_at(*problem, 1, field);
  Rng rng(6);
  const auto density = [&](double x) { return std::exp(-0.5 * x * x / (sigma * sigma)) / std::sqrt(2.0 * std::numbers::pi * sigma * sigma); };

  // sense_wide: the Gaussian density of the reading around the footprint's average, at next_state's field.
  const Action wide = action_named(*problem, "sense_wide");
  FieldState next = before;
  auto obs = problem->make_observation();
  problem->step(next, wide, rng, *obs);
  const double reading = as_field_observation(*obs).measurements.at(0).reading;
  EXPECT_NEAR(problem->observation_likelihood(before, wide, next, *obs), density(reading - 0.25), 1e-12);
  FieldState other = next;
  other.field = {0.5, 0.5, 0.5, 0.5, 0.0};  // another world: average 0.5
  EXPECT_NEAR(problem->observation_likelihood(before, wide, other, *obs), density(reading - 0.5), 1e-12);
  // The same observation from another node (other terms) or by another sensor is impossible.
  FieldState at0 = world_at(*problem, 0, field);
  EXPECT_EQ(problem->observation_likelihood(at0, wide, at0, *obs), 0.0);
  FieldObservation relabelled = as_field_observation(*obs);
  relabelled.measurements[0].sensor = 1;
  EXPECT_EQ(problem->observation_likelihood(before, wide, next, relabelled), 0.0);

  // sense_point: 1 for the world's value, 0 for any other.
  const Action point = action_named(*problem, "sense_point");
  next = before;
  problem->step(next, point, rng, *obs);
  EXPECT_EQ(problem->observation_likelihood(before, point, next, *obs), 1.0);
  other = next;
  other.field[1] = 0.3;
  EXPECT_EQ(problem->observation_likelihood(before, point, other, *obs), 0.0);
  EXPECT_EQ(problem->observation_likelihood(before, wide, next, *obs), 0.0);  // a point reading is not a wide one

  // A move: certain where the agent went, impossible elsewhere.
  next = before;
  problem->step(next, action_named(*problem, "move_1"), rng, *obs);
  EXPECT_EQ(problem->observation_likelihood(before, action_named(*problem, "move_1"), next, *obs), 1.0);
  other = next;
  other.agent.location = 3;
  EXPECT_EQ(problem->observation_likelihood(before, action_named(*problem, "move_1"), other, *obs), 0.0);
}

TEST(SurveyProblem, EpisodesAreDeterministicForASeed) {
  // The same seeds give the same graph, world, readings and rewards; the episode ends when nothing is
  // feasible, at the goal within the budget.
  const auto run = [](std::uint64_t seed) {
    const auto problem = survey({"nodes=30", "budget=35"}, seed);
    Rng rng(seed);
    auto world = problem->initial_state(rng);
    auto obs = problem->make_observation();
    std::vector<Action> feasible;
    std::vector<double> trace;
    while (!problem->is_terminal(*world)) {
      problem->actions(*world, feasible);
      const Action action = feasible[rng.uniform_int(static_cast<int>(feasible.size()))];
      trace.push_back(problem->step(*world, action, rng, *obs));
      for (const auto& m : as_field_observation(*obs).measurements) trace.push_back(m.reading);
    }
    const auto& agent = as_field_state(*world).agent;
    EXPECT_EQ(agent.location, problem->goal());
    EXPECT_LE(agent.spent, problem->budget() + 1e-9);
    trace.push_back(agent.spent);
    return trace;
  };
  const auto a = run(21);
  EXPECT_EQ(a, run(21));
  EXPECT_NE(a, run(22));
  EXPECT_GT(a.size(), 3u);
}

}  // namespace
}  // namespace aippms
