// save(): the graph as a Lua script that rebuilds it in a fresh shell, as
// dynamic-graph users save and reload a graph.
//
// The script loads the plugins, sets dt, creates each entity with new(class, name,
// {...}) holding what differs from a freshly made entity of its class (parameters in
// their declaration order, then input constants), then the tracers, periods, plugs and
// sinks in the graph's order. "What differs" is measured, not assumed: each entity's
// class is instantiated in a scratch graph and given the same parameters, so defaults
// (and what a parameter creates, e.g. a bank's per-joint signals) need no list.
// Signals that only a command creates (RobotDynamics:add_frame) cannot be rebuilt from
// parameters: they are returned as warnings, and the script says so where it matters.
#pragma once

#include <string>
#include <vector>

namespace sotvsa {
class Graph;
namespace lua {

struct GraphScript {
  std::string text;
  std::vector<std::string> warnings;  // what the script cannot rebuild
};

GraphScript graph_script(const Graph& graph);

}  // namespace lua
}  // namespace sotvsa
