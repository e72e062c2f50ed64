#pragma once
// A search tree as users see it (`aippms run --tree-out`): nodes with their visits and values, written
// as JSON or Graphviz. Planner::search_tree fills it (core/pomdp.hpp).
#include <chrono>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "aippms/core/export.hpp"
#include "aippms/core/pomdp.hpp"

namespace aippms {

// ---- The exported tree (what users see) ----

struct SearchTreeAction {
  std::string name;
  long visits = 0;              // N(h, a)
  double value = 0.0;           // Q(h, a), the mean return
  std::vector<int> children;    // ids of the nodes it led to (within the export's depth limit)
};
struct SearchTreeNode {
  int id = 0;
  int parent = -1;
  int depth = 0;               // root = 0
  std::string action;          // the action from the parent (empty at the root)
  std::string label;           // how the node was reached (an observation, a transition); empty at the root
  long visits = 0;             // N(h)
  int feasible = 0;            // feasible actions (0 until the node is first expanded)
  std::vector<std::pair<std::string, double>> values;  // the solver's own per-node numbers
  std::vector<SearchTreeAction> actions;               // the entries in use, in the solver's order
  bool cut = false;            // it has children deeper than the depth limit, which are not listed
};
struct SearchTree {
  std::string solver;
  long iterations = 0;
  int depth_limit = 0;    // nodes deeper than this are left out
  long tree_nodes = 0;    // nodes in the whole tree (the export may hold fewer)
  std::vector<SearchTreeNode> nodes;  // creation order, the root first (id = index)
};

// {"solver", "iterations", "depth_limit", "tree_nodes", "nodes": [{"id", "parent", "depth", "action",
// "label", "N", "feasible", "values": {...}, "actions": [{"action", "N", "Q", "children"}], "cut"}]}.
AIPPMS_API std::string search_tree_json(const SearchTree& tree);
// A Graphviz digraph: a box per node (label, N), an edge per (action, child) labelled "action N Q".
AIPPMS_API std::string search_tree_dot(const SearchTree& tree);
// A short text for an observation in the export: a field observation's readings ("12: 0.5"), otherwise
// its hash (observations have no names).
AIPPMS_API std::string observation_label(const Observation& observation);

}  // namespace aippms
