// A joint stage as the whole-body experiment uses it: N VSA joints (alternately AwAS
// and MACCEPA), each a VsaMpc and a VsaSimulator in closed loop, tracking a pulse
// train, in one graph built from the plugins through the factory (as Lua does).
#pragma once

#include "sotvsa/kernel/graph.hpp"

#include <string>

namespace sotvsa::test {

// Loads the std and vsa plugins and builds the bank; optionally traces every torque.
void build_joint_stage(Graph& graph, int joints, const std::string& trace_file = {});

}  // namespace sotvsa::test
