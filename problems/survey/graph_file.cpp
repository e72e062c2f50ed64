#include "graph_file.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <string_view>
#include <utility>

#include <fmt/format.h>

#include "aippms/core/error.hpp"

namespace survey {

namespace {

std::string_view trim(std::string_view text) {
  const auto space = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; };
  while (!text.empty() && space(text.front())) text.remove_prefix(1);
  while (!text.empty() && space(text.back())) text.remove_suffix(1);
  return text;
}

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> fields;
  while (true) {
    const auto comma = line.find(',');
    fields.push_back(trim(line.substr(0, comma)));
    if (comma == std::string_view::npos) return fields;
    line.remove_prefix(comma + 1);
  }
}

bool same_word(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
         });
}

bool fields_are(const std::vector<std::string_view>& fields, std::initializer_list<std::string_view> words) {
  if (fields.size() != words.size()) return false;
  return std::equal(fields.begin(), fields.end(), words.begin(), same_word);
}

// from_chars takes no leading '+', which people write.
std::string_view without_plus(std::string_view text) {
  return !text.empty() && text.front() == '+' ? text.substr(1) : text;
}

std::optional<std::int64_t> parse_node_id(std::string_view text) {
  text = without_plus(text);
  std::int64_t value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size() || value < 0) return std::nullopt;
  return value;
}

// A finite number, or nullopt (from_chars reads "nan" and "inf", which no coordinate or cost may be).
std::optional<double> parse_finite(std::string_view text) {
  text = without_plus(text);
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size() || !std::isfinite(value))
    return std::nullopt;
  return value;
}

struct NodeLine {
  std::int64_t id;
  aippms::Point2 point;
  int line;
};

struct EdgeLine {
  std::int64_t a, b;
  double cost;
  int line;
};

class GraphFileReader {
 public:
  explicit GraphFileReader(std::string path) : path_(std::move(path)) {}

  SurveyGraph read() {
    std::ifstream in(path_);
    if (!in) throw aippms::UsageError(fmt::format("survey: {}: the graph file cannot be opened", path_));
    std::string raw;
    while (std::getline(in, raw)) {
      ++line_;
      std::string_view text(raw);
      text = trim(text.substr(0, text.find('#')));
      if (!text.empty()) take(text);
    }
    if (in.bad()) throw aippms::UsageError(fmt::format("survey: {}: the graph file cannot be read", path_));
    if (nodes_.empty())
      fail("the graph has no nodes (the file needs a 'nodes' line followed by id,x,y lines)", std::max(line_, 1));
    return build();
  }

 private:
  enum class Section { none, nodes, edges };

  [[noreturn]] void fail(const std::string& what, int line) const {
    throw aippms::UsageError(fmt::format("survey: {}:{}: {}", path_, line, what));
  }
  [[noreturn]] void fail(const std::string& what) const { fail(what, line_); }

  void take(std::string_view text) {
    if (same_word(text, "nodes")) {
      if (section_ != Section::none) fail("the 'nodes' section must come first, and only once");
      section_ = Section::nodes;
      header_allowed_ = true;
      return;
    }
    if (same_word(text, "edges")) {
      if (section_ == Section::none) fail("the 'edges' section must follow the 'nodes' section");
      if (section_ == Section::edges) fail("a second 'edges' section (there is only one)");
      section_ = Section::edges;
      header_allowed_ = true;
      return;
    }
    if (section_ == Section::none) fail("expected the line 'nodes' before any data");
    const std::vector<std::string_view> fields = split_fields(text);
    const bool first_of_section = std::exchange(header_allowed_, false);
    if (section_ == Section::nodes) {
      if (first_of_section && fields_are(fields, {"id", "x", "y"})) return;
      take_node(fields);
    } else {
      if (first_of_section && (fields_are(fields, {"a", "b"}) || fields_are(fields, {"a", "b", "cost"}))) return;
      take_edge(fields);
    }
  }

  void take_node(const std::vector<std::string_view>& fields) {
    if (fields.size() != 3) fail(fmt::format("a node line is id,x,y (3 fields); this one has {}", fields.size()));
    const auto id = parse_node_id(fields[0]);
    if (!id) fail(fmt::format("node id '{}' is not an integer >= 0", fields[0]));
    const auto x = parse_finite(fields[1]);
    if (!x) fail(fmt::format("the x coordinate '{}' of node {} is not a finite number", fields[1], *id));
    const auto y = parse_finite(fields[2]);
    if (!y) fail(fmt::format("the y coordinate '{}' of node {} is not a finite number", fields[2], *id));
    const auto [it, added] = node_index_.emplace(*id, nodes_.size());
    if (!added) fail(fmt::format("node id {} is defined twice (first on line {})", *id, nodes_[it->second].line));
    nodes_.push_back({*id, {*x, *y}, line_});
  }

  void take_edge(const std::vector<std::string_view>& fields) {
    if (fields.size() != 2 && fields.size() != 3)
      fail(fmt::format("an edge line is a,b or a,b,cost; this one has {} fields", fields.size()));
    const auto a = parse_node_id(fields[0]);
    if (!a) fail(fmt::format("edge end '{}' is not a node id (an integer >= 0)", fields[0]));
    const auto b = parse_node_id(fields[1]);
    if (!b) fail(fmt::format("edge end '{}' is not a node id (an integer >= 0)", fields[1]));
    for (const std::int64_t end : {*a, *b})
      if (!node_index_.count(end)) fail(fmt::format("edge {},{}: there is no node with id {}", *a, *b, end));
    if (*a == *b) fail(fmt::format("edge {},{} joins a node to itself", *a, *b));
    const auto [it, added] = edge_lines_.emplace(std::minmax(*a, *b), line_);
    if (!added) fail(fmt::format("edge {},{} is listed twice (first on line {})", *a, *b, it->second));
    double cost = 0.0;
    if (fields.size() == 3) {
      const auto given = parse_finite(fields[2]);
      if (!given || !(*given > 0.0))
        fail(fmt::format("edge {},{}: cost '{}' is not allowed: a cost must be a finite number > 0", *a, *b, fields[2]));
      cost = *given;
    } else {
      const aippms::Point2 p = point_of(*a), q = point_of(*b);
      cost = std::hypot(p.x - q.x, p.y - q.y);
      if (!(cost > 0.0))
        fail(fmt::format("edge {},{}: the nodes share their coordinates, so the Euclidean cost is 0; give a cost > 0",
                         *a, *b));
    }
    edges_.push_back({*a, *b, cost, line_});
  }

  aippms::Point2 point_of(std::int64_t id) const { return nodes_[node_index_.at(id)].point; }

  // Vertices by ascending id (a sorted copy: node_index_ keeps pointing into nodes_ in file order).
  SurveyGraph build() const {
    std::vector<NodeLine> sorted = nodes_;
    std::sort(sorted.begin(), sorted.end(), [](const NodeLine& p, const NodeLine& q) { return p.id < q.id; });
    SurveyGraph out;
    out.source = path_;
    std::map<std::int64_t, int> vertex;
    for (const NodeLine& n : sorted) {
      vertex[n.id] = out.graph.add_location(n.point);
      out.node_ids.push_back(n.id);
      out.lines.push_back(n.line);
    }
    for (const EdgeLine& e : edges_) out.graph.add_edge(vertex.at(e.a), vertex.at(e.b), e.cost);
    return out;
  }

  std::string path_;
  int line_ = 0;
  Section section_ = Section::none;
  bool header_allowed_ = false;
  std::vector<NodeLine> nodes_;
  std::vector<EdgeLine> edges_;
  std::map<std::int64_t, std::size_t> node_index_;                  // id -> its entry in nodes_ (file order)
  std::map<std::pair<std::int64_t, std::int64_t>, int> edge_lines_;  // (smaller id, larger id) -> line
};

}  // namespace

int SurveyGraph::vertex_of(std::int64_t node_id) const {
  const auto it = std::lower_bound(node_ids.begin(), node_ids.end(), node_id);
  return it != node_ids.end() && *it == node_id ? static_cast<int>(it - node_ids.begin()) : -1;
}

std::string SurveyGraph::where(int vertex) const {
  if (source.empty()) return "survey: the random graph";
  return fmt::format("survey: {}:{}", source, lines.at(static_cast<std::size_t>(vertex)));
}

SurveyGraph read_graph_file(const std::string& path) { return GraphFileReader(path).read(); }

SurveyGraph random_geometric_graph(int nodes, double radius, double area, aippms::Rng& rng) {
  std::vector<aippms::Point2> points(static_cast<std::size_t>(nodes));
  for (auto& p : points) {
    p.x = rng.uniform(0.0, area);
    p.y = rng.uniform(0.0, area);
  }
  std::stable_sort(points.begin(), points.end(),
                   [](const aippms::Point2& p, const aippms::Point2& q) { return p.x + p.y < q.x + q.y; });
  SurveyGraph out;
  for (int v = 0; v < nodes; ++v) {
    out.graph.add_location(points[v]);
    out.node_ids.push_back(v);
  }
  const auto distance = [&](int u, int v) { return std::hypot(points[u].x - points[v].x, points[u].y - points[v].y); };
  for (int u = 0; u < nodes; ++u)
    for (int v = u + 1; v < nodes; ++v)
      if (distance(u, v) <= radius) out.graph.add_edge(u, v, distance(u, v));

  // Prim's growth over whole components: `gap[v]` is v's distance to the nearest reached node
  // (`nearest[v]`), kept up to date as nodes are reached, so the joining costs O(nodes^2) in all.
  std::vector<bool> reached(static_cast<std::size_t>(nodes), false);
  std::vector<double> gap(static_cast<std::size_t>(nodes), std::numeric_limits<double>::infinity());
  std::vector<int> nearest(static_cast<std::size_t>(nodes), -1);
  std::vector<int> frontier;
  const auto reach_component_of = [&](int first) {
    reached[first] = true;
    frontier.assign(1, first);
    while (!frontier.empty()) {
      const int u = frontier.back();
      frontier.pop_back();
      for (int v = 0; v < nodes; ++v) {
        if (reached[v]) continue;
        if (const double d = distance(u, v); d < gap[v]) gap[v] = d, nearest[v] = u;
      }
      for (const auto& edge : out.graph.neighbours(u))
        if (!reached[edge.to]) {
          reached[edge.to] = true;
          frontier.push_back(edge.to);
        }
    }
  };
  reach_component_of(0);
  while (true) {
    int closest = -1;
    for (int v = 0; v < nodes; ++v)
      if (!reached[v] && (closest < 0 || gap[v] < gap[closest])) closest = v;
    if (closest < 0) break;
    out.graph.add_edge(nearest[closest], closest, gap[closest]);
    reach_component_of(closest);
  }
  return out;
}

}  // namespace survey
