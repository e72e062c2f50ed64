#pragma once
// The survey's location graphs: read from a graph file, or drawn as a random geometric graph.
//
// Graph file (one CSV file in two sections; docs/survey.md has an example):
//
//   # anything from '#' to the end of a line is a comment; blank lines are ignored
//   nodes              <- the first section marker, exactly once
//   id,x,y             <- optional header, only as the section's first line
//   0,0.5,1.25         <- a node: integer id >= 0 (unique), finite coordinates
//   ...
//   edges              <- the second section marker, at most once, after the nodes
//   a,b,cost           <- optional header (or a,b)
//   0,1                <- an undirected edge; the cost defaults to the Euclidean distance
//   1,2,3.5            <- or is given: a finite number > 0 (a free move would let an episode never end)
//
// Fields are separated by commas and may be padded with spaces; the marker and header words are
// matched ignoring case. Vertices are numbered by ascending node id, so in a file whose ids are
// 0..n-1 the vertex is the id. A neighbour's position in LocationGraph::neighbours is the order of the
// edges in the file.
//
// Every defect is a UsageError of one line, "survey: FILE:LINE: what is wrong": a line before the
// `nodes` marker, a wrong number of fields, an id that is not an integer >= 0, a coordinate that is
// not a finite number, a duplicate node id, an edge to an unknown id, a self-loop, a duplicate edge, a
// cost that is not a finite number > 0 (or a default cost of 0 between nodes that share coordinates),
// and a file without nodes.
#include <cstdint>
#include <string>
#include <vector>

#include "aippms/core/location_graph.hpp"
#include "aippms/core/random.hpp"

namespace survey {

struct SurveyGraph {
  aippms::LocationGraph graph;
  std::vector<std::int64_t> node_ids;  // the node id of each vertex, ascending
  std::vector<int> lines;              // the file line that defines each vertex; empty for a random graph
  std::string source;                  // the file as it was named; empty for a random graph

  // The vertex of a node id, or -1 if there is none.
  int vertex_of(std::int64_t node_id) const;
  // "survey: FILE:LINE" for a vertex of a file graph; "survey: the random graph" otherwise.
  std::string where(int vertex) const;
};

// Reads a graph file (format above); throws UsageError naming the file and the line.
SurveyGraph read_graph_file(const std::string& path);

// `nodes` points uniform in [0, area]^2 (x then y per node), numbered by ascending x + y so that the
// first is nearest the bottom-left corner and the last nearest the top-right one. Nodes at most
// `radius` apart are joined, at their Euclidean distance. The graph is then made connected the way
// Prim's algorithm grows a tree: while some node cannot be reached from node 0, the shortest gap
// between the reached nodes and the others becomes an edge. A node's neighbours are in ascending order,
// then those that joining edges added.
SurveyGraph random_geometric_graph(int nodes, double radius, double area, aippms::Rng& rng);

}  // namespace survey
